cmake_minimum_required(VERSION 3.25)
project(vmst VERSION 0.1.0 DESCRIPTION "virtual micro shear tester" LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
option(VMST_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VMST_NATIVE "Optimize for the build machine's CPU (-march=native)" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(VmstDependencies)
include(VmstTargets)

# Module libraries. The link lines below are the architecture (DESIGN.md section 2):
# core is below everything; dem and xray are leaves; analysis sees only plain data;
# instrument sits on top. A header of another module is not on a target's include path
# unless that module is linked, so a forbidden include fails to compile.
add_subdirectory(core)
add_subdirectory(dem)
add_subdirectory(xray)
add_subdirectory(analysis)
add_subdirectory(instrument)

enable_testing()
add_subdirectory(tests)
add_subdirectory(bench)
