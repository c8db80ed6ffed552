vmst_module(NAME core DEPENDS HDF5::HDF5)
