// A DEM run interrupted after a checkpoint and resumed from the session ends exactly like the
// uninterrupted run. "Exactly": bitwise, for the DEM state (every true particle table), the
// sensor logs and the clocks. dem/'s rule is bitwise reproducibility for a fixed thread count,
// and both runs here use the same threads, so nothing is left to a tolerance.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "vmst/instrument/join/ct_scanner.h"
#include "vmst/instrument/join/dem_cell.h"
#include "vmst/instrument/plan_summary.h"
#include "vmst/instrument/run.h"
#include "vmst/xray/materials.h"

namespace vmst::instrument {
namespace {

namespace fs = std::filesystem;

// Load fast, three scans with checkpoints, two small shears: a run of seconds on ~300 beads.
constexpr const char* kTinyProtocol = R"(name: tiny_resume
seed: 11
sample:
  material: glass_beads
  size: {uniform: [27 um, 32 um]}
  cell_diameter: 2 mm
  fill_height: 2.1 mm
  preparation: sieving
scan: {projections: 100, voxel: 2.2 um, exposure: 1 s}
steps:
  - set_load: {mode: stress, target: 0.5 kPa, rate: 5 kPa/s, tolerance: 0.05 kPa, settle: 1 s}
  - scan
  - checkpoint
  - shear: {by: 0.5 deg, velocity: 1 deg/s}
  - scan
  - checkpoint
  - shear: {by: 0.5 deg, velocity: 1 deg/s}
  - scan
  - checkpoint
)";

// A fingerprint of the particles instead of a tomogram; throws at scan `fail_at`, as a crash would.
class FingerprintScanner : public Scanner {
 public:
  int fail_at = -1, scans = 0;
  Volume scan(const analysis::ParticleTable& p, const ScanSettings& settings, std::int64_t, const ImagingErrors&) override {
    if (scans++ == fail_at) throw std::runtime_error("the scanner crashed");
    Volume v;
    v.dims = {1, 1, 3};
    v.voxel_size = settings.voxel_size;
    double sum[3] = {0, 0, 0};
    for (std::size_t i = 0; i < p.size(); ++i) sum[0] += p.x[i], sum[1] += p.y[i], sum[2] += p.z[i];
    for (double s : sum) v.data.push_back(static_cast<float>(s));
    return v;
  }
};

struct TinyRun {
  Protocol protocol;
  Timeline timeline;
  PlanSummary plan;
  RunConfig config;
};

TinyRun setup(const fs::path& dir, const std::string& material = "glass_beads") {
  fs::create_directories(dir);
  const fs::path file = dir / "tiny_resume.yaml";
  std::string text = kTinyProtocol;
  text.replace(text.find("glass_beads"), 11, material);
  std::ofstream(file) << text;
  TinyRun s;
  ProtocolResult loaded = load_protocol(file.string());
  EXPECT_TRUE(loaded.is_valid());
  s.protocol = loaded.protocol;
  std::vector<Problem> problems;
  s.timeline = expand(s.protocol, problems);
  TimeCompressionParams compression;
  compression.max_inertial_number = 5e-3;  // the quick preset's bound
  s.plan = summarize(s.protocol, s.timeline, *find_preset("tiny"), compression);
  s.config = run_config(s.plan);
  return s;
}

TEST(DemResume, AKilledRunResumedFromItsCheckpointEndsBitwiseLikeTheUninterruptedOne) {
  const fs::path root = fs::temp_directory_path() / ("vmst_dem_resume_" + std::to_string(getpid()));
  fs::remove_all(root);
  TinyRun s = setup(root);
  join::DemCell cell(s.protocol, s.plan.scaled, {});
  s.config.controller.cycle = kDemStepsPerCycle * cell.time_step();
  const std::vector<std::uint8_t> poured = cell.save();

  const fs::path whole = root / "whole", broken = root / "broken";
  {
    FingerprintScanner scanner;
    ProtocolRun run(s.protocol, s.timeline, s.config, cell, scanner);
    SessionWriter session = SessionWriter::create(whole.string(), {});
    run.execute(session);
  }
  const analysis::ParticleTable end_whole = cell.particles();

  // The same poured bed, interrupted at the third scan (step 7), after the checkpoint of step 5.
  cell.restore(poured);
  {
    FingerprintScanner scanner;
    scanner.fail_at = 2;
    ProtocolRun run(s.protocol, s.timeline, s.config, cell, scanner);
    SessionWriter session = SessionWriter::create(broken.string(), {});
    EXPECT_THROW(run.execute(session), std::runtime_error);
  }
  const SessionInfo interrupted = read_session_info(broken.string());
  ASSERT_EQ(interrupted.steps.size(), 7u);
  ASSERT_EQ(interrupted.last_checkpoint, 5);
  // The cell moved on after the checkpoint (the shear of step 6): the resume must undo that.
  {
    FingerprintScanner scanner;
    ProtocolRun run(s.protocol, s.timeline, s.config, cell, scanner);
    const std::int64_t keep = run.restore_from(broken.string());
    ASSERT_EQ(keep, 6);
    SessionWriter session = SessionWriter::resume(broken.string(), keep);
    run.execute(session);
    EXPECT_EQ(scanner.scans, 1);
  }
  const analysis::ParticleTable end_resumed = cell.particles();

  const SessionInfo a = read_session_info(whole.string()), b = read_session_info(broken.string());
  ASSERT_EQ(a.steps.size(), s.timeline.actions.size());
  ASSERT_EQ(b.steps.size(), a.steps.size());
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(a.steps.size()); ++i) {
    const StepRecord x = read_step(whole.string(), i), y = read_step(broken.string(), i);
    EXPECT_EQ(x.instrument_end, y.instrument_end) << i;
    EXPECT_EQ(x.simulated_time, y.simulated_time) << i;
    for (int k = 0; k < kSensorCount; ++k) EXPECT_EQ(x.sensors[k].value, y.sensors[k].value) << i << " " << k;
    ASSERT_EQ(x.tomogram.has_value(), y.tomogram.has_value()) << i;
    if (x.tomogram) {
      EXPECT_EQ(x.tomogram->data, y.tomogram->data) << i;
    }
    const analysis::ParticleTable p = read_truth(whole.string(), i).particles, q = read_truth(broken.string(), i).particles;
    EXPECT_EQ(p.id, q.id) << i;
    EXPECT_EQ(p.x, q.x) << i;
    EXPECT_EQ(p.y, q.y) << i;
    EXPECT_EQ(p.z, q.z) << i;
  }
  EXPECT_EQ(end_whole.x, end_resumed.x);
  EXPECT_EQ(end_whole.z, end_resumed.z);
  // The run did something: the beads turned and the load was reached.
  const StepRecord last = read_step(whole.string(), 7);
  EXPECT_NEAR(last.angle, 1.0 * M_PI / 180, 1e-12);
  EXPECT_NE(read_truth(whole.string(), 2).particles.x, read_truth(whole.string(), 8).particles.x);
  fs::remove_all(root);
}

