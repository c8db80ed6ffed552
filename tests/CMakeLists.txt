include(GoogleTest)

# One test program per module, from tests/<module>/*_test.cpp. Tests may use lower modules
# to make their data (analysis tests render volumes with xray/, for instance).
function(vmst_module_tests module)
  file(GLOB sources CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cpp")
  if(NOT sources)
    return()
  endif()
  set(target vmst_${module}_tests)
  add_executable(${target} ${sources})
  target_link_libraries(${target} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main vmst_warnings)
  target_include_directories(${target} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_compile_definitions(${target} PRIVATE VMST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${target} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
                       PROPERTIES LABELS ${module})
endfunction()

vmst_module_tests(core vmst::core)
vmst_module_tests(dem vmst::dem)
vmst_module_tests(xray vmst::xray)
vmst_module_tests(analysis vmst::analysis vmst::xray vmst::dem)
# libxml2 parses what vmst export writes (XDMF), as an independent reader would.
find_package(LibXml2 REQUIRED)
vmst_module_tests(instrument vmst::instrument LibXml2::LibXml2)

# The architecture rule is enforced by include paths: each file here includes a module its
# module may not see, and building it must fail (DESIGN.md section 2).
foreach(rule dem_includes_xray xray_includes_dem analysis_includes_dem analysis_includes_xray)
  string(REGEX MATCH "^[a-z]+" module ${rule})
  add_library(architecture_${rule} OBJECT EXCLUDE_FROM_ALL architecture/${rule}.cpp)
  target_link_libraries(architecture_${rule} PRIVATE vmst::${module})
  add_test(NAME architecture.${rule}_does_not_build
           COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target architecture_${rule})
  set_tests_properties(architecture.${rule}_does_not_build PROPERTIES WILL_FAIL TRUE LABELS architecture)
endforeach()
# The control: the same mechanism builds an allowed include, so a failure above is the rule.
add_library(architecture_instrument_includes_all OBJECT EXCLUDE_FROM_ALL architecture/instrument_includes_all.cpp)
target_link_libraries(architecture_instrument_includes_all PRIVATE vmst::instrument)
add_test(NAME architecture.instrument_includes_all_builds
         COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target architecture_instrument_includes_all)
set_tests_properties(architecture.instrument_includes_all_builds PROPERTIES LABELS architecture)

# vmst report in a real browser (headless Chromium): its own program, so that the module's
# suite does not need a browser; it reports itself skipped when chromium is not installed.
add_executable(vmst_report_browser_test instrument/report_browser_check.cpp)
target_link_libraries(vmst_report_browser_test PRIVATE vmst::instrument GTest::gtest GTest::gtest_main vmst_warnings)
add_test(NAME instrument.report_in_headless_chromium COMMAND vmst_report_browser_test)
set_tests_properties(instrument.report_in_headless_chromium PROPERTIES LABELS instrument TIMEOUT 300
                     SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")

# vmst serve driven by a real instrument client (PyVISA over TCP) on the tiny preset; the session
# must match `vmst run` of the replay protocol it writes. Exit 77 (skipped) without pyvisa.
add_test(NAME instrument.serve_pyvisa
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/instrument/serve_pyvisa_test.py $<TARGET_FILE:vmst>
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(instrument.serve_pyvisa PROPERTIES LABELS instrument SKIP_RETURN_CODE 77 TIMEOUT 900)
