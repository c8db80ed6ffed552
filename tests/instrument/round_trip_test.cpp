// The round trip (issue 6): a small virtual experiment through the joined DEM cell and
// virtual CT, then the analysis of its tomograms scored against the ground truth with the
// issue's thresholds. Small size: ~600 beads, one set of two 0.5 deg steps and one 5 deg step.
#include "vmst/instrument/join/round_trip.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <numbers>

#include "vmst/instrument/join/ct_scanner.h"
#include "vmst/instrument/join/dem_cell.h"
#include "vmst/instrument/join/prepared_run.h"
#include "vmst/instrument/plan_summary.h"

namespace vmst::instrument {
namespace {

namespace fs = std::filesystem;
constexpr double kDeg = std::numbers::pi / 180;

const char* kTiny = R"(name: tiny
seed: 3
sample:
  material: glass_beads
  size: {x10: 27 um, x50: 30 um, x90: 32 um}
  cell_diameter: 2 mm
  fill_height: 2.1 mm
scan:
  projections: 2000
  voxel: 2.2 um
  exposure: 5 s
steps:
  - set_load: {mode: stress, target: 0.5 kPa, rate: 0.5 kPa/s, tolerance: 0.05 kPa, settle: 5 s}
  - scan
  - torsion_series:
      velocity: 0.1 deg/s
      segments:
        - {step: 0.5 deg, to: 1 deg}
        - {step: 5 deg, to: 6 deg}
      after_each:
        - scan
)";

// The analysis knows what an experimenter knows: the capillary radius and the protocol's size
// distribution (the smallest beads set the marker mask); the truth only scores it. Before the
// segmentation took the capillary and the smallest beads into account, this scored recall 87 %,
// centre RMS 1.0-1.2 voxel (the wall merged with the beads touching it; a mask of the median
// bead let larger neighbours swallow the small ones).
TEST(RoundTrip, TomogramsReproduceTheTruthWithinTheIssueThresholds) {
  ProtocolResult parsed = parse_protocol(kTiny, "tiny.yaml");
  ASSERT_TRUE(parsed.is_valid()) << parsed.problems.front().to_string();
  const Protocol& protocol = parsed.protocol;
  std::vector<Problem> problems;
  const Timeline timeline = expand(protocol, problems);
  Preset preset = *find_preset("quick");
  preset.particles = 600;
  preset.projection_fraction = 0.1;
  TimeCompressionParams compression;
  compression.max_inertial_number = 5e-3;
  const PlanSummary plan = summarize(protocol, timeline, preset, compression);
  join::DemCell cell(protocol, plan.scaled, {});
  const join::TomogramGrid grid = join::tomogram_grid(plan.scaled, cell);
  join::CtScanner scanner(cell, grid, 50e-6 * plan.scaled.cell_scale, protocol.seed);
  RunConfig config = run_config(plan);
  config.controller.cycle = kDemStepsPerCycle * cell.time_step();
  config.controller.servo.max_speed = 0.02;
  SessionMetadata metadata = session_metadata(protocol, timeline, plan, config, "test");
  // The cell's parameters as vmst run records them (the piston face and the vanes' outline,
  // which the segmentation sets aside, and the tomogram grid).
  join::add_cell_parameters(metadata, protocol, cell.figures(), grid);
  const fs::path dir = fs::temp_directory_path() / ("vmst_round_trip_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  SessionWriter session = SessionWriter::create(dir.string(), metadata);
  ProtocolRun run(protocol, timeline, config, cell, scanner);
  run.execute(session);

  const join::RoundTrip result = join::analyze_session(dir.string(), true);
  ASSERT_EQ(result.steps.size(), 4u);
  for (const join::StepScore& s : result.steps) {
    SCOPED_TRACE("step " + std::to_string(s.step));
    std::printf("step %lld: truth %zu found %zu recall %.4f precision %.4f rms %.3f %.3f %.3f bias %.3f %.3f %.3f vox, "
                "links %.4f purity %.4f\n",
                static_cast<long long>(s.step), s.detection.truth, s.detection.found, s.detection.recall,
                s.detection.precision, s.rms_voxels[0], s.rms_voxels[1], s.rms_voxels[2],
                s.detection.bias[0] / grid.voxel_size, s.detection.bias[1] / grid.voxel_size,
                s.detection.bias[2] / grid.voxel_size, s.links.efficiency, s.links.purity);
    EXPECT_GE(s.detection.recall, 0.995);
    EXPECT_GE(s.detection.precision, 0.995);
    for (int k = 0; k < 3; ++k) EXPECT_LE(s.rms_voxels[k], 0.2) << "axis " << k;
    if (!s.has_link) continue;
    const bool is_small = std::abs(s.step_angle) < 1 * kDeg;
    EXPECT_GE(s.links.efficiency, is_small ? 0.99 : 0.97);
    EXPECT_GE(s.links.purity, is_small ? 0.995 : 0.99);
  }
  const double d = protocol.sample.size.median();
  std::printf("band: z_sb %.1f um w_sb %.1f um; true z_sb %.1f um w_sb %.1f um\n", result.band.z_sb * 1e6,
              result.band.w_sb * 1e6, result.true_band.z_sb * 1e6, result.true_band.w_sb * 1e6);
  EXPECT_NEAR(result.band.z_sb, result.true_band.z_sb, d);
  EXPECT_NEAR(result.band.w_sb, result.true_band.w_sb, 0.15 * result.true_band.w_sb);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace vmst::instrument
