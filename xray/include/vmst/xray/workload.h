// The standard workloads of the virtual CT's speed figures, in one place so that
// bench/xray_bench.cpp and `vmst bench xray` measure the same thing.
#pragma once

#include <span>
#include <vector>

#include "vmst/xray/geometry.h"
#include "vmst/xray/scene.h"

namespace vmst::xray {

// The instrument's scan: 2048^2 camera binned 2x, 2.2 um at the axis (parallel beam: the same
// 2.2 um with the camera pitch halved).
ScanParams instrument_scan(Beam beam, int views);

// `count` glass beads of radius 15 um (6.8 px) at random in the 2 mm cell (seeded: always the
// same pack).
Scene bead_pack(int count);

// Back-projection of a slab of `slices` voxel slices of an n^3 volume near its top (the
// cone-beam worst case for the row window) from random detector rows, on a detector of n x n
// binned pixels with `views` views.
struct BackprojectionWorkload {
  ScanGeometry scan;
  VolumeGeometry volume;
  int z_begin = 0, z_end = 0;
  int row_begin = 0, row_end = 0;
  std::vector<float> window;  // [view][row - row_begin][column]
  double updates() const { return double(volume.nx) * volume.ny * (z_end - z_begin) * scan.view_count(); }
  // Adds the back-projection (scale 1) to slab [z - z_begin][y][x].
  void run(std::span<float> slab) const;
  std::size_t slab_size() const { return std::size_t(volume.nx) * volume.ny * (z_end - z_begin); }
};

BackprojectionWorkload backprojection_workload(Beam beam, int n, int views, int slices);

}  // namespace vmst::xray
