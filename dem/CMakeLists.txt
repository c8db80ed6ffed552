# dem/ is a leaf: it knows no other vmst module but core.
vmst_module(NAME dem DEPENDS vmst::core Eigen3::Eigen OpenMP::OpenMP_CXX)
