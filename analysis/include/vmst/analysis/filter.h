// Small image filters on plain volumes, shared by segmentation and image correlation.
#pragma once

#include <array>
#include <cstddef>
#include <span>

#include "vmst/analysis/volume.h"

namespace vmst::analysis {

// Separable Gaussian blur in place, standard deviation in voxels, edges replicated.
// Needs 4 r + 2 slices of scratch per thread (r = ceil(3.5 sigma)); no volume-sized temporary.
void gaussian_blur(Volume& volume, double sigma_voxels);
// The same on bare voxels (x fastest, nx * ny * nz of them), e.g. a scratch buffer.
void gaussian_blur(std::span<float> voxels, std::array<std::size_t, 3> dims, double sigma_voxels);

}  // namespace vmst::analysis
