# dem/ is a leaf: it knows no other vmst module but core.
vmst_module(NAME dem DEPENDS vmst::core Eigen3::Eigen OpenMP::OpenMP_CXX)
# Under the sanitizers (scripts/build.sh debug) the engine is built at -O1, the setting the
# AddressSanitizer documentation gives for usable speed: at -O0 the Eigen-heavy pair loop ran
# the DEM suite for hours. The checks are the same; only the code around them is optimised.
if(VMST_SANITIZE)
  target_compile_options(vmst_dem PRIVATE -O1)
endif()
