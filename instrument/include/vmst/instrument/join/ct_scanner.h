// The virtual CT (xray/) as the instrument's Scanner: a plain xray::Scene of the beads, the
// borosilicate capillary and the PEEK pistons as the DEM cell holds them now, acquired with the
// protocol's scan settings (projections as the preset scales them) and reconstructed by FBP
// (parallel beam) or FDK (cone beam) onto the preset's voxel grid, streamed (see CtScanner).
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "vmst/analysis/volume.h"
#include "vmst/instrument/join/dem_cell.h"
#include "vmst/instrument/run.h"
#include "vmst/core/h5.h"
#include "vmst/xray/acquire.h"
#include "vmst/xray/reconstruct.h"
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

// What one scan is made of: the acquisition as the imaging errors make it and the
// reconstruction, which does not know them.
struct ScanRecipe {
  xray::Scene scene;
  xray::CtParams acquisition;
  xray::ScanGeometry geometry;  // the reconstruction's (nominal) scan
  xray::ReconParams reconstruction;
};

// A scan streams: the radiographs go frame by frame (float32 counts, exactly the detector's) to
// a temporary NXtomo file, removed after; the reconstruction reads back only the detector rows
// of each slab. Memory is the tomogram, a slab and its rows, not the scan's frames (the frames
// the session keeps are read back from the file: one projection, flat and dark, or all of them
// when the settings keep the projections). Same tomogram and frames as the scan in memory
// (acquire, corrected_line_integrals, reconstruct_volume) to float round-off.
class CtScanner final : public Scanner {
 public:
  // `scratch_directory`: where the temporary file goes; empty: the system's temporary directory.
  CtScanner(const DemCell& cell, const TomogramGrid& grid, double wall_thickness, std::uint64_t seed,
            std::string scratch_directory = {})
      : cell_(cell), grid_(grid), wall_thickness_(wall_thickness), seed_(seed),
        scratch_directory_(std::move(scratch_directory)) {}

  Volume scan(const analysis::ParticleTable& particles, const ScanSettings& settings, std::int64_t projections, const ImagingErrors& errors) override;
  std::optional<ProjectionStack> radiographs() const override { return radiographs_; }

  // The scene the scan sees (also for tests).
  xray::Scene scene(const analysis::ParticleTable& particles) const;
  // Everything scan() computes with (also for tests: the in-memory path from the same recipe).
  ScanRecipe recipe(const analysis::ParticleTable& particles, const ScanSettings& settings, std::int64_t projections, const ImagingErrors& errors) const;

 private:
  void keep_radiographs(const h5::Object& entry, const xray::CtParams& acquisition, bool keep_all);

  const DemCell& cell_;
  TomogramGrid grid_;
  double wall_thickness_;
  std::uint64_t seed_;
  std::string scratch_directory_;
  std::uint64_t scans_ = 0;      // names the temporary files
  ProjectionStack radiographs_;  // of the last scan
};

}  // namespace vmst::instrument::join
