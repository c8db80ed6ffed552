// Results as plain files: particle tables and tracks as CSV with trackpy-style columns
// (frame, particle, x, y, z, ...; SI units, named in the header), fits and fields as HDF5
// groups through vmst/core/h5.h (every dataset carries its `units`).
#pragma once

#include <string>

#include "vmst/analysis/density.h"
#include "vmst/analysis/kinematics.h"
#include "vmst/analysis/segment.h"
#include "vmst/analysis/shear.h"
#include "vmst/analysis/track.h"
#include "vmst/core/h5.h"

namespace vmst::analysis {

// frame, particle (label), x, y, z [m], diameter [m], volume [m^3], voxels, sphericity, bbox.
void write_particles_csv(const std::string& path, const Segmentation& seg, int frame);
// frame, particle (track id), x, y, z [m], detection (row in that frame's table).
void write_tracks_csv(const std::string& path, const Tracks& tracks);

// Each writes into `group` (created by the caller), one dataset per quantity.
void write_h5(const h5::Object& group, const ShearBandProfile& band);
void write_h5(const h5::Object& group, const DensityField& field);
void write_h5(const h5::Object& group, const LocalShearDeformation& deformation);
void write_h5(const h5::Object& group, const AxisFit& axis);

}  // namespace vmst::analysis
