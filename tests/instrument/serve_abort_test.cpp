// SCAN:ABORt on the served model instrument: the scan ends at the instrument time reached, the
// instrument holds the load, the session records the step as scan_aborted without a tomogram,
// the status registers say so until a scan completes, and the replay protocol reproduces it.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <thread>

#include "serve_replay.h"

namespace vmst::instrument::serve {
namespace {

using namespace error_code;
using testing::ServedModel;

TEST(ServeAbort, AnAbortedScanHoldsTheLoadRecordsNoTomogramAndReplays) {
  ServedModel m("abort");
  for (const char* line : {"LOAD:RATE 100;TOL 10;SETT 5", "LOAD:STR 500", "*OPC?", "SCAN:PROJ 30;EXP 0.2;STAR", "*OPC?"})
    m.send(line);
  ASSERT_EQ(m.send("INST:STAT?"), "HOLDING");
  const std::string complete = m.send("SCAN:RES?");
  EXPECT_NE(complete.find("step_0001.h5"), std::string::npos) << complete;

  m.backdoor("SIM:SPE 100");  // 100 instrument s per wall s
  m.send("SCAN:EXP 10;STAR");  // 1.1 x 30 x 10 s = 330 s: 3.3 s of wall time
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(m.send("SCAN:STAT?"), "ACQ");
  EXPECT_EQ(m.send("INST:STAT?"), "SCANNING");
  EXPECT_EQ(std::stoi(m.send("STAT:OPER:COND?")) & operation::kMeasuring, operation::kMeasuring);
  m.send("SCAN:ABOR");
  EXPECT_EQ(m.send("*OPC?"), "1");
  EXPECT_EQ(m.error(), 0);
  EXPECT_EQ(m.send("INST:STAT?"), "HOLDING");
  EXPECT_EQ(m.send("SCAN:STAT?"), "ABOR");
  EXPECT_EQ(std::stoi(m.send("STAT:QUES:COND?")), questionable::kAborted);
  EXPECT_EQ(std::stoi(m.send("STAT:OPER:COND?")) & operation::kMeasuring, 0);
  EXPECT_EQ(m.send("SCAN:RES?"), complete) << "the last complete tomogram";
  EXPECT_EQ(m.send("SESS:STEP?"), "3");
  EXPECT_NEAR(std::stod(m.send("MEAS:STR?")), 500, 10);  // still under load
  m.send("SCAN:ABOR");
  EXPECT_EQ(m.error(), kSettingsConflict) << "no scan runs";

  const StepRecord aborted = read_step(m.directory.string(), 2);
  EXPECT_EQ(aborted.action, "scan_aborted");
  EXPECT_FALSE(aborted.tomogram.has_value());
  EXPECT_FALSE(aborted.projections.has_value());
  // Aborted after 0.3 s of wall time at 100x: 30 s of the 330, with room for a busy machine.
  const double ran = aborted.instrument_end - aborted.instrument_start;
  EXPECT_GT(ran, 10);
  EXPECT_LT(ran, 320);
  EXPECT_EQ(read_truth(m.directory.string(), 2).particles.size(), 8u) << "the sample as the scan saw it";

  m.send("SCAN:EXP 0.2;STAR;*WAI");  // a complete scan clears the condition
  EXPECT_EQ(m.send("SCAN:STAT?"), "IDLE");
  EXPECT_EQ(std::stoi(m.send("STAT:QUES:COND?")), 0);
  EXPECT_EQ(std::stoi(m.send("STAT:QUES?")), questionable::kAborted) << "latched in the event register";
  EXPECT_NE(m.send("SCAN:RES?").find("step_0003.h5"), std::string::npos);
  EXPECT_NE(m.instrument->replay_protocol().find("aborted_after: "), std::string::npos);
  testing::expect_replay_reproduces(m, 4);
}

// A protocol's aborted scan: its duration in the plan, no scan index, and bounds checked.
TEST(ServeAbort, AProtocolScanStepMayHaveBeenAbortedWithinItsDuration) {
  const std::string head = std::string(testing::kServeModelProtocol);
  const ProtocolResult ok = parse_protocol(head + "  - scan: {projections: 10, exposure: 1 s, aborted_after: 4 s}\n", "a.yaml");
  ASSERT_TRUE(ok.is_valid()) << ok.problems.front().to_string();
  std::vector<Problem> problems;
  const Timeline timeline = expand(ok.protocol, problems);
  ASSERT_EQ(timeline.actions.size(), 2u);
  EXPECT_EQ(timeline.actions[1].duration, 4);
  EXPECT_EQ(timeline.actions[1].scan_index, -1);
  EXPECT_EQ(timeline.scan_count, 0);
  const ProtocolResult longer = parse_protocol(head + "  - scan: {projections: 10, exposure: 1 s, aborted_after: 12 s}\n", "b.yaml");
  ASSERT_EQ(longer.problems.size(), 1u);
  EXPECT_NE(longer.problems[0].message.find("longer than the scan"), std::string::npos);
  const ProtocolResult defaults = parse_protocol(
      "name: d\nscan: {aborted_after: 1 s}\nsteps:\n  - set_load: {mode: stress, target: 0.5 kPa}\n", "c.yaml");
  ASSERT_FALSE(defaults.problems.empty());
  EXPECT_TRUE(std::any_of(defaults.problems.begin(), defaults.problems.end(),
                          [](const Problem& p) { return p.field == "scan.aborted_after"; }));
}

}  // namespace
}  // namespace vmst::instrument::serve
