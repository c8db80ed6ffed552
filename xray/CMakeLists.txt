# xray/ is a leaf: it takes a scene as plain data and knows no other vmst module but core.
vmst_module(NAME xray DEPENDS vmst::core Eigen3::Eigen OpenMP::OpenMP_CXX vmst::fftw PkgConfig::XRL
            opencv_core opencv_imgcodecs)
