#include "vmst/instrument/controller.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "model_plant.h"

namespace vmst::instrument {
namespace {

constexpr double kDeg = std::numbers::pi / 180;
constexpr double kArea = std::numbers::pi * 1e-6;  // R = 1 mm
constexpr double kFactor = 2000;                   // time compression

SensorSuiteParams quiet_sensors() {
  SensorSuiteParams params;
  for (SensorParams* p : {&params.normal_force, &params.torque, &params.axial_position, &params.upper_angle,
                          &params.lower_angle})
    *p = SensorParams{};
  return params;
}

SetLoad load_of(double target) {
  SetLoad load;
  load.target = target;
  load.rate = 50;         // Pa/s instrument
  load.tolerance = 10;    // Pa
  load.settle_time = 30;  // s instrument
  return load;
}

struct Rig {
  testing::SpringPlant plant;
  Clock clock{kFactor};
  SensorSuite sensors{quiet_sensors(), 1};
  EffectSet effects;
  ControllerParams params;
  Controller controller{params, plant, clock, sensors, effects};
  double stress() const { return plant.normal_force() / kArea; }
};

TEST(Servo, VelocityFollowsTheChaptersRule) {
  ServoParams params{.gain = 50, .max_speed = 1e-3};
  // 10 % too much stress on a 2 mm gap: open at 50 * 2e-3 * 0.1 = 0.01 m/s, clamped to 1 mm/s.
  EXPECT_DOUBLE_EQ(servo_velocity(params, 550, 500, 2e-3), 1e-3);
  EXPECT_DOUBLE_EQ(servo_velocity(params, 499, 500, 2e-3), 50 * 2e-3 * (-1.0 / 500));
  EXPECT_DOUBLE_EQ(servo_velocity(params, 500, 500, 2e-3), 0.0);
  EXPECT_EQ(ServoParams{.gain = 0}.validate().size(), 1u);
}

TEST(Controller, LinearSampleLoadsToTheTargetWithoutOscillation) {
  Rig rig;
  ASSERT_EQ(rig.controller.set_load(load_of(500)), "");
  EXPECT_EQ(rig.controller.state(), ControllerState::loading);
  bool entered_band = false;
  int sign_changes = 0;
  double last_error = 0;
  for (int i = 0; i < 200000 && rig.controller.state() == ControllerState::loading; ++i) {
    rig.controller.cycle();
    const double error = rig.stress() - rig.controller.stress_setpoint();
    if (rig.controller.stress_setpoint() == 500) {
      // Once at the target: the error keeps its sign (no ringing) and never leaves the band.
      if (last_error != 0 && error * last_error < 0) ++sign_changes;
      last_error = error;
      if (std::fabs(error) < 10) entered_band = true;
      if (entered_band) {
        EXPECT_LT(std::fabs(error), 10) << "cycle " << i;
      }
    }
  }
  ASSERT_EQ(rig.controller.state(), ControllerState::holding) << rig.controller.fault_reason();
  EXPECT_LE(sign_changes, 1);
  EXPECT_NEAR(rig.stress(), 500, 10);
  // Instrument time: ramp 500 Pa at 50 Pa/s = 10 s plus 30 s settle, plus the approach.
  EXPECT_GT(rig.clock.instrument_time(), 40);
  EXPECT_LT(rig.clock.instrument_time(), 45);
  EXPECT_NEAR(rig.clock.simulated_time() * kFactor, rig.clock.instrument_time(), 1e-9);
}

TEST(Controller, ErrorDecaysAtTheClosedFormRate) {
  Rig rig;
  rig.controller.set_load(load_of(500));
  rig.controller.run_until_done(1000000);
  ASSERT_EQ(rig.controller.state(), ControllerState::holding);
  // The sample creeps (h0 drops 0.05 um, 12.5 Pa, below the speed limit):
  // e_{n+1} = e_n (1 - gain h k dt / (A sigma_set)).
  rig.plant.contact_gap -= 0.05e-6;
  const double expected =
      1 - rig.params.servo.gain * rig.plant.gap * rig.plant.stiffness * rig.params.cycle / (kArea * 500);
  double previous = rig.stress() - 500;
  for (int i = 0; i < 20; ++i) {
    rig.controller.cycle();
    const double error = rig.stress() - 500;
    EXPECT_NEAR(error / previous, expected, 1e-3) << "cycle " << i;
    previous = error;
  }
}

TEST(Controller, HertzianSampleConvergesWithinTolerance) {
  for (double target : {500.0, 5e3, 30e3}) {
    Rig rig;
    rig.plant.exponent = 1.5;
    rig.plant.stiffness = 5.55e5;  // 0.5 kPa at 2 um overlap
    SetLoad load = load_of(target);
    load.rate = 1000;
    load.tolerance = 0.02 * target;
    ASSERT_EQ(rig.controller.set_load(load), "");
    EXPECT_EQ(rig.controller.run_until_done(2000000), ControllerState::holding)
        << target << ": " << rig.controller.fault_reason();
    EXPECT_NEAR(rig.stress(), target, 0.02 * target);
  }
}

TEST(Controller, ImpossibleTargetsFault) {
  {  // An empty cell: nothing pushes back, the piston runs into its travel limit.
    Rig rig;
    rig.plant.stiffness = 0;
    rig.params.load_timeout = 1e4;  // so that the travel limit comes first
    Controller controller(rig.params, rig.plant, rig.clock, rig.sensors, rig.effects);
    controller.set_load(load_of(500));
    EXPECT_EQ(controller.run_until_done(10000000), ControllerState::fault);
    EXPECT_NE(controller.fault_reason().find("travel limit"), std::string::npos) << controller.fault_reason();
    EXPECT_NEAR(rig.plant.gap, rig.params.min_gap, 1e-8);
  }
  {  // A sample that yields below the target: the servo compacts it at its speed limit into the
     // travel limit, within the deadline (which allows that travel).
    Rig rig;
    rig.plant.max_force = 0.5 * 500 * kArea;
    rig.params.load_timeout = 60;
    Controller controller(rig.params, rig.plant, rig.clock, rig.sensors, rig.effects);
    controller.set_load(load_of(500));
    EXPECT_EQ(controller.run_until_done(10000000), ControllerState::fault);
    EXPECT_NE(controller.fault_reason().find("travel limit"), std::string::npos) << controller.fault_reason();
  }
  {  // A jammed drive: the piston does not move and the stress stays at half the target, so the
     // load is not reached in time: the ramp from the 250 Pa measured (5 s), the settle time (30 s),
     // the travel of the whole gap at the speed limit on the instrument's clock, the timeout (60 s).
    struct JammedPlant : testing::SpringPlant {
      void advance(double) override {}
    } plant;
    plant.contact_gap = plant.gap + 0.5 * 500 * kArea / plant.stiffness;
    Rig rig;
    rig.params.load_timeout = 60;
    Controller controller(rig.params, plant, rig.clock, rig.sensors, rig.effects);
    controller.set_load(load_of(500));
    EXPECT_EQ(controller.run_until_done(10000000), ControllerState::fault);
    EXPECT_NE(controller.fault_reason().find("not reached in time (at 250 Pa)"), std::string::npos)
        << controller.fault_reason();
    const double travel = kFactor * (plant.gap - rig.params.min_gap) / rig.params.servo.max_speed;
    EXPECT_NEAR(rig.clock.instrument_time(), 5 + 30 + travel + 60, 0.1);
    EXPECT_NE(controller.shear(1 * kDeg, 0.1 * kDeg), "");
    controller.reset();
    EXPECT_EQ(controller.state(), ControllerState::idle);
  }
}

TEST(Controller, StateMachineAcceptsAndRefusesCommandsByState) {
  Rig rig;
  Controller& c = rig.controller;
  EXPECT_NE(c.shear(1 * kDeg, 0.1 * kDeg), "");  // idle: not under load
  EXPECT_NE(c.scan(100), "");
  EXPECT_NE(c.hold(100), "");
  SetLoad strain;
  strain.mode = LoadMode::strain;
  EXPECT_NE(c.set_load(strain), "");
  EXPECT_EQ(c.state(), ControllerState::idle);

  EXPECT_EQ(c.set_load(load_of(500)), "");
  EXPECT_EQ(c.state(), ControllerState::loading);
  EXPECT_NE(c.shear(1 * kDeg, 0.1 * kDeg), "");  // not settled
  EXPECT_NE(c.scan(100), "");
  EXPECT_EQ(c.run_until_done(1000000), ControllerState::holding);

  EXPECT_EQ(c.shear(0.5 * kDeg, 0.1 * kDeg), "");
  EXPECT_EQ(c.state(), ControllerState::shearing);
  EXPECT_NE(c.set_load(load_of(600)), "");  // busy
  EXPECT_NE(c.scan(100), "");
  EXPECT_NE(c.shear(1 * kDeg, 0.1 * kDeg), "");
  const double before = rig.clock.instrument_time();
  EXPECT_EQ(c.run_until_done(1000000), ControllerState::holding);
  EXPECT_NEAR(c.commanded_angle(), 0.5 * kDeg, 1e-15);
  EXPECT_NEAR(rig.plant.upper, 0.5 * kDeg, 1e-12);
  EXPECT_NEAR(rig.clock.instrument_time() - before, 5.0, 1e-3);  // 0.5 deg at 0.1 deg/s

  EXPECT_EQ(c.scan(2700), "");
  EXPECT_EQ(c.state(), ControllerState::scanning);
  EXPECT_NE(c.set_load(load_of(600)), "");
  EXPECT_NE(c.shear(1 * kDeg, 0.1 * kDeg), "");
  const double sim_before = rig.clock.simulated_time(), instrument_before = rig.clock.instrument_time();
  EXPECT_EQ(c.run_until_done(10), ControllerState::holding);
  EXPECT_DOUBLE_EQ(rig.clock.simulated_time(), sim_before);  // a scan is a rest: not integrated
  EXPECT_NEAR(rig.clock.instrument_time() - instrument_before, 2700, 1e-9);
  EXPECT_NEAR(rig.plant.aged, 2700 / kFactor, 1e-12);  // contacts aged by the rest time

  EXPECT_EQ(c.hold(900), "");
  EXPECT_NEAR(rig.plant.aged, 3600 / kFactor, 1e-12);
  EXPECT_EQ(c.set_load(load_of(600)), "");  // holding -> loading
  EXPECT_EQ(c.state(), ControllerState::loading);
  EXPECT_EQ(c.run_until_done(1000000), ControllerState::holding);
  EXPECT_NEAR(rig.stress(), 600, 10);
  EXPECT_EQ(c.set_load(strain), "");
  EXPECT_EQ(c.mode(), LoadMode::strain);
}

TEST(Controller, StressControlFollowsDilatancyStrainControlHoldsThePosition) {
  for (LoadMode mode : {LoadMode::stress, LoadMode::strain}) {
    Rig rig;
    rig.plant.dilatancy = 20e-6 / (5 * kDeg);  // 20 um over 5 deg
    rig.controller.set_load(load_of(500));
    rig.controller.run_until_done(1000000);
    if (mode == LoadMode::strain) {
      SetLoad strain;
      strain.mode = LoadMode::strain;
      ASSERT_EQ(rig.controller.set_load(strain), "");
    }
    const double gap = rig.plant.gap;
    ASSERT_EQ(rig.controller.shear(5 * kDeg, 0.1 * kDeg), "");
    EXPECT_EQ(rig.controller.run_until_done(10000000), ControllerState::holding);
    if (mode == LoadMode::stress) {
      EXPECT_NEAR(rig.plant.gap - gap, 20e-6, 0.05e-6);  // opened with the sample
      EXPECT_NEAR(rig.stress(), 500, 10);
    } else {
      EXPECT_NEAR(rig.plant.gap, gap, 1e-12);  // held
      EXPECT_GT(rig.stress(), 5000);           // the dilating sample loads itself
    }
  }
}

TEST(Controller, EffectsActThroughTheController) {
  {  // Lower-piston drag: the lower piston follows 10 % of every step.
    Rig rig;
    rig.effects.set({"lower_piston_drag", {0.1}});
    rig.controller.set_load(load_of(500));
    rig.controller.run_until_done(1000000);
    rig.controller.shear(2 * kDeg, 0.1 * kDeg);
    rig.controller.run_until_done(10000000);
    EXPECT_NEAR(rig.plant.upper, 2 * kDeg, 1e-12);
    EXPECT_NEAR(rig.plant.lower, 0.2 * kDeg, 1e-12);
  }
  {  // A force sensor reading 0.1 mN high makes the servo hold 0.1 mN less of true force.
    Rig rig;
    rig.effects.set({"force_sensor_drift", {1e-4, 0}});
    rig.controller.set_load(load_of(500));
    rig.controller.run_until_done(1000000);
    EXPECT_NEAR(rig.plant.normal_force(), 500 * kArea - 1e-4, 10 * kArea);
    EXPECT_NEAR(rig.controller.measured_stress(), 500, 10);
  }
}

TEST(Controller, ParamsValidateEveryProblem) {
  ControllerParams params;
  params.cycle = 0;
  params.min_gap = 1;
  params.servo.max_speed = -1;
  EXPECT_EQ(params.validate().size(), 3u);
  EXPECT_TRUE(ControllerParams{}.validate().empty());
}

}  // namespace
}  // namespace vmst::instrument
