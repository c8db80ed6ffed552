#include "vmst/instrument/protocol.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "vmst/instrument/plan.h"

namespace vmst::instrument {
namespace {

constexpr double kDeg = std::numbers::pi / 180;
const std::string kProtocols = std::string(VMST_SOURCE_DIR) + "/protocols/";

std::string all_problems(const ProtocolResult& result) {
  std::string text;
  for (const auto& p : result.problems) text += p.to_string() + "\n";
  return text;
}

TEST(Protocol, ReferenceExpandsToTwentySixScansAtTheChaptersAngles) {
  const ProtocolResult result = load_protocol(kProtocols + "reference.yaml");
  ASSERT_TRUE(result.is_valid()) << all_problems(result);
  const Protocol& protocol = result.protocol;
  EXPECT_EQ(protocol.sample.material.kind, MaterialKind::glass_beads);
  EXPECT_DOUBLE_EQ(protocol.sample.size.x50, 30e-6);
  EXPECT_DOUBLE_EQ(protocol.sample.cell_diameter, 2e-3);

  std::vector<Problem> problems;
  const Timeline timeline = expand(protocol, problems);
  ASSERT_TRUE(problems.empty());
  ASSERT_EQ(timeline.scan_count, 26);

  // Expected angles: 0, then 0.5 ... 9.5 in 0.5 deg steps, then 14.5 ... 39.5 in 5 deg steps.
  std::vector<double> expected{0.0};
  for (int k = 1; k <= 19; ++k) expected.push_back(0.5 * k);
  for (int k = 1; k <= 6; ++k) expected.push_back(9.5 + 5.0 * k);
  // Instrument time by hand: load ramp 500 Pa / 50 Pa/s = 10 s + 60 s settle; a scan is
  // 2000 x 5 s x 1.1 = 11000 s; a 0.5 deg step at 0.1 deg/s is 5 s, a 5 deg step 50 s.
  const double load = 10 + 60, scan = 11000;
  int scan_number = 0;
  double shear_time = 0;
  for (const PlannedAction& planned : timeline.actions) {
    if (const auto* move = std::get_if<ShearMove>(&planned.action)) {
      EXPECT_NEAR(planned.duration, std::fabs(move->to - move->from) / (0.1 * kDeg), 1e-9);
      shear_time += planned.duration;
    }
    if (planned.scan_index < 0) continue;
    ASSERT_LT(scan_number, 26);
    EXPECT_EQ(planned.scan_index, scan_number);
    EXPECT_NEAR(planned.angle / kDeg, expected[scan_number], 1e-12) << "scan " << scan_number;
    EXPECT_NEAR(planned.start, load + scan_number * scan + shear_time, 1e-6) << "scan " << scan_number;
    EXPECT_DOUBLE_EQ(planned.duration, scan);
    EXPECT_DOUBLE_EQ(planned.stress, 500);
    ++scan_number;
  }
  EXPECT_NEAR(shear_time, 19 * 5 + 6 * 50, 1e-6);
  EXPECT_NEAR(timeline.total_time, load + 26 * scan + 19 * 5 + 6 * 50, 1e-6);
  EXPECT_NEAR(timeline.final_angle, 39.5 * kDeg, 1e-12);
}

TEST(Protocol, ShortProtocolHasStepsOfBothSizes) {
  const ProtocolResult result = load_protocol(kProtocols + "short.yaml");
  ASSERT_TRUE(result.is_valid()) << all_problems(result);
  std::vector<Problem> problems;
  const Timeline timeline = expand(result.protocol, problems);
  EXPECT_EQ(timeline.scan_count, 6);
  std::vector<double> increments;
  for (const auto& planned : timeline.actions)
    if (const auto* move = std::get_if<ShearMove>(&planned.action))
      increments.push_back((move->to - move->from) / kDeg);
  ASSERT_EQ(increments.size(), 5u);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(increments[i], 0.5, 1e-12);
  for (int i = 3; i < 5; ++i) EXPECT_NEAR(increments[i], 5.0, 1e-12);
}

const char* kGoodHead =
    "sample:\n"                           // 1
    "  material: glass_beads\n"           // 2
    "steps:\n"                            // 3
    "  - set_load: {target: 0.5 kPa}\n";  // 4

struct BadCase {
  std::string yaml;
  int line;
  std::string field;
  std::string message;  // a part of the message
};

TEST(Protocol, EachBadFileGetsItsFileLineFieldMessage) {
  const BadCase cases[] = {
      {std::string(kGoodHead) + "  - shear: {by: 0.5 deg, velocity: 0.1 deg}\n", 5, "steps[1].shear.velocity",
       "'0.1 deg' is an angle; expected an angular velocity"},
      {std::string(kGoodHead) + "  - shear: {by: 0.5, velocity: 0.1 deg/s}\n", 5, "steps[1].shear.by",
       "has no unit"},
      {std::string(kGoodHead) + "  - shear: {velocity: 0.1 deg/s}\n", 5, "steps[1].shear",
       "exactly one of by"},
      {std::string(kGoodHead) + "  - twist: {by: 1 deg}\n", 5, "steps[1]", "unknown operation 'twist'"},
      {std::string(kGoodHead) + "  - scan: {projections: 0}\n", 5, "steps[1].scan.projections",
       "whole number from 1"},
      {std::string(kGoodHead) + "  - scan: {binning: 3}\n", 5, "steps[1].scan.binning",
       "expected 1, 2, 4 or 8"},
      {std::string(kGoodHead) + "  - scan: {exposur: 5 s}\n", 5, "steps[1].scan.exposur", "unknown field"},
      {std::string(kGoodHead) + "  - hold: {}\n", 5, "steps[1].hold.duration", "missing; expected a time"},
      {std::string(kGoodHead) + "  - set_load: {target: 40 kPa}\n", 5, "set_load.target",
       "40 kPa is outside the instrument's range 500 Pa to 30 kPa"},
      {std::string(kGoodHead) + "  - set_load: {target: 0.2 kPa}\n", 5, "set_load.target", "outside"},
      {std::string(kGoodHead) + "  - set_load: {mode: strain, rate: 1 kPa/s}\n", 5, "steps[1].set_load.rate",
       "not used in strain mode"},
      {std::string(kGoodHead) + "  - effects: {lower_piston_drag: {fraction: 1.5}}\n", 5,
       "steps[1].effects.lower_piston_drag.fraction", "out of range"},
      {std::string(kGoodHead) + "  - effects: {piston_wobble: {amount: 1}}\n", 5,
       "steps[1].effects.piston_wobble", "unknown effect"},
      {std::string(kGoodHead) + "  - effects: {lower_piston_drag: {fractoin: 0.1}}\n", 5,
       "steps[1].effects.lower_piston_drag.fractoin", "unknown parameter"},
      {std::string(kGoodHead) + "  - effects: {gravity: {factor: 2}}\n", 5, "steps[1].effects.gravity",
       "top-level effects"},
      {std::string(kGoodHead) + "  - torsion_series:\n"                            // 5
                                "      velocity: 0.1 deg/s\n"                      // 6
                                "      segments: [{step: 0.4 deg, to: 1 deg}]\n",  // 7
       5, "torsion_series.segments[0]", "1 deg is not reached in whole steps of 0.4 deg"},
      {"sample:\n  material: glass_beads\nsteps:\n  - shear: {by: 1 deg, velocity: 0.1 deg/s}\n", 4, "shear",
       "before any set_load"},
      {"sample:\n  material: sand\nsteps:\n  - scan\n", 2, "sample.material", "'sand' is not one of"},
      {"sample:\n  material: glass_beads\n  size: {x10: 30 um, x50: 20 um, x90: 40 um}\nsteps:\n  - scan\n",
       3, "sample.size", "x10 < x50 < x90"},
      {"sample:\n  material: glass_beads\n  cell_diameter: 0.2 mm\nsteps:\n  - scan\n", 3,
       "sample.cell_diameter", "out of range"},
      {"sample:\n  material: glass_beads\n", 1, "steps", "missing"},
      {"sample: [1, 2\nsteps: []\n", 2, "", "YAML syntax"},
      {"sample:\n  material: {kind: kcl, density: 2 kg}\nsteps:\n  - scan\n", 2, "sample.material.density",
       "unknown unit 'kg'"},
      {"seed: -4\nsample:\n  material: glass_beads\nsteps:\n  - scan\n", 1, "seed", "whole number"},
      {"sample:\n  material: glass_beads\nlimits: {min_stress: 10 kPa, max_stress: 1 kPa}\nsteps:\n  - "
       "scan\n",
       3, "limits", "min_stress must be below max_stress"},
  };
  for (const BadCase& c : cases) {
    const ProtocolResult result = parse_protocol(c.yaml, "bad.yaml");
    ASSERT_FALSE(result.is_valid()) << c.yaml;
    bool found = false;
    for (const Problem& p : result.problems)
      found = found || (p.file == "bad.yaml" && p.line == c.line && p.field == c.field &&
                        p.message.find(c.message) != std::string::npos);
    EXPECT_TRUE(found) << "expected bad.yaml:" << c.line << ": " << c.field << ": ..." << c.message
                       << "...\nfor\n"
                       << c.yaml << "got\n"
                       << all_problems(result);
  }
}

TEST(Protocol, EveryProblemOfAFileIsReportedAtOnce) {
  const std::string yaml =
      "sample:\n"                                          // 1
      "  material: glass_beads\n"                          // 2
      "  fill_height: 2 deg\n"                             // 3
      "colour: blue\n"                                     // 4
      "steps:\n"                                           // 5
      "  - set_load: {target: 0.5}\n"                      // 6
      "  - shear: {by: 1 deg, velocity: fast}\n"           // 7
      "  - scan: {projections: 12.5, photons: 1e4 Pa}\n";  // 8
  const ProtocolResult result = parse_protocol(yaml, "many.yaml");
  const std::string text = all_problems(result);
  EXPECT_EQ(result.problems.size(), 6u) << text;
  for (const char* expected :
       {"many.yaml:3: sample.fill_height: '2 deg' is an angle; expected a length",
        "many.yaml:4: colour: unknown field", "many.yaml:6: steps[0].set_load.target: '0.5' has no unit",
        "many.yaml:7: steps[1].shear.velocity: 'fast' is not a number",
        "many.yaml:8: steps[2].scan.projections: expected a whole number",
        "many.yaml:8: steps[2].scan.photons: '1e4 Pa' is a stress"})
    EXPECT_NE(text.find(expected), std::string::npos) << expected << "\nin\n" << text;
}

TEST(Protocol, LoadLimitsCanBeOverriddenExplicitly) {
  const std::string body = "steps:\n  - set_load: {target: 40 kPa}\n";
  EXPECT_FALSE(parse_protocol("sample: {material: kcl}\n" + body, "p.yaml").is_valid());
  const ProtocolResult result =
      parse_protocol("sample: {material: kcl}\nlimits: {max_stress: 50 kPa}\n" + body, "p.yaml");
  EXPECT_TRUE(result.is_valid()) << all_problems(result);
  EXPECT_DOUBLE_EQ(result.protocol.sample.material.caking_time, 900);
  EXPECT_DOUBLE_EQ(result.protocol.sample.material.contact_stiffness, 9800);
}

TEST(Protocol, RepeatEffectsAndUniformSizesParse) {
  const std::string yaml =
      "sample:\n  material: glass_beads\n  size: {uniform: [27 um, 32 um]}\n"
      "effects: {lower_piston_drag: {fraction: 0.38}}\n"
      "steps:\n"
      "  - set_load: {target: 5 kPa, rate: 1 kPa/s, settle: 0 s}\n"
      "  - repeat:\n      count: 3\n      steps:\n        - shear: {by: 2 deg, velocity: 1 deg/s}\n        - "
      "hold: {duration: 15 min}\n"
      "  - effects: {lower_piston_drag: off, rotation_axis_misalignment: {offset_x: 10 um, tilt: 0.5 deg}}\n"
      "  - shear: {to: 0 deg, velocity: 1 deg/s}\n";
  const ProtocolResult result = parse_protocol(yaml, "r.yaml");
  ASSERT_TRUE(result.is_valid()) << all_problems(result);
  EXPECT_TRUE(result.protocol.sample.size.is_uniform);
  EXPECT_DOUBLE_EQ(result.protocol.sample.size.median(), 29.5e-6);
  ASSERT_EQ(result.protocol.effects.size(), 1u);
  EXPECT_DOUBLE_EQ(result.protocol.effects[0].values[0], 0.38);
  std::vector<Problem> problems;
  const Timeline timeline = expand(result.protocol, problems);
  ASSERT_EQ(timeline.actions.size(), 1u + 6u + 1u + 1u);
  EXPECT_NEAR(timeline.total_time, 5 + 3 * (2 + 900) + 6, 1e-9);
  const auto& change = std::get<ChangeEffects>(timeline.actions[7].action);
  ASSERT_EQ(change.settings.size(), 2u);
  EXPECT_TRUE(change.settings[0].is_off());
  EXPECT_NEAR(change.settings[1].values[0], 10e-6, 1e-18);
  EXPECT_NEAR(change.settings[1].values[2], 0.5 * kDeg, 1e-15);
  EXPECT_NEAR(timeline.final_angle, 0, 1e-15);
}

TEST(Protocol, MissingFileIsAProblemNotACrash) {
  const ProtocolResult result = load_protocol("/nonexistent/protocol.yaml");
  ASSERT_EQ(result.problems.size(), 1u);
  EXPECT_EQ(result.problems[0].to_string(), "/nonexistent/protocol.yaml: cannot read the protocol file");
}

}  // namespace
}  // namespace vmst::instrument
