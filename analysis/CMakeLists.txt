# analysis/ works on plain data (volumes, particle tables, sensor series): no dem/, no xray/.
vmst_module(NAME analysis DEPENDS vmst::core Eigen3::Eigen OpenMP::OpenMP_CXX vmst::fftw
            opencv_core opencv_imgproc opencv_imgcodecs)
