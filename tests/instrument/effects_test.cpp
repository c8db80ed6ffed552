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

// What the axis does to the cell is DemCell's (effects_model_test's InstrumentEffects); here the
// effect sets the axis and off clears it.
TEST(Effects, RotationAxisEffectSetsTheAxisAndOffClearsIt) {
  EffectSet set;
  set.set({"rotation_axis_misalignment", {0.5e-3, -0.2e-3, 2 * kDeg, 90 * kDeg}});
  const RotationAxis axis = set.rotation_axis();
  EXPECT_DOUBLE_EQ(axis.offset_x, 0.5e-3);
  EXPECT_DOUBLE_EQ(axis.offset_y, -0.2e-3);
  EXPECT_DOUBLE_EQ(axis.tilt, 2 * kDeg);
  EXPECT_DOUBLE_EQ(axis.tilt_azimuth, 90 * kDeg);
  set.set(off("rotation_axis_misalignment"));
  EXPECT_EQ(set.rotation_axis().offset_x, 0.0);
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
