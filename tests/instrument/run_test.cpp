#include "vmst/instrument/run.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <numbers>

#include "model_plant.h"

namespace vmst::instrument {
namespace {

namespace fs = std::filesystem;
constexpr double kDeg = std::numbers::pi / 180;
const std::string kProtocols = std::string(VMST_SOURCE_DIR) + "/protocols/";

// The spring sample with particles that turn with the pistons (linearly in height, as in a
// sample sheared over its whole height) and a state that saves bit for bit.
class ModelCell : public testing::SpringModel<Cell> {
 public:
  ModelCell() {
    for (int i = 0; i < 20; ++i) {
      const double r = 0.1e-3 + 0.04e-3 * i, phi = 0.7 * i;
      x_.push_back(r * std::cos(phi));
      y_.push_back(r * std::sin(phi));
      z_.push_back(0.1e-3 * i);
    }
  }
  void advance(double dt) override {
    const double before_upper = upper, before_lower = lower;
    SpringModel<Cell>::advance(dt);
    for (std::size_t i = 0; i < x_.size(); ++i) {
      const double share = z_[i] / gap;
      const double turn = (lower - before_lower) + share * ((upper - before_upper) - (lower - before_lower));
      const double c = std::cos(turn), s = std::sin(turn);
      const double x = x_[i] * c - y_[i] * s, y = x_[i] * s + y_[i] * c;
      x_[i] = x, y_[i] = y;
    }
  }
  analysis::ParticleTable particles() const override {
    analysis::ParticleTable table;
    for (std::size_t i = 0; i < x_.size(); ++i) {
      table.id.push_back(static_cast<std::int64_t>(i));
      table.x.push_back(x_[i]);
      table.y.push_back(y_[i]);
      table.z.push_back(z_[i]);
      table.radius.push_back(15e-6);
      table.material.push_back(0);
    }
    return table;
  }
  std::vector<std::uint8_t> save() const override {
    std::vector<double> values{gap, upper, lower, aged, contact_gap};
    values.insert(values.end(), x_.begin(), x_.end());
    values.insert(values.end(), y_.begin(), y_.end());
    std::vector<std::uint8_t> bytes(values.size() * sizeof(double));
    std::memcpy(bytes.data(), values.data(), bytes.size());
    return bytes;
  }
  void restore(std::span<const std::uint8_t> bytes) override {
    std::vector<double> values(bytes.size() / sizeof(double));
    std::memcpy(values.data(), bytes.data(), bytes.size());
    gap = values[0], upper = values[1], lower = values[2], aged = values[3], contact_gap = values[4];
    const std::size_t n = x_.size();
    std::copy(values.begin() + 5, values.begin() + 5 + n, x_.begin());
    std::copy(values.begin() + 5 + n, values.begin() + 5 + 2 * n, y_.begin());
  }

