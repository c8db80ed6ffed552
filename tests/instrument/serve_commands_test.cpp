// Conformance of every command of vmst serve's instrument channel, table-driven: a valid use,
// an out-of-range value (-222), a use in the wrong state (-221), an unknown header (-113); the
// control channel; and the served session against a protocol run of its replay protocol.
#include <gtest/gtest.h>

#include <chrono>
#include <numbers>
#include <set>
#include <thread>

#include "serve_replay.h"
#include "vmst/instrument/plan_summary.h"

namespace vmst::instrument::serve {
namespace {

using namespace error_code;
using testing::ServedModel;
constexpr double kDeg = std::numbers::pi / 180;

enum class State { idle, holding, scanning };

void bring_to(ServedModel& m, State state) {
  if (state != State::idle) {
    m.send("LOAD:SETT 2;:LOAD:STR 500");
    ASSERT_EQ(m.send("*OPC?"), "1");
    ASSERT_EQ(m.send("INST:STAT?"), "HOLDING");
  }
  if (state == State::scanning) {
    m.backdoor("SIM:SPE 1");  // a scan of 100 x 100 s takes hours of wall time
    m.send("SCAN:EXP 100;STAR");
    ASSERT_EQ(m.send("INST:STAT?"), "SCANNING");
  }
  while (m.error() != 0) {
  }
}

struct Case {
  const char* pattern;       // the table entry it covers
  State state;               // where the valid use is tried
  const char* valid;         // accepted without error
  const char* out_of_range;  // -222, or nullptr when no value can be out of range
  const char* wrong_state;   // -221 when tried idle (or, for loads, while a move runs; an abort: no scan), or nullptr
  int other_code = 0;        // a further error of the command: `other` gives it
  const char* other = nullptr;
};

const Case kCases[] = {
    {"*IDN", State::idle, "*IDN?", nullptr, nullptr, kParameterNotAllowed, "*IDN? 1"},
    {"*CLS", State::idle, "*CLS", nullptr, nullptr},
    {"*ESR", State::idle, "*ESR?", nullptr, nullptr},
    {"*ESE", State::idle, "*ESE 36;*ESE?", "*ESE 256", nullptr, kMissingParameter, "*ESE"},
    {"*SRE", State::idle, "*SRE 32;*SRE?", "*SRE -1", nullptr},
    {"*STB", State::idle, "*STB?", nullptr, nullptr},
    {"SYSTem:ERRor[:NEXT]", State::idle, "SYST:ERR?;:SYSTEM:ERROR:NEXT?", nullptr, nullptr},
    {"SYSTem:ERRor:COUNt", State::idle, "SYST:ERR:COUN?", nullptr, nullptr},
    {"SYSTem:VERSion", State::idle, "SYST:VERS?", nullptr, nullptr},
    {"SYSTem:HELP:HEADers", State::idle, "SYST:HELP:HEAD?", nullptr, nullptr},
    {"*RST", State::holding, "*RST", nullptr, nullptr},
    {"*OPC", State::idle, "*OPC;*OPC?", nullptr, nullptr},
    {"*WAI", State::holding, "SHE:STEP 0.2;*WAI", nullptr, nullptr},
    {"*TST", State::idle, "*TST?", nullptr, nullptr},
    {"STATus:OPERation[:EVENt]", State::idle, "STAT:OPER?;:STAT:OPER:EVEN?", nullptr, nullptr},
    {"STATus:OPERation:CONDition", State::idle, "STAT:OPER:COND?", nullptr, nullptr},
    {"STATus:OPERation:ENABle", State::idle, "STAT:OPER:ENAB 8;ENAB?", "STAT:OPER:ENAB 40000", nullptr},
    {"STATus:QUEStionable[:EVENt]", State::idle, "STAT:QUES?", nullptr, nullptr},
    {"STATus:QUEStionable:CONDition", State::idle, "STAT:QUES:COND?", nullptr, nullptr},
    {"STATus:QUEStionable:ENABle", State::idle, "STAT:QUES:ENAB #H200", "STAT:QUES:ENAB -3", nullptr},
    {"STATus:PRESet", State::idle, "STAT:PRES", nullptr, nullptr},
    {"LOAD:MODE", State::holding, "LOAD:MODE POS;*WAI;:LOAD:MODE?", nullptr, "LOAD:MODE POS",
     kIllegalParameterValue, "LOAD:MODE STRAIN"},
    {"LOAD:STRess[:SETPoint]", State::idle, "LOAD:STR 0.6 kPa;STR?", "LOAD:STR 45 kPa", nullptr,
     kInvalidSuffix, "LOAD:STR 0.6 kPa/s"},
    {"LOAD:RATE", State::idle, "LOAD:RATE 50;RATE?", "LOAD:RATE -1", nullptr},
    {"LOAD:TOLerance", State::idle, "LOAD:TOL 10;TOL?", "LOAD:TOL -1", nullptr},
    {"LOAD:SETTle[:TIME]", State::idle, "LOAD:SETT 10;SETT:TIME?", "LOAD:SETT -5", nullptr},
    {"SHEar:VELocity", State::idle, "SHE:VEL 0.5;VEL?", "SHE:VEL 0", nullptr},
    {"SHEar:ANGLe[:TARGet]", State::holding, "SHE:ANGL 1;*WAI;:SHE:ANGL?", "SHE:ANGL 4000", "SHE:ANGL 1"},
    {"SHEar:STEP", State::holding, "SHE:STEP 0.5", "SHE:STEP 5000", "SHE:STEP 0.5", kDataTypeError,
     "SHE:STEP \"1\""},
    {"SHEar:STOP", State::holding, "SHE:STOP", nullptr, nullptr},
    {"HOLD", State::holding, "HOLD 10 s", "HOLD 0", "HOLD 10"},
    {"SCAN:PROJections", State::idle, "SCAN:PROJ 50;PROJ?", "SCAN:PROJ 0", nullptr},
    {"SCAN:EXPosure", State::idle, "SCAN:EXP 1;EXP?", "SCAN:EXP 0", nullptr},
    {"SCAN:ARC", State::idle, "SCAN:ARC 180;ARC?", "SCAN:ARC -1", nullptr},
    {"SCAN:VOXel", State::idle, "SCAN:VOX 3 um;VOX?", "SCAN:VOX 0", nullptr},
    {"SCAN:PHOTons", State::idle, "SCAN:PHOT 1e4;PHOT?", "SCAN:PHOT 0", nullptr},
    {"SCAN:STARt", State::holding, "SCAN:STAR", "SCAN:EXP 1000;STAR", "SCAN:STAR"},
    {"SCAN:ABORt", State::scanning, "SCAN:ABOR", nullptr, "SCAN:ABOR"},
    {"SCAN:STATe", State::idle, "SCAN:STAT?", nullptr, nullptr},
    {"SCAN:RESult", State::idle, "SCAN:RES?", nullptr, nullptr},
    {"MEASure:FORCe", State::idle, "MEAS:FORC?", nullptr, nullptr},
    {"MEASure:STRess", State::idle, "MEAS:STR?", nullptr, nullptr},
    {"MEASure:TORQue", State::idle, "MEAS:TORQ?", nullptr, nullptr},
    {"MEASure:SHEar:STRess", State::idle, "MEAS:SHE:STR?", nullptr, nullptr},
    {"MEASure:POSition", State::idle, "MEAS:POS?", nullptr, nullptr},
    {"MEASure:ANGLe[:UPPer]", State::idle, "MEAS:ANGL?;ANGL:UPP?", nullptr, nullptr},
    {"MEASure:ANGLe:LOWer", State::idle, "MEAS:ANGL:LOW?", nullptr, nullptr},
    {"INSTrument:STATe", State::idle, "INST:STAT?", nullptr, nullptr},
    {"INSTrument:FAULt", State::idle, "INST:FAUL?", nullptr, nullptr},
    {"INSTrument:TIME", State::idle, "INST:TIME?", nullptr, nullptr},
    {"SESSion:LOG", State::idle, "SESS:LOG?", nullptr, nullptr},
    {"SESSion:STEPs", State::idle, "SESS:STEP?", nullptr, nullptr},
    {"SESSion:CHECkpoint", State::idle, "SESS:CHEC", nullptr, nullptr},
};

TEST(ServeConformance, EveryCommandOfTheTableHasACase) {
  ServedModel m("table");
  std::set<std::string> covered;
  for (const Case& c : kCases) covered.insert(c.pattern);
  for (const CommandEntry& e : m.channel->table().entries())
    EXPECT_TRUE(covered.count(e.pattern.text())) << e.pattern.text() << " has no conformance case";
  EXPECT_EQ(covered.size(), m.channel->table().entries().size());
}

TEST(ServeConformance, ValidOutOfRangeWrongStateAndUnknown) {
  for (const Case& c : kCases) {
    SCOPED_TRACE(c.pattern);
    {
      ServedModel m("valid");
      bring_to(m, c.state);
      m.send(c.valid);
      m.instrument->wait_idle(60);
      EXPECT_EQ(m.error(), 0) << c.valid;
      if (c.out_of_range) {
        m.send(c.out_of_range);
        EXPECT_EQ(m.error(), kDataOutOfRange) << c.out_of_range;
        EXPECT_EQ(m.error(), 0) << "one error only";
      }
      if (c.other) {
        m.send(c.other);
        EXPECT_EQ(m.error(), c.other_code) << c.other;
      }
      // Unknown: the first mnemonic misspelt, and the query or command form that does not exist.
      std::string header = c.valid;
      header = header.substr(0, header.find_first_of(" ;?"));
      std::string misspelt = header[0] == '*' ? "*X" : "X";
      misspelt.append(header, header[0] == '*' ? 1 : 0);
      m.send(misspelt + "?");
      EXPECT_EQ(m.error(), kUndefinedHeader) << misspelt;
      const CommandEntry* entry = m.channel->table().find(parse_message(header).commands.at(0));
      ASSERT_NE(entry, nullptr) << header;
      if (!entry->query) {
        m.send(header + "?");
        EXPECT_EQ(m.error(), kUndefinedHeader) << header << "?";
      }
      if (!entry->set) {
        m.send(header);
        EXPECT_EQ(m.error(), kUndefinedHeader) << header;
      }
      m.send(header + " 1;;");
      EXPECT_NE(m.error(), 0) << header << " 1;;";
    }
    if (c.wrong_state) {
      ServedModel m("wrong");
      bring_to(m, State::idle);
      m.send(c.wrong_state);
      EXPECT_EQ(m.error(), kSettingsConflict) << c.wrong_state;
      EXPECT_EQ(m.send("SESS:STEP?"), "0") << "a refused command records nothing";
    }
  }
}

TEST(ServeConformance, ALoadOrAMoveWhileAMoveRunsIsASettingsConflict) {
  ServedModel m("busy");
  bring_to(m, State::holding);
  m.backdoor("SIM:SPE 20");  // 20 instrument s per wall s: a 10 s move takes half a second
  m.send("SHE:VEL 0.1;STEP 1");
  EXPECT_EQ(m.send("INST:STAT?"), "SHEARING");
  EXPECT_EQ(std::stoi(m.send("STAT:OPER:COND?")) & operation::kSweeping, operation::kSweeping);
  for (const char* command : {"LOAD:STR 600", "SHE:STEP 1", "SCAN:STAR", "HOLD 5", "SESS:CHEC"}) {
    m.send(command);
    EXPECT_EQ(m.error(), kSettingsConflict) << command;
  }
  EXPECT_EQ(m.send("*OPC?"), "1");
  EXPECT_EQ(m.send("INST:STAT?"), "HOLDING");
  EXPECT_NEAR(std::stod(m.send("SHE:ANGL?")), 1.0, 1e-9);
  // The encoder's latest sample: taken at 0.5 Hz, so up to 2 s x 0.1 deg/s before the end.
  EXPECT_NEAR(std::stod(m.send("MEAS:ANGL?")), 0.9, 0.1 + 0.001);
  EXPECT_EQ(std::stoi(m.send("STAT:OPER?")) & operation::kSweeping, operation::kSweeping);  // latched
  EXPECT_EQ(std::stoi(m.send("STAT:OPER?")) & operation::kSweeping, 0);                     // read clears
}

TEST(ServeConformance, ErrorsQueueInOrderAndOverflow) {
  ServedModel m("queue");
  m.send("*CLS");
  m.send("FOO");
  m.send("LOAD:STR 45 kPa");
  m.send("SHE:STEP 1");
  EXPECT_EQ(m.send("SYST:ERR:COUN?"), "3");
  EXPECT_EQ(std::stoi(m.send("*ESR?")), esr::kCommandError | esr::kExecutionError);
  EXPECT_EQ(m.send("SYST:ERR?"), "-113,\"Undefined header;FOO\"");
  EXPECT_EQ(m.send("SYST:ERR?").substr(0, 5), "-222,");
  EXPECT_EQ(m.send("SYST:ERR?").substr(0, 5), "-221,");
  EXPECT_EQ(m.send("SYST:ERR?"), "0,\"No error\"");
  for (int i = 0; i < 50; ++i) m.send("NOPE");
  EXPECT_EQ(m.send("SYST:ERR:COUN?"), std::to_string(kErrorQueueDepth));
  for (std::size_t i = 0; i + 1 < kErrorQueueDepth; ++i) m.send("SYST:ERR?");
  EXPECT_EQ(m.send("SYST:ERR?"), "-350,\"Queue overflow\"");
  // A command error ends the message: the query after it is not answered.
  EXPECT_EQ(m.send("*IDN?;NOPE;*IDN?").find(';'), std::string::npos);
  EXPECT_EQ(m.error(), kUndefinedHeader);
  // An execution error does not: both replies arrive.
  EXPECT_EQ(m.send("SHE:VEL?;:LOAD:STR 45 kPa;:SHE:VEL?"), "0.1;0.1");
}

TEST(ServeControl, DropoutStallTruthAndSpeed) {
  ServedModel m("control");
  bring_to(m, State::holding);
  EXPECT_EQ(m.send("TRUT:FORC?"), "");  // no truth on the instrument channel
  EXPECT_EQ(m.error(), kUndefinedHeader);
  const double truth = std::stod(m.backdoor("TRUT:FORC?"));
  EXPECT_NEAR(truth, std::stod(m.send("MEAS:FORC?")), 2e-5);  // noise 2 uN, resolution 1 uN
  EXPECT_EQ(m.backdoor("TRUT:PART?"), "8");

  m.backdoor("FAUL:DROP FORC,ON");
  m.send("MEAS:FORC?");
  EXPECT_EQ(m.error(), kDataStale);
  m.send("MEAS:STR?");
  EXPECT_EQ(m.error(), kDataStale);
  EXPECT_EQ(std::stoi(m.send("STAT:QUES:COND?")), questionable::kDropout);
  m.backdoor("FAUL:DROP FORC,OFF");
  m.send("MEAS:FORC?");
  EXPECT_EQ(m.error(), 0);

  m.backdoor("FAUL:STAL ON");
  m.send("SHE:STEP 2;*WAI");
  EXPECT_EQ(m.send("INST:STAT?"), "FAULT");
  EXPECT_EQ(m.error(), kDriveStall);
  EXPECT_EQ(std::stoi(m.send("STAT:QUES:COND?")), questionable::kFault);
  EXPECT_EQ(m.send("*TST?"), "1");
  const double stalled_at = std::stod(m.send("SHE:ANGL?"));
  EXPECT_GT(stalled_at, 0);
  EXPECT_LT(stalled_at, 2);
  m.send("SHE:STEP 1");
  EXPECT_EQ(m.error(), kSettingsConflict);
  m.send("*RST");  // the injection is still on: the fault stays
  EXPECT_EQ(m.send("INST:STAT?"), "FAULT");
  m.backdoor("FAUL:STAL OFF");
  m.send("*RST");
  EXPECT_EQ(m.send("INST:STAT?"), "IDLE");
  m.send("LOAD:STR 500;*WAI");
  EXPECT_EQ(m.send("INST:STAT?"), "HOLDING");
  const std::string replay = m.instrument->replay_protocol();
  EXPECT_NE(replay.find("# the drive stalled here"), std::string::npos) << replay;
  EXPECT_NE(replay.find("  - reset\n"), std::string::npos) << replay;
  EXPECT_EQ(replay.find("left out"), std::string::npos) << replay;

  EXPECT_EQ(m.backdoor("SIM:SPE?"), "0");
  m.backdoor("SIM:SPE -1");
  EXPECT_EQ(m.control->status().pop_error().code, kDataOutOfRange);
  m.backdoor("FAUL:DRAG 2");
  EXPECT_EQ(m.control->status().pop_error().code, kDataOutOfRange);  // the effect's own range
}

TEST(ServeInstrument, LoadsAndMovesOutsideTheEnvelopeAreRefusedAndTheReplayPinsIt) {
  ServedModel m("envelope");
  m.send("LOAD:STR 1.5 kPa");  // within the instrument's limits, above the envelope's 1 kPa
  EXPECT_EQ(m.error(), kDataOutOfRange);
  m.send("LOAD:STR 0.4 kPa;*WAI");  // below its lowest
  EXPECT_EQ(m.error(), kDataOutOfRange);
  m.send("LOAD:STR 1 kPa;*WAI");
  EXPECT_EQ(m.error(), 0);
  m.send("SHE:VEL 2;STEP 1");
  EXPECT_EQ(m.error(), kDataOutOfRange);
  m.send("SHE:VEL 1;STEP 1;*WAI");
  EXPECT_EQ(m.error(), 0);
  EXPECT_EQ(m.send("SESS:STEP?"), "2");
  const ProtocolResult replay = parse_protocol(m.instrument->replay_protocol(), "replay.yaml");
  ASSERT_TRUE(replay.is_valid());
  EXPECT_DOUBLE_EQ(replay.protocol.envelope.lowest_stress, 500);
  EXPECT_DOUBLE_EQ(replay.protocol.envelope.highest_stress, 1000);
  EXPECT_DOUBLE_EQ(replay.protocol.envelope.fastest_rotation, 1 * kDeg);
}

// A pinned envelope sizes the run whatever the steps reach: the same compression and the same
// DEM stiffness as the steps that reach it.
TEST(ServeInstrument, APinnedEnvelopeSizesTheRunAsTheStepsThatReachIt) {
  const std::string head = R"(name: e
sample: {material: glass_beads, size: {x10: 20 um, x50: 30 um, x90: 40 um}}
)";
  const ProtocolResult reaching = parse_protocol(head + R"(steps:
  - set_load: {mode: stress, target: 0.5 kPa}
  - shear: {by: 1 deg, velocity: 1 deg/s}
  - set_load: {mode: stress, target: 2 kPa}
)", "a.yaml");
  const ProtocolResult pinned = parse_protocol(head + R"(envelope: {lowest_stress: 0.5 kPa, highest_stress: 2 kPa, fastest_rotation: 1 deg/s}
steps:
  - set_load: {mode: stress, target: 1 kPa}
  - shear: {by: 1 deg, velocity: 0.1 deg/s}
)", "b.yaml");
  ASSERT_TRUE(reaching.is_valid() && pinned.is_valid());
  std::vector<Problem> problems;
  const Timeline ta = expand(reaching.protocol, problems), tb = expand(pinned.protocol, problems);
  const Envelope ea = run_envelope(reaching.protocol, ta), eb = run_envelope(pinned.protocol, tb);
  EXPECT_EQ(ea.lowest_stress, eb.lowest_stress);
  EXPECT_EQ(ea.highest_stress, eb.highest_stress);
  EXPECT_EQ(ea.fastest_rotation, eb.fastest_rotation);
  const Preset& quick = *find_preset("quick");
  EXPECT_EQ(summarize(reaching.protocol, ta, quick).compression.factor,
            summarize(pinned.protocol, tb, quick).compression.factor);
  // Without the envelope the same steps give another compression: the pin is what matters.
  const ProtocolResult unpinned = parse_protocol(head + R"(steps:
  - set_load: {mode: stress, target: 1 kPa}
  - shear: {by: 1 deg, velocity: 0.1 deg/s}
)", "c.yaml");
  const Timeline tc = expand(unpinned.protocol, problems);
  EXPECT_NE(summarize(unpinned.protocol, tc, quick).compression.factor,
            summarize(pinned.protocol, tb, quick).compression.factor);
  const ProtocolResult bad =
      parse_protocol(head + "envelope: {lowest_stress: 3 kPa, highest_stress: 2 kPa}\nsteps: [checkpoint]\n", "d.yaml");
  EXPECT_FALSE(bad.is_valid());
}

TEST(ServeInstrument, StopEndsAMoveAndTheReplayShearsToTheAngleReached) {
  ServedModel m("stop");
  bring_to(m, State::holding);
  m.backdoor("SIM:SPE 10");
  m.send("SHE:VEL 0.1;STEP 5");  // 50 s of instrument time: 5 s of wall time
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  m.send("SHE:STOP");
  EXPECT_EQ(m.send("*OPC?"), "1");
  const double angle = std::stod(m.send("SHE:ANGL?"));
  EXPECT_GT(angle, 0.05);
  EXPECT_LT(angle, 4.5);
  EXPECT_EQ(m.send("INST:STAT?"), "HOLDING");
  EXPECT_EQ(m.error(), 0);
  const std::string replay = m.instrument->replay_protocol();
  char expected[64];
  std::snprintf(expected, sizeof expected, "to: %.17g rad", m.instrument->snapshot().commanded_angle);
  EXPECT_NE(replay.find(expected), std::string::npos) << replay;
  EXPECT_NEAR(m.instrument->snapshot().commanded_angle, angle * kDeg, 1e-9);
}

TEST(ServeInstrument, ShutdownDuringAMoveRecordsTheStepAndStops) {
  ServedModel m("shutdown");
  bring_to(m, State::holding);
  m.backdoor("SIM:SPE 1");
  m.send("SHE:VEL 0.1;STEP 5");
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  m.instrument->shutdown();
  const Snapshot s = m.instrument->snapshot();
  EXPECT_FALSE(s.is_busy);
  EXPECT_EQ(s.steps, 2);  // the load and the stopped move
  EXPECT_LT(s.commanded_angle, 5 * kDeg);
  m.send("SHE:STEP 1");
  EXPECT_EQ(m.error(), kExecutionError);  // shutting down
}

// The served session is a protocol run of its replay protocol: same sensor series, same truth.
TEST(ServeInstrument, TheReplayProtocolReproducesTheServedSession) {
  ServedModel m("replay");
  const char* script[] = {
      "*RST;*CLS", "LOAD:RATE 100;TOL 10;SETT 5", "LOAD:STR 500", "*OPC?", "SHE:VEL 1;STEP 2", "*OPC?",
      "SCAN:PROJ 30;EXP 0.2;STAR", "*OPC?", "SESS:CHEC", "*OPC?", "HOLD 30", "*OPC?",
  };
  for (const char* line : script) m.send(line);
  m.backdoor("FAUL:DRAG 0.3;BIAS:FORC 1e-5");
  m.instrument->wait_idle(60);
  for (const char* line : {"SHE:ANGL 0.5 deg", "*OPC?", "LOAD:STR 0.8 kPa", "*OPC?", "SCAN:STAR", "*OPC?"}) m.send(line);
  EXPECT_EQ(m.error(), 0);
  EXPECT_EQ(m.control->status().pop_error().code, 0);
  testing::expect_replay_reproduces(m, 10);
  // The drag and the bias are in the session: the lower piston turned, the force reads high.
  EXPECT_GT(std::fabs(m.cell.lower), 0.1 * kDeg);
}

// *RST mid-session, once from a held load and once to recover from an injected drive stall
// (with a checkpoint taken in fault): the replay protocol holds the whole session, each reset
// a `reset` step, and replays to the same session.
TEST(ServeInstrument, ASessionWithResetsAndAFaultReplaysWhole) {
  ServedModel m("reset");
  for (const char* line : {"LOAD:RATE 100;TOL 10;SETT 5", "LOAD:STR 500", "*OPC?", "SHE:VEL 1;STEP 2", "*OPC?",
                           "SCAN:PROJ 30;EXP 0.2;STAR", "*OPC?", "*RST"})
    m.send(line);
  EXPECT_EQ(m.send("INST:STAT?"), "IDLE");
  EXPECT_EQ(m.send("SESS:STEP?"), "4");
  for (const char* line : {"LOAD:RATE 100;TOL 10;SETT 5", "LOAD:STR 800", "*OPC?", "SHE:VEL 1;STEP 1", "*OPC?"})
    m.send(line);
  EXPECT_EQ(m.error(), 0);
  m.backdoor("FAUL:STAL ON");
  m.send("SHE:STEP 2;*WAI");
  EXPECT_EQ(m.send("INST:STAT?"), "FAULT");
  EXPECT_EQ(m.error(), kDriveStall);
  m.send("SESS:CHEC;*WAI");
  m.backdoor("FAUL:STAL OFF");
  m.send("*RST");
  EXPECT_EQ(m.send("INST:STAT?"), "IDLE");
  m.send("*RST");  // idle already: no step
  for (const char* line : {"LOAD:RATE 100;TOL 10;SETT 5", "LOAD:STR 500", "*OPC?", "SCAN:STAR", "*OPC?"}) m.send(line);
  EXPECT_EQ(m.error(), 0);
  const std::string replay = m.instrument->replay_protocol();
  EXPECT_EQ(replay.find("left out"), std::string::npos) << replay;
  EXPECT_EQ(read_step(m.directory.string(), 3).action, "reset");
  EXPECT_EQ(read_step(m.directory.string(), 8).action, "reset");
  testing::expect_replay_reproduces(m, 11);
}

// A protocol run goes on after a failed step only when a reset follows it.
TEST(ServeInstrument, AProtocolRunGoesOnAfterAFaultOnlyWhenAResetFollows) {
  const std::string head = std::string(testing::kServeModelProtocol);
  // A force sensor range of 2.5 mN: 0.5 kPa on the 1 mm cell radius (1.6 mN) is held, 1 kPa
  // faults (and the bed stays at 2.5 mN: a new load would fault at once, so a checkpoint follows).
  for (const bool has_reset : {false, true}) {
    SCOPED_TRACE(has_reset);
    const std::string text = head + "  - set_load: {mode: stress, target: 1 kPa}\n" +
                             "  - checkpoint\n" + (has_reset ? "  - reset\n" : "") +
                             "  - checkpoint\n";
    ProtocolResult parsed = parse_protocol(text, "fault.yaml");
    ASSERT_TRUE(parsed.is_valid()) << parsed.problems.front().to_string();
    std::vector<Problem> problems;
    const Timeline timeline = expand(parsed.protocol, problems);
    testing::ServeModelCell cell;
    testing::ServeModelScanner scanner;
    RunConfig config = testing::serve_model_config();
    config.controller.max_force = 2.5e-3;
    ProtocolRun run(parsed.protocol, timeline, config, cell, scanner);
    const auto directory = testing::fresh_directory("fault_run");
    {
      SessionWriter session = SessionWriter::create(directory.string(), {});
      if (has_reset) {
        EXPECT_NO_THROW(run.execute(session));
      } else {
        EXPECT_THROW(run.execute(session), RunError);
      }
    }
    const SessionInfo info = read_session_info(directory.string());
    EXPECT_EQ(info.steps.size(), has_reset ? 5u : 2u);
    EXPECT_EQ(run.controller().state(), has_reset ? ControllerState::idle : ControllerState::fault);
    std::filesystem::remove_all(directory);
  }
}

}  // namespace
}  // namespace vmst::instrument::serve
