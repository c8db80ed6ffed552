// Presets: how big a virtual experiment is, independent of the protocol. A preset scales the
// cell (fewer particles of the same size) and the scan (fewer projections, a smaller volume);
// the protocol's loads, angles, rates and instrument times stay as written.
#pragma once

#include <optional>
#include <span>
#include <string_view>

#include "vmst/instrument/protocol.h"

namespace vmst::instrument {

struct Preset {
  std::string_view name;
  std::string_view summary;
  double particles = 0;                // the cell is scaled to about this many particles; 0: as written
  double projection_fraction = 1;      // share of the protocol's projections that are simulated
  bool needs_explicit_option = false;  // `full` runs only with --allow-full
  // The run's levers (DESIGN.md section 3), the same for `vmst plan` and `vmst run` and recorded
  // in the session's parameters: the quasi-static bound, the share of each set_load's settle time
  // that is simulated, and the servo's top speed while it compacts the sieved bed [m/s, simulated].
  double max_inertial_number = 1e-3;
  double settle_fraction = 1;
  double servo_max_speed = 5e-3;
};

std::span<const Preset> presets();  // quick, standard, full
const Preset* find_preset(std::string_view name);

// The sample and scan a preset makes of a protocol's.
struct ScaledExperiment {
  double cell_scale = 1;                    // lengths of the cell multiplied by this
  double cell_diameter = 0;                 // [m]
  double fill_height = 0;                   // [m]
  double particles = 0;                     // estimated particle count
  std::int64_t projections = 0;             // per scan
  double voxel_size = 0;                    // [m]
  std::int64_t voxels_x = 0, voxels_z = 0;  // reconstructed volume, voxels_x^2 * voxels_z
};

// Estimated number of particles in a cylinder of the given size: the mean volume of the
// diameters dem/ draws (x10/x50/x90 by number, or uniform) and the packing fraction its sieved
// bed reaches (0.58 in bulk, looser by 1.84 x50/D near the wall; measured, see preset.cpp).
double estimate_particle_count(const SizeDistribution& size, double cell_diameter, double fill_height);

ScaledExperiment scale_experiment(const Protocol& protocol, const ScanSettings& scan, const Preset& preset);

}  // namespace vmst::instrument
