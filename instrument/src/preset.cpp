#include "vmst/instrument/preset.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "vmst/dem/size_distribution.h"

namespace vmst::instrument {
namespace {

// Packing fraction the DEM's sieved bed reaches, phi = phi_bulk (1 - c x50 / D): looser near the
// capillary wall. Fitted to the settled beds of protocols/short.yaml's beads (2<z> of the centres,
// PouredBed test): phi = 0.469 at D = 9.5 x50 and 0.511 at D = 15.1 x50.
constexpr double kBulkPacking = 0.582;
constexpr double kWallLoss = 1.84;
constexpr double kVolumeMargin = 1.15;  // the volume covers the cell plus the wall and some air

constexpr Preset kPresets[] = {
    // quick: I <= 5e-3 (looser than DESIGN.md's 1e-3), a quarter of each load settle.
    {"quick", "a scaled cell of ~3000 particles, ~256^3 voxels, 15 % of the projections", 3000, 0.15, false, 5e-3,
     0.25, 0.02},
    {"standard", "a scaled cell of ~30 000 particles, 40 % of the projections", 30000, 0.4, false, 1e-3, 1, 5e-3},
    {"full", "the protocol's cell as written (~300 000 particles for 2 mm) and every projection", 0, 1.0, true,
     1e-3, 1, 5e-3},
};

// Mean particle volume of the diameters the DEM draws (dem::SizeDistribution, by number):
// for x10/x50/x90 the same tabulated inverse CDF that dem/ samples, integrated by the midpoint
// rule, so that the planned count fills the planned height. (Reading x10/x50/x90 as a volume
// distribution here while dem/ draws them by number made the poured bed ~1.6x too high.)
double mean_particle_volume(const SizeDistribution& size) {
  if (size.is_uniform) {
    // <d^3> for diameters uniform in [a, b] = (b^4 - a^4) / (4 (b - a)).
    const double a = size.min, b = size.max;
    return std::numbers::pi / 6 * (std::pow(b, 4) - std::pow(a, 4)) / (4 * (b - a));
  }
  const dem::SizeDistribution drawn = dem::SizeDistribution::from_x10_x50_x90(size.x10, size.x50, size.x90);
  constexpr int kPoints = 4096;
  double sum = 0;
  for (int k = 0; k < kPoints; ++k) sum += std::pow(drawn.diameter_at((k + 0.5) / kPoints), 3);
  return std::numbers::pi / 6 * sum / kPoints;
}

}  // namespace

std::span<const Preset> presets() {
  return kPresets;
}

const Preset* find_preset(std::string_view name) {
  for (const Preset& preset : kPresets)
    if (preset.name == name) return &preset;
  return nullptr;
}

double estimate_particle_count(const SizeDistribution& size, double cell_diameter, double fill_height) {
  const double volume = std::numbers::pi / 4 * cell_diameter * cell_diameter * fill_height;
  const double packing = kBulkPacking * std::max(0.5, 1 - kWallLoss * size.median() / cell_diameter);
  return packing * volume / mean_particle_volume(size);
}

ScaledExperiment scale_experiment(const Protocol& protocol, const ScanSettings& scan, const Preset& preset) {
  const Sample& sample = protocol.sample;
  ScaledExperiment scaled;
  const double as_written = estimate_particle_count(sample.size, sample.cell_diameter, sample.fill_height);
  // Same particles, a geometrically similar smaller cell: N scales with the cube of lengths.
  if (preset.particles > 0 && preset.particles < as_written) {
    // The packing depends on the cell's width, so the scale is refined until the count is met.
    scaled.cell_scale = std::cbrt(preset.particles / as_written);
    for (int k = 0; k < 4; ++k)
      scaled.cell_scale *= std::cbrt(preset.particles / estimate_particle_count(
                                                           sample.size, sample.cell_diameter * scaled.cell_scale,
                                                           sample.fill_height * scaled.cell_scale));
  }
  scaled.cell_diameter = sample.cell_diameter * scaled.cell_scale;
  scaled.fill_height = sample.fill_height * scaled.cell_scale;
  scaled.particles = estimate_particle_count(sample.size, scaled.cell_diameter, scaled.fill_height);
  scaled.projections = std::max<std::int64_t>(
      16, std::llround(static_cast<double>(scan.projections) * preset.projection_fraction));
  scaled.voxel_size = scan.voxel_size;
  scaled.voxels_x = std::llround(std::ceil(kVolumeMargin * scaled.cell_diameter / scaled.voxel_size));
  scaled.voxels_z = std::llround(std::ceil(kVolumeMargin * scaled.fill_height / scaled.voxel_size));
  return scaled;
}

}  // namespace vmst::instrument
