// The virtual CT (xray/) as the instrument's Scanner: a plain xray::Scene of the beads, the
// borosilicate capillary and the PEEK pistons as the DEM cell holds them now, acquired with the
// protocol's scan settings (projections as the preset scales them) and reconstructed by FBP
// (parallel beam) or FDK (cone beam) onto the preset's voxel grid.
#pragma once

#include <array>
#include <cstdint>

#include "vmst/analysis/volume.h"
#include "vmst/instrument/join/dem_cell.h"
#include "vmst/instrument/run.h"
#include "vmst/xray/acquire.h"
#include "vmst/xray/scene.h"

namespace vmst::instrument::join {

// Where every tomogram of a run lies: voxels_x^2 x voxels_z voxels centred on the cell axis at
// height centre_z. Fixed for a run so that positions in all tomograms share one frame.
struct TomogramGrid {
  std::int64_t nx = 0, nz = 0;
  double voxel_size = 0;  // [m]
  double centre_z = 0;    // [m]
  // The analysis view of a stored tomogram (dims z, y, x) on this grid.
  analysis::Volume to_analysis(const Volume& volume) const;
};

TomogramGrid tomogram_grid(const ScaledExperiment& scaled, const DemCell& cell);

class CtScanner final : public Scanner {
 public:
  CtScanner(const DemCell& cell, const TomogramGrid& grid, double wall_thickness, std::uint64_t seed)
      : cell_(cell), grid_(grid), wall_thickness_(wall_thickness), seed_(seed) {}

  Volume scan(const analysis::ParticleTable& particles, const ScanSettings& settings, std::int64_t projections,
              const RotationAxis& axis, const ImagingErrors& errors) override;
  std::optional<ProjectionStack> radiographs() const override { return radiographs_; }

  // The scene the scan sees (also for tests).
  xray::Scene scene(const analysis::ParticleTable& particles) const;

 private:
  void keep_radiographs(const xray::Radiographs& frames, bool keep_all, double pixel_pitch);

  const DemCell& cell_;
  TomogramGrid grid_;
  double wall_thickness_;
  std::uint64_t seed_;
  ProjectionStack radiographs_;  // of the last scan
};

}  // namespace vmst::instrument::join
