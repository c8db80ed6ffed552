# instrument/ is the top: controller, protocols, sessions and the command-line program.
configure_file(version.h.in "${CMAKE_CURRENT_BINARY_DIR}/generated/vmst/instrument/version.h" @ONLY)
vmst_module(NAME instrument DEPENDS vmst::core vmst::dem vmst::xray vmst::analysis yaml-cpp
            PkgConfig::OSMESA)
target_include_directories(vmst_instrument PUBLIC "${CMAKE_CURRENT_BINARY_DIR}/generated")

add_executable(vmst app/vmst_main.cpp)
target_link_libraries(vmst PRIVATE vmst::instrument vmst_warnings)
# The program sits at the top of the build tree, where the README's commands expect it.
set_target_properties(vmst PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}")
