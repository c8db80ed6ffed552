// The check that a served session is a protocol run of its replay protocol (tests only).
#pragma once

#include <gtest/gtest.h>

#include "serve_fixture.h"

namespace vmst::instrument::testing {

// Shuts the served instrument down, runs its replay protocol with `vmst run`'s ProtocolRun on a
// fresh model cell and expects the same session: `steps` steps, each with the same action,
// times, angle, sensor series, tomogram and truth (particles and checkpoint), bit for bit.
inline void expect_replay_reproduces(ServedModel& m, std::size_t steps) {
  const std::string replay = m.instrument->replay_protocol();
  m.instrument->shutdown();
  ProtocolResult parsed = parse_protocol(replay, "replay.yaml");
  ASSERT_TRUE(parsed.is_valid()) << replay << parsed.problems.front().to_string();
  std::vector<Problem> problems;
  const Timeline timeline = expand(parsed.protocol, problems);
  ServeModelCell cell;
  ServeModelScanner scanner;
  ProtocolRun run(parsed.protocol, timeline, serve_model_config(), cell, scanner);
  const auto directory = fresh_directory("replayed");
  {
    SessionWriter session = SessionWriter::create(directory.string(), {});
    try {
      run.execute(session);
    } catch (const RunError& error) {
      ADD_FAILURE() << error.what() << "\n" << replay;
    }
  }
  const SessionInfo served = read_session_info(m.directory.string());
  const SessionInfo replayed = read_session_info(directory.string());
  EXPECT_EQ(served.steps.size(), steps) << replay;
  ASSERT_EQ(replayed.steps.size(), served.steps.size()) << replay;
  for (std::size_t i = 0; i < served.steps.size(); ++i) {
    const StepRecord a = read_step(m.directory.string(), static_cast<std::int64_t>(i));
    const StepRecord b = read_step(directory.string(), static_cast<std::int64_t>(i));
    EXPECT_EQ(a.action, b.action) << i;
    EXPECT_EQ(a.instrument_start, b.instrument_start) << i;
    EXPECT_EQ(a.instrument_end, b.instrument_end) << i;
    EXPECT_EQ(a.angle, b.angle) << i;
    EXPECT_EQ(a.stress_setpoint, b.stress_setpoint) << i;
    for (int k = 0; k < kSensorCount; ++k) {
      EXPECT_EQ(a.sensors[k].time, b.sensors[k].time) << i << " " << k;
      EXPECT_EQ(a.sensors[k].value, b.sensors[k].value) << i << " " << k;
    }
    EXPECT_EQ(a.tomogram.has_value(), b.tomogram.has_value()) << i;
    if (a.tomogram && b.tomogram) {
      EXPECT_EQ(a.tomogram->data, b.tomogram->data) << i;
    }
    const StepTruth ta = read_truth(m.directory.string(), static_cast<std::int64_t>(i));
    const StepTruth tb = read_truth(directory.string(), static_cast<std::int64_t>(i));
    EXPECT_EQ(ta.particles.x, tb.particles.x) << i;
    EXPECT_EQ(ta.particles.y, tb.particles.y) << i;
    EXPECT_EQ(ta.checkpoint, tb.checkpoint) << i;
  }
  std::filesystem::remove_all(directory);
}

}  // namespace vmst::instrument::testing
