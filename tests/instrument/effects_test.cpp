#include "vmst/instrument/effects.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace vmst::instrument {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

EffectSetting off(std::string_view name) {
  EffectSetting setting{std::string(name), {}};
  for (const auto& p : find_effect_type(name)->parameters) setting.values.push_back(p.off);
  return setting;
}

TEST(Effects, RegistryListsEachEffectWithOffValuesInsideTheirRanges) {
  ASSERT_GE(effect_types().size(), 4u);
  for (const EffectType& type : effect_types()) {
    EXPECT_EQ(find_effect_type(type.name), &type);
    for (const EffectParameter& p : type.parameters) {
      EXPECT_LE(p.min, p.off) << type.name << "." << p.name;
      EXPECT_LE(p.off, p.max) << type.name << "." << p.name;
    }
  }
  EXPECT_EQ(find_effect_type("no_such_effect"), nullptr);
}

TEST(Effects, EveryEffectAtItsOffValuesIsTheIdentity) {
  EffectSet none;
  for (const EffectType& type : effect_types()) {
    EffectSet set;
    set.set(off(type.name));
    EXPECT_TRUE(set.settings().empty()) << type.name;
    const ShearIncrement a = set.shear_increment(0.5 * kDeg), b = none.shear_increment(0.5 * kDeg);
    EXPECT_EQ(a.upper, b.upper);
    EXPECT_EQ(a.lower, b.lower);
    EXPECT_EQ(set.rotation_axis().offset_x, 0.0);
    EXPECT_EQ(set.rotation_axis().tilt, 0.0);
    for (int s = 0; s < kSensorCount; ++s) EXPECT_EQ(set.sensor_offset(static_cast<SensorId>(s), 3600), 0.0);
  }
}

TEST(Effects, LowerPistonDragFollowsAFractionOfEachStep) {
  EffectSet set;
  set.set({"lower_piston_drag", {0.38}});  // 0.19 deg of a 0.5 deg step
  const ShearIncrement step = set.shear_increment(0.5 * kDeg);
  EXPECT_DOUBLE_EQ(step.commanded, 0.5 * kDeg);
  EXPECT_DOUBLE_EQ(step.upper, 0.5 * kDeg);
  EXPECT_NEAR(step.lower, 0.19 * kDeg, 1e-15);
  set.set(off("lower_piston_drag"));
  EXPECT_EQ(set.shear_increment(0.5 * kDeg).lower, 0.0);
}

TEST(Effects, RotationAxisOffsetAndTiltMovePointsAsByHand) {
  RotationAxis nominal;
  // Nominal axis: a quarter turn takes (1, 0, 0) to (0, 1, 0).
  Point3 p = rotate_about_axis(nominal, {1e-3, 0, 0}, 90 * kDeg);
  EXPECT_NEAR(p.x, 0, 1e-15);
  EXPECT_NEAR(p.y, 1e-3, 1e-15);

  EffectSet set;
  set.set({"rotation_axis_misalignment", {0.5e-3, 0, 0, 0}});
  const RotationAxis offset = set.rotation_axis();
  EXPECT_DOUBLE_EQ(offset.offset_x, 0.5e-3);
  // About (0.5 mm, 0): (1 mm, 0) goes to (0.5 mm, 0.5 mm); the axis point stays.
  p = rotate_about_axis(offset, {1e-3, 0, 0.2e-3}, 90 * kDeg);
  EXPECT_NEAR(p.x, 0.5e-3, 1e-15);
  EXPECT_NEAR(p.y, 0.5e-3, 1e-15);
  EXPECT_NEAR(p.z, 0.2e-3, 1e-15);

  // Tilt beta towards +x: half a turn takes (0, 0, h) to (h sin 2 beta, 0, h cos 2 beta).
  const double beta = 2 * kDeg, h = 2e-3;
  set.set({"rotation_axis_misalignment", {0, 0, beta, 0}});
  p = rotate_about_axis(set.rotation_axis(), {0, 0, h}, 180 * kDeg);
  EXPECT_NEAR(p.x, h * std::sin(2 * beta), 1e-15);
  EXPECT_NEAR(p.y, 0, 1e-15);
  EXPECT_NEAR(p.z, h * std::cos(2 * beta), 1e-15);
  // Leaning towards +y instead (azimuth 90 deg).
  set.set({"rotation_axis_misalignment", {0, 0, beta, 90 * kDeg}});
  p = rotate_about_axis(set.rotation_axis(), {0, 0, h}, 180 * kDeg);
  EXPECT_NEAR(p.x, 0, 1e-15);
  EXPECT_NEAR(p.y, h * std::sin(2 * beta), 1e-15);
  set.set(off("rotation_axis_misalignment"));
  EXPECT_EQ(set.rotation_axis().tilt, 0.0);
}

TEST(Effects, SensorDriftAddsBiasPlusDriftToItsOwnSensorOnly) {
  EffectSet set;
  set.set({"force_sensor_drift", {2e-5, 1e-5}});
  set.set({"torque_sensor_drift", {1e-9, 0}});
  // After 2 h: 20 uN + 2 x 10 uN.
  EXPECT_NEAR(set.sensor_offset(SensorId::normal_force, 7200), 4e-5, 1e-18);
  EXPECT_NEAR(set.sensor_offset(SensorId::torque, 7200), 1e-9, 1e-21);
  EXPECT_EQ(set.sensor_offset(SensorId::axial_position, 7200), 0.0);
  set.set(off("force_sensor_drift"));
  EXPECT_EQ(set.sensor_offset(SensorId::normal_force, 7200), 0.0);
  EXPECT_NEAR(set.sensor_offset(SensorId::torque, 7200), 1e-9, 1e-21);
}

}  // namespace
}  // namespace vmst::instrument
