// Voxel-driven back-projection with linear interpolation on the detector, and its exact
// adjoint (a voxel-driven forward projector), over a window of detector rows.
//
// Every view's projection matrix maps a voxel centre to a detector position (i, j); the
// back-projector adds the bilinear interpolation of the view's row window there, times the FDK
// distance weight (D_so / depth)^2 for cone beam. Two kernels share that definition:
// - parallel beam with an untilted axis: j is constant on a slice and i is affine along an
//   image row; rows are blended once per slice and view, then 16 voxels at a time read a
//   32-sample window with AVX-512 permutes (no gathers), 8 views per pass over the slice;
// - cone beam (or parallel beam) with an untilted axis: depth and detector column are constant
//   along z and the row is affine in z, so 16 slices form one vector; per view and voxel the
//   column, depth and FDK weight are computed once, and each slice then reads two transposed
//   detector columns of 32 rows with permutes (no gathers);
// - every other geometry: a general bilinear kernel.
#pragma once

#include <span>

#include "vmst/xray/geometry.h"

namespace vmst::xray {

// Detector rows [row_begin, row_end) of every view, layout [view][row - row_begin][column].
struct RowWindow {
  int row_begin = 0, row_end = 0;
  std::span<const float> data;
};

// Detector rows [first, last) that voxel slices [z_begin, z_end) project onto, widened by one
// row for the interpolation and clamped to the detector.
std::pair<int, int> rows_for_slices(const ScanGeometry& scan, const VolumeGeometry& volume, int z_begin, int z_end);

// Which kernel: the fastest the geometry allows, or the general bilinear one (the reference
// the fast kernels are checked against; every kernel computes the same sum).
enum class Kernel { fastest, general };

// volume[(iz - z_begin) * ny * nx + iy * nx + ix] += scale * sum over views of weight * sample.
void backproject(const ScanGeometry& scan, const VolumeGeometry& volume, int z_begin, int z_end,
                 const RowWindow& window, float scale, std::span<float> volume_slab,
                 Kernel kernel = Kernel::fastest);

// The adjoint of backproject with scale 1: window[view][row][column] += sum over voxels of
// weight * interpolation coefficient * value. For tests of the operator pair (slow, serial).
void forward_project_voxels(const ScanGeometry& scan, const VolumeGeometry& volume, int z_begin, int z_end,
                            std::span<const float> volume_slab, int row_begin, int row_end, std::span<float> window);

}  // namespace vmst::xray