 private:
  std::vector<double> x_, y_, z_;
};

// A "tomogram" that is a fingerprint of the particle positions and the scan.
class ModelScanner : public Scanner {
 public:
  int fail_at_scan = -1;  // throws on this scan (0-based), as a crash would interrupt a run
  int scans = 0;
  Volume scan(const analysis::ParticleTable& p, const ScanSettings& settings, std::int64_t projections, const ImagingErrors&) override {
    if (scans++ == fail_at_scan) throw std::runtime_error("the scanner crashed");
    Volume volume;
    volume.dims = {2, 2, 4};
    volume.voxel_size = settings.voxel_size;
    for (std::size_t i = 0; i < 16; ++i) {
      double v = static_cast<double>(projections);
      for (std::size_t k = 0; k < p.size(); ++k) v += (i % 2 ? p.x[k] : p.y[k]) * static_cast<double>(k + i);
      volume.data.push_back(static_cast<float>(v * 1e3));
    }
    return volume;
  }
};

RunConfig config() {
  RunConfig c;
  c.time_compression = 2000;
  c.projections = 300;
  // Sensors at 0.2 Hz: the logs of three-hour scans stay small enough for a quick test.
  for (SensorParams* p : {&c.sensors.normal_force, &c.sensors.torque, &c.sensors.axial_position,
                          &c.sensors.upper_angle, &c.sensors.lower_angle})
    p->sample_rate = 0.2;
  return c;
}

Protocol short_protocol() {
  ProtocolResult result = load_protocol(kProtocols + "short.yaml");
  EXPECT_TRUE(result.is_valid());
  return result.protocol;
}

fs::path fresh(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("vmst_run_test_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(dir);
  return dir;
}

TEST(Run, ShortProtocolRunsToTheEndWithATomogramPerScan) {
  const Protocol protocol = short_protocol();
  std::vector<Problem> problems;
  const Timeline timeline = expand(protocol, problems);
  ModelCell cell;
  ModelScanner scanner;
  ProtocolRun run(protocol, timeline, config(), cell, scanner);
  const fs::path dir = fresh("whole");
  SessionWriter session = SessionWriter::create(dir.string(), {});
  run.execute(session);
  const SessionInfo info = read_session_info(dir.string());
  ASSERT_EQ(info.steps.size(), timeline.actions.size());
  int tomograms = 0;
  for (std::size_t i = 0; i < info.steps.size(); ++i) {
    EXPECT_EQ(info.steps[i].action, action_name(timeline.actions[i].action));
    EXPECT_NEAR(info.steps[i].angle, timeline.actions[i].angle, 1e-12) << i;
    tomograms += !info.steps[i].tomogram_dims.empty();
  }
  EXPECT_EQ(tomograms, 6);
  EXPECT_EQ(scanner.scans, 6);
  EXPECT_NEAR(cell.upper, 11.5 * kDeg, 1e-12);
  EXPECT_NEAR(cell.normal_force() / (std::numbers::pi * 1e-6), 500, 10);
  // Instrument time: loading (approach + ramp + settle) plus the plan's shears and scans.
  EXPECT_NEAR(run.clock().instrument_time(), timeline.total_time, 5.0);
  EXPECT_NEAR(cell.aged, 6 * 11000.0 / 2000, 1e-9);  // six scans of rest, in simulated time
  fs::remove_all(dir);
}

TEST(Run, ResumeAfterACrashEndsExactlyLikeAnUninterruptedRun) {
  const Protocol protocol = short_protocol();
  std::vector<Problem> problems;
  const Timeline timeline = expand(protocol, problems);
  const fs::path whole = fresh("reference"), broken = fresh("broken");
  {
    ModelCell cell;
    ModelScanner scanner;
    ProtocolRun run(protocol, timeline, config(), cell, scanner);
    SessionWriter session = SessionWriter::create(whole.string(), {});
    run.execute(session);
  }
  {
    ModelCell cell;
    ModelScanner scanner;
    scanner.fail_at_scan = 4;
    ProtocolRun run(protocol, timeline, config(), cell, scanner);
    SessionWriter session = SessionWriter::create(broken.string(), {});
    EXPECT_THROW(run.execute(session), std::runtime_error);
  }
  const SessionInfo interrupted = read_session_info(broken.string());
  ASSERT_GT(interrupted.last_checkpoint, 0);
  ASSERT_LT(interrupted.steps.size(), timeline.actions.size());
  {
    ModelCell cell;  // a new process: nothing but the session survives
    ModelScanner scanner;
    ProtocolRun run(protocol, timeline, config(), cell, scanner);
    const std::int64_t keep = run.restore_from(broken.string());
    EXPECT_EQ(keep, interrupted.last_checkpoint + 1);
    SessionWriter session = SessionWriter::resume(broken.string(), keep);
    run.execute(session);
  }
  const SessionInfo a = read_session_info(whole.string()), b = read_session_info(broken.string());
  ASSERT_EQ(a.steps.size(), b.steps.size());
  for (std::size_t i = 0; i < a.steps.size(); ++i) {
    const StepRecord x = read_step(whole.string(), static_cast<std::int64_t>(i));
    const StepRecord y = read_step(broken.string(), static_cast<std::int64_t>(i));
    EXPECT_EQ(x.instrument_end, y.instrument_end) << i;
    EXPECT_EQ(x.simulated_time, y.simulated_time) << i;
    for (int k = 0; k < kSensorCount; ++k) {
      EXPECT_EQ(x.sensors[k].time, y.sensors[k].time) << i << " " << k;
      EXPECT_EQ(x.sensors[k].value, y.sensors[k].value) << i << " " << k;
    }
    ASSERT_EQ(x.tomogram.has_value(), y.tomogram.has_value());
    if (x.tomogram) {
      EXPECT_EQ(x.tomogram->data, y.tomogram->data) << i;
    }
    EXPECT_EQ(read_truth(whole.string(), static_cast<std::int64_t>(i)).particles.x,
              read_truth(broken.string(), static_cast<std::int64_t>(i)).particles.x);
  }
  fs::remove_all(whole);
  fs::remove_all(broken);
}

TEST(Run, SessionMetadataRecordsTheProtocolAndEveryParameter) {
  const Protocol protocol = short_protocol();
  std::vector<Problem> problems;
  const Timeline timeline = expand(protocol, problems);
  const PlanSummary plan = summarize(protocol, timeline, *find_preset("quick"));
  const RunConfig c = run_config(plan);
  EXPECT_DOUBLE_EQ(c.time_compression, plan.compression.factor);
  EXPECT_EQ(c.projections, 300);
  EXPECT_DOUBLE_EQ(c.controller.cell_radius, 0.5 * plan.scaled.cell_diameter);
  EXPECT_DOUBLE_EQ(c.controller.cycle, kDemStepsPerCycle * plan.dem.time_step);
  const SessionMetadata m = session_metadata(protocol, timeline, plan, c, "0.1.0");
  EXPECT_EQ(m.protocol_text, protocol.text);
  EXPECT_EQ(m.seed, 7u);
  EXPECT_EQ(m.preset, "quick");
  EXPECT_EQ(std::count(m.protocol_expanded.begin(), m.protocol_expanded.end(), '\n'),
            static_cast<std::ptrdiff_t>(timeline.actions.size()));
  for (const char* key :
       {"material = glass_beads", "clock.time_compression = ", "controller.servo.gain = 50 1/s",
        "sensors.normal_force.noise_sd = 2e-06 N", "cell.particles_estimated = "})
    EXPECT_NE(m.parameters.find(key), std::string::npos) << key << "\n" << m.parameters;
}

TEST(Run, AFaultStopsTheRunWithTheProtocolLineAndKeepsTheLog) {
  const Protocol protocol = short_protocol();
  std::vector<Problem> problems;
  const Timeline timeline = expand(protocol, problems);
  ModelCell cell;
  cell.stiffness = 0;  // an empty cell
  ModelScanner scanner;
  RunConfig c = config();
  c.controller.load_timeout = 1e4;
  ProtocolRun run(protocol, timeline, c, cell, scanner);
  const fs::path dir = fresh("fault");
  SessionWriter session = SessionWriter::create(dir.string(), {});
  try {
    run.execute(session);
    FAIL() << "an empty cell cannot be loaded";
  } catch (const RunError& error) {
    EXPECT_NE(
        std::string(error.what()).find("step 0 (set_load, line 21): fault: upper piston at its travel limit"),
        std::string::npos)
        << error.what();
  }
  ASSERT_EQ(session.completed_steps(), 1);  // the failing step is recorded: its log shows the fault
  const StepRecord failed = read_step(dir.string(), 0);
  ASSERT_FALSE(failed.sensors[static_cast<int>(SensorId::axial_position)].value.empty());
  // The last sample (every 5 s) is at most 5 s of travel above the limit: the piston closes at
  // max_speed in simulated time, max_speed / compression in instrument time.
  const auto& gap = failed.sensors[static_cast<int>(SensorId::axial_position)].value;
  const double travel = 5.0 * c.controller.servo.max_speed / c.time_compression;
  EXPECT_GE(gap.back(), c.controller.min_gap - 1e-7);
  EXPECT_LE(gap.back(), c.controller.min_gap + travel);
  EXPECT_GT(gap.front(), gap.back() + 1e-3);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace vmst::instrument