// KCl through the whole chain: model 3 contacts, the load reached and held, scans as rests that
// age the contacts (the caking time compressed with the clock), the protocol to its end.
TEST(DemResume, AKclProtocolRunsToTheEndOnTheElastoplasticCementLaw) {
  const fs::path root = fs::temp_directory_path() / ("vmst_dem_kcl_" + std::to_string(getpid()));
  fs::remove_all(root);
  TinyRun s = setup(root, "kcl");
  ASSERT_EQ(s.protocol.sample.material.kind, MaterialKind::kcl);
  join::DemCellParams params;
  params.time_compression = s.config.time_compression;
  join::DemCell cell(s.protocol, s.plan.scaled, params);
  EXPECT_EQ(cell.figures().contact_law, "elastoplastic_cement");
  // The virtual CT sees KCl beads (7.5 /cm at 27.5 keV), not glass.
  const join::CtScanner ct(cell, join::tomogram_grid(s.plan.scaled, cell), 50e-6, 1);
  EXPECT_EQ(ct.scene(cell.particles()).materials.at(0).formula, xray::potassium_chloride().formula);
  EXPECT_DOUBLE_EQ(cell.figures().caking_time, 15 * 60.0 / s.config.time_compression);
  s.config.controller.cycle = kDemStepsPerCycle * cell.time_step();
  FingerprintScanner scanner;
  ProtocolRun run(s.protocol, s.timeline, s.config, cell, scanner);
  SessionWriter session = SessionWriter::create((root / "kcl").string(), {});
  run.execute(session);
  EXPECT_EQ(session.completed_steps(), static_cast<std::int64_t>(s.timeline.actions.size()));
  EXPECT_EQ(scanner.scans, 3);
  // The servo holds 0.5 kPa on the upper piston (the set_load tolerance) through the shears.
  const double area = M_PI * std::pow(0.5 * s.plan.scaled.cell_diameter, 2);
  EXPECT_NEAR(cell.normal_force() / area, 500, 50);
  EXPECT_NEAR(cell.upper_angle(), 1.0 * M_PI / 180, 1e-9);
  fs::remove_all(root);
}

}  // namespace
}  // namespace vmst::instrument
