// Small image filters on plain volumes, shared by segmentation and image correlation.
#pragma once

#include "vmst/analysis/volume.h"

namespace vmst::analysis {

// Separable Gaussian blur in place, standard deviation in voxels, edges replicated.
// Needs one line of scratch per thread; no volume-sized temporary.
void gaussian_blur(Volume& volume, double sigma_voxels);

}  // namespace vmst::analysis
