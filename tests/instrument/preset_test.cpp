#include "vmst/instrument/preset.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "vmst/instrument/dem_estimate.h"
#include "vmst/instrument/plan_summary.h"

namespace vmst::instrument {
namespace {

const std::string kProtocols = std::string(VMST_SOURCE_DIR) + "/protocols/";

TEST(Presets, ParticleCountOfUniformSizesIsTheClosedForm) {
  // Diameters uniform in [a, b]: <d^3> = (b^4 - a^4) / (4 (b - a)); N = phi V / (pi/6 <d^3>) with
  // the sieved packing phi = 0.582 (1 - 1.84 x50 / D).
  SizeDistribution size{true, 0, 0, 0, 27e-6, 32e-6};
  const double d3 = (std::pow(32e-6, 4) - std::pow(27e-6, 4)) / (4 * 5e-6);
  const double volume = std::numbers::pi / 4 * 4e-6 * 2.1e-3;
  const double phi = 0.582 * (1 - 1.84 * 29.5e-6 / 2e-3);
  EXPECT_NEAR(estimate_particle_count(size, 2e-3, 2.1e-3), phi * volume / (std::numbers::pi / 6 * d3), 1e-6);
  // x10 = x50 = x90 (nearly): the tabulated distribution dem/ draws tends to monodisperse spheres.
  SizeDistribution narrow{false, 29.999e-6, 30e-6, 30.001e-6, 0, 0};
  const double phi30 = 0.582 * (1 - 1.84 * 30e-6 / 2e-3);
  EXPECT_NEAR(estimate_particle_count(narrow, 2e-3, 2.1e-3), phi30 * volume / (std::numbers::pi / 6 * 27e-15),
              1e-3 * phi30 * volume / (std::numbers::pi / 6 * 27e-15));
  // x10/x50/x90 are read by number, as dem/ draws them: <d^3> of the inverse CDF through
  // (17.5, 20, 30, 40, 42.5) um at (0, 0.1, 0.5, 0.9, 1), integrated piecewise in closed form.
  SizeDistribution sieve{false, 20e-6, 30e-6, 40e-6, 0, 0};
  const double knots[] = {17.5e-6, 20e-6, 30e-6, 40e-6, 42.5e-6}, q[] = {0, 0.1, 0.5, 0.9, 1};
  double mean_d3 = 0;  // over a linear piece from a to b of width w: w (a + b)(a^2 + b^2) / 4
  for (int k = 0; k < 4; ++k) {
    const double a = knots[k], b = knots[k + 1];
    mean_d3 += (q[k + 1] - q[k]) * (a + b) * (a * a + b * b) / 4;
  }
  EXPECT_NEAR(estimate_particle_count(sieve, 2e-3, 2.1e-3), phi30 * volume / (std::numbers::pi / 6 * mean_d3),
              1e-6 * phi30 * volume / (std::numbers::pi / 6 * mean_d3));
}

TEST(Presets, ScaleTheCellAndTheScanNotTheProtocol) {
  const ProtocolResult result = load_protocol(kProtocols + "reference.yaml");
  ASSERT_TRUE(result.is_valid());
  const Protocol& protocol = result.protocol;
  const ScaledExperiment full = scale_experiment(protocol, protocol.scan_defaults, *find_preset("full"));
  EXPECT_DOUBLE_EQ(full.cell_scale, 1.0);
  EXPECT_DOUBLE_EQ(full.cell_diameter, 2e-3);
  EXPECT_GT(full.particles, 2e5);  // "~300 000 particles" for the chapter's cell
  EXPECT_LT(full.particles, 5e5);
  EXPECT_EQ(full.projections, 2000);
  EXPECT_TRUE(find_preset("full")->needs_explicit_option);

  const ScaledExperiment quick = scale_experiment(protocol, protocol.scan_defaults, *find_preset("quick"));
  EXPECT_NEAR(quick.particles, 3000, 1);
  // N ~ scale^3, a little more than that as the packing loosens in a narrower cell.
  EXPECT_GT(quick.cell_scale, std::cbrt(3000 / full.particles));
  EXPECT_LT(quick.cell_scale, 1.05 * std::cbrt(3000 / full.particles));
  EXPECT_DOUBLE_EQ(quick.cell_diameter, 2e-3 * quick.cell_scale);
  EXPECT_NEAR(quick.fill_height / quick.cell_diameter, 2.1 / 2.0, 1e-12);  // geometrically similar
  EXPECT_EQ(quick.projections, 300);
  EXPECT_DOUBLE_EQ(quick.voxel_size, 2.2e-6);  // the particles keep their size and their voxels
  EXPECT_NEAR(quick.voxels_x, 256, 0.1 * 256);  // the "~256^3 voxels"
  EXPECT_NEAR(quick.voxels_z, 256, 0.1 * 256);

  const ScaledExperiment standard =
      scale_experiment(protocol, protocol.scan_defaults, *find_preset("standard"));
  EXPECT_NEAR(standard.particles, 30000, 1);
  EXPECT_EQ(standard.projections, 800);
  EXPECT_EQ(find_preset("huge"), nullptr);
}

TEST(Presets, DemEstimateFollowsTheDesignFormulas) {
  const Material glass = material_defaults(MaterialKind::glass_beads);
  const SizeDistribution size;  // 20/30/40 um
  const DemEstimate e = estimate_dem_time_step(glass, size, 500);
  // Real k_n = 4/3 E x50/2 = 2.96e5 N/m is scaled down to 1e5 P x50 = 1500 N/m.
  EXPECT_NEAR(e.stiffness, 1500, 1e-9);
  EXPECT_NEAR(e.stiffness_ratio, 1e5, 1e-6);
  const double mass = 2500 * std::numbers::pi / 6 * std::pow(20e-6, 3);
  EXPECT_NEAR(e.collision_time, std::numbers::pi * std::sqrt(mass / 2 / 1500), 1e-18);
  EXPECT_NEAR(e.time_step, e.collision_time / 20, 1e-20);
  EXPECT_NEAR(e.overlap_ratio, 1e-5, 1e-15);
  // KCl's measured contact stiffness is below the cap at 30 kPa and is used as it is.
  const DemEstimate kcl = estimate_dem_time_step(material_defaults(MaterialKind::kcl), size, 30e3);
  EXPECT_NEAR(kcl.stiffness, 9.8e3, 1e-9);
}

TEST(Presets, PlanSummaryCountsDemStepsFromTheCompressedTime) {
  const ProtocolResult result = load_protocol(kProtocols + "short.yaml");
  ASSERT_TRUE(result.is_valid());
  std::vector<Problem> problems;
  const Timeline timeline = expand(result.protocol, problems);
  const PlanSummary s = summarize(result.protocol, timeline, *find_preset("quick"));
  double driven = 0;
  std::int64_t projections = 0;
  for (std::size_t i = 0; i < timeline.actions.size(); ++i) {
    const auto& a = timeline.actions[i].action;
    const bool is_driven = std::holds_alternative<ShearMove>(a) || std::holds_alternative<SetLoad>(a);
    if (is_driven) driven += timeline.actions[i].duration;
    EXPECT_EQ(s.costs[i].simulated_time,
              is_driven ? timeline.actions[i].duration / s.compression.factor : 0.0);
    EXPECT_NEAR(s.costs[i].dem_steps, std::ceil(s.costs[i].simulated_time / s.dem.time_step), 0.5);
    projections += s.costs[i].projections;
  }
  // Scans and holds are rests: only loading and shearing are integrated.
  EXPECT_NEAR(s.simulated_time, driven / s.compression.factor, 1e-12);
  EXPECT_EQ(projections, 6 * 300);
  EXPECT_EQ(s.projections, projections);
  EXPECT_NEAR(s.compression.inertial_number, 1e-3, 1e-12);
  EXPECT_GT(s.bytes, 6 * 4.0 * s.scaled.voxels_x * s.scaled.voxels_x * s.scaled.voxels_z);

  // Run time from the given throughputs: DEM (pour included) per particle-step, CT per bead-view
  // and per back-projected voxel and view. Halving every throughput doubles every part.
  Throughput t;
  t.particle_steps_per_second = 1e6, t.bead_views_per_second = 2e6, t.backprojection_updates_per_second = 1e9;
  t.preparation_steps = 1e5;
  const PlanSummary a = summarize(result.protocol, timeline, *find_preset("quick"), {}, t);
  const double voxels = static_cast<double>(a.scaled.voxels_x * a.scaled.voxels_x * a.scaled.voxels_z);
  EXPECT_NEAR(a.run_time_dem, (1e5 + a.dem_steps) * a.scaled.particles / 1e6, 1e-9 * a.run_time_dem);
  EXPECT_NEAR(a.run_time_ct, 1800 * (a.scaled.particles / 2e6 + voxels / 1e9), 1e-9 * a.run_time_ct);
  EXPECT_DOUBLE_EQ(a.run_time, a.run_time_dem + a.run_time_ct);
  t.particle_steps_per_second /= 2, t.bead_views_per_second /= 2, t.backprojection_updates_per_second /= 2;
  EXPECT_NEAR(summarize(result.protocol, timeline, *find_preset("quick"), {}, t).run_time, 2 * a.run_time,
              1e-9 * a.run_time);
}

}  // namespace
}  // namespace vmst::instrument
