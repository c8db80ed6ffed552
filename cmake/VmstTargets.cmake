# Common compile settings and the one function every module library is declared with.

add_library(vmst_warnings INTERFACE)
target_compile_options(vmst_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow=local
                       $<$<CONFIG:Release>:-O3>)
if(VMST_NATIVE)
  target_compile_options(vmst_warnings INTERFACE -march=native)
endif()
if(VMST_SANITIZE)
  # -O1 as AddressSanitizer's documentation advises: the checks stay complete, and the suite
  # runs several times faster than at -O0 (the DEM tests took over 20 minutes there).
  # -Wno-uninitialized: GCC 12's AVX-512 headers warn "'__Y' is used uninitialized" at -O1
  # wherever Eigen transposes a packet (GCC bug 105593, _mm512_undefined_pd; fixed in GCC 13).
  # The release build keeps the warning; disabling AVX-512 here instead would leave the
  # hand-written AVX-512 kernels (xray backprojection) unchecked by the sanitizers.
  target_compile_options(vmst_warnings INTERFACE -O1 -fsanitize=address,undefined
                         -fno-omit-frame-pointer -fno-sanitize-recover=undefined -Wno-uninitialized)
  target_link_options(vmst_warnings INTERFACE -fsanitize=address,undefined)
endif()

# vmst_module(NAME dem DEPENDS vmst_core ...): a library vmst_<name> from <name>/src/**.cpp
# with public headers in <name>/include/vmst/<name>/. Sources are globbed so that adding a
# file is a local change; CONFIGURE_DEPENDS re-globs on every build.
function(vmst_module)
  cmake_parse_arguments(ARG "" "NAME" "DEPENDS" ${ARGN})
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
  set(target vmst_${ARG_NAME})
  if(NOT sources)  # a module with headers only (so far)
    add_library(${target} INTERFACE)
    target_include_directories(${target} INTERFACE "${CMAKE_CURRENT_SOURCE_DIR}/include")
    target_link_libraries(${target} INTERFACE ${ARG_DEPENDS})
    add_library(vmst::${ARG_NAME} ALIAS ${target})
    return()
  endif()
  add_library(${target} STATIC ${sources})
  target_include_directories(${target} PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include"
                                       PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")
  target_link_libraries(${target} PUBLIC ${ARG_DEPENDS} PRIVATE vmst_warnings)
  add_library(vmst::${ARG_NAME} ALIAS ${target})
endfunction()
