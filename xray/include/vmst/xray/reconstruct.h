// Filtered back-projection (parallel beam) and FDK (cone beam), slab by slab: for each slab of
// voxel slices only the detector rows it projects onto are fetched, weighted, filtered and
// back-projected, so memory is one slab plus those rows of every view, never the whole volume
// plus all projections. Output in attenuation units (1/m, float32).
#pragma once

#include <functional>
#include <span>
#include <string>
#include <vector>

#include "vmst/xray/filter.h"
#include "vmst/xray/geometry.h"

namespace vmst::xray {

struct ReconParams {
  FilterParams filter;
  VolumeGeometry volume;
  int slab_slices = 16;  // voxel slices reconstructed together
  std::vector<std::string> validate() const;
};

// Supplies line integrals p = -ln(I / I0) of detector rows [row_begin, row_end) of one view,
// layout [row - row_begin][column]. Called from one thread at a time.
using ProjectionSource = std::function<void(int view, int row_begin, int row_end, std::span<float> out)>;
// Receives each slab of slices [z_begin, z_end), layout [z - z_begin][y][x], in 1/m, in order.
using SlabSink = std::function<void(int z_begin, int z_end, std::span<const float> slab)>;

struct ReconSummary {
  double updates = 0;              // voxels x views back-projected
  double filter_seconds = 0;       // fetching, weighting and filtering rows
  double backproject_seconds = 0;
  std::size_t buffer_bytes = 0;    // largest row window plus slab held at once
};

// Cone beam needs a full 2 pi scan (no short-scan weights); parallel beam pi or 2 pi.
// Throws std::invalid_argument listing every problem of the parameters or the scan.
ReconSummary reconstruct(const ScanGeometry& scan, const ReconParams& params, const ProjectionSource& source,
                         const SlabSink& sink);

// The whole volume from line integrals held in memory, layout [view][row][column].
std::vector<float> reconstruct_volume(const ScanGeometry& scan, const ReconParams& params,
                                      std::span<const float> line_integrals);

// Detector column (fractional) on which the rotation axis projects, from two rows of line
// integrals taken half a turn apart (view angle a and a + pi): the shift that best mirrors one
// onto the other, by least squares with linear interpolation, refined to sub-pixel.
double estimate_axis_column(std::span<const float> row, std::span<const float> opposite_row);

// The same over a scan: averages the estimate over pairs of opposite views on the central row.
double estimate_axis_column(const ScanGeometry& scan, std::span<const float> line_integrals);

}  // namespace vmst::xray
