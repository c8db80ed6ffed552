# Finds every third-party library the CMake way. A missing one stops configuration with
# the Debian package that provides it (scripts/install-deps.sh installs them all).

function(vmst_missing what package)
  message(FATAL_ERROR "vmst: ${what} not found. Install the Debian package '${package}' "
                      "(or run scripts/install-deps.sh, which installs everything vmst needs).")
endfunction()

find_package(PkgConfig QUIET)
if(NOT PkgConfig_FOUND)
  vmst_missing("pkg-config" "pkg-config")
endif()

find_package(Eigen3 3.3 CONFIG QUIET)
if(NOT TARGET Eigen3::Eigen)
  vmst_missing("Eigen3" "libeigen3-dev")
endif()

find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs)
if(NOT OpenCV_FOUND)
  vmst_missing("OpenCV (core, imgproc, imgcodecs)" "libopencv-dev")
endif()

find_package(HDF5 QUIET COMPONENTS C)
if(NOT HDF5_FOUND)
  vmst_missing("HDF5 (C library)" "libhdf5-dev")
endif()

find_package(OpenMP QUIET COMPONENTS CXX)
if(NOT OpenMP_CXX_FOUND)
  vmst_missing("OpenMP" "libomp-dev")
endif()

pkg_check_modules(FFTW3 QUIET IMPORTED_TARGET fftw3)
pkg_check_modules(FFTW3F QUIET IMPORTED_TARGET fftw3f)
find_library(FFTW3_THREADS_LIBRARY fftw3_threads)
find_library(FFTW3F_THREADS_LIBRARY fftw3f_threads)
if(NOT FFTW3_FOUND OR NOT FFTW3F_FOUND OR NOT FFTW3_THREADS_LIBRARY OR NOT FFTW3F_THREADS_LIBRARY)
  vmst_missing("FFTW3 (double and single precision, with threads)" "libfftw3-dev")
endif()
add_library(vmst_fftw INTERFACE)
target_link_libraries(vmst_fftw INTERFACE PkgConfig::FFTW3 PkgConfig::FFTW3F
                      ${FFTW3_THREADS_LIBRARY} ${FFTW3F_THREADS_LIBRARY})
add_library(vmst::fftw ALIAS vmst_fftw)

pkg_check_modules(OSMESA QUIET IMPORTED_TARGET osmesa)
if(NOT OSMESA_FOUND)
  vmst_missing("OSMesa" "libosmesa6-dev")
endif()

pkg_check_modules(XRL QUIET IMPORTED_TARGET libxrl)
if(NOT XRL_FOUND)
  vmst_missing("xraylib" "libxrl-dev")
endif()

find_package(yaml-cpp QUIET)
if(NOT yaml-cpp_FOUND)
  vmst_missing("yaml-cpp" "libyaml-cpp-dev")
endif()

find_package(GTest QUIET)
if(NOT GTest_FOUND)
  vmst_missing("GoogleTest" "libgtest-dev")
endif()

find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  vmst_missing("Google Benchmark" "libbenchmark-dev")
endif()
