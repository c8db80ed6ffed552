#include "vmst/instrument/sensors.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <numeric>

namespace vmst::instrument {
namespace {

double mean(const std::vector<double>& v) {
  return std::accumulate(v.begin(), v.end(), 0.0) / v.size();
}
double sd(const std::vector<double>& v) {
  const double m = mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / (v.size() - 1));
}

// A long seeded series of one sensor reading a constant truth.
std::vector<double> series(const SensorParams& params, double truth, int n, std::uint64_t seed = 42) {
  Sensor sensor(params, seed);
  std::vector<double> values;
  for (int i = 0; i < n; ++i) values.push_back(sensor.read(truth, i / params.sample_rate));
  return values;
}

TEST(Sensors, NoiseHasTheStatedStandardDeviationAndZeroMean) {
  const int n = 200000;
  const auto values = series({.noise_sd = 2e-6, .sample_rate = 10}, 1.5e-3, n);
  // sd of the sample sd ~ sigma / sqrt(2n) = 0.16 %: 1 % is six of those.
  EXPECT_NEAR(sd(values), 2e-6, 0.01 * 2e-6);
  // mean: sigma / sqrt(n) = 4.5e-9; allow 5 of those.
  EXPECT_NEAR(mean(values), 1.5e-3, 5 * 2e-6 / std::sqrt(n));
}

TEST(Sensors, ResolutionQuantizesToTheNearestStep) {
  const SensorParams params{.resolution = 1e-6};
  Sensor sensor(params, 1);
  EXPECT_DOUBLE_EQ(sensor.read(1.2345e-3, 0), 1.235e-3);
  EXPECT_DOUBLE_EQ(sensor.read(1.2344e-3, 0), 1.234e-3);
  EXPECT_DOUBLE_EQ(sensor.read(-0.4e-6, 0), 0.0);
  // With noise much smaller than the step, every reading is on the grid of steps.
  for (double v : series({.noise_sd = 1e-8, .resolution = 1e-6}, 3.3e-6, 1000)) {
    EXPECT_NEAR(v / 1e-6, std::round(v / 1e-6), 1e-9);
    EXPECT_NEAR(v, 3e-6, 1e-15);
  }
}

TEST(Sensors, BiasAndDriftSlopeAreRecovered) {
  const SensorParams params{.noise_sd = 1e-6, .bias = 5e-6, .drift_rate = 2e-9, .sample_rate = 10};
  const int n = 100000;  // 10 000 s
  const auto values = series(params, 0.0, n);
  // Least-squares line through (t, reading).
  double st = 0, sv = 0, stt = 0, stv = 0;
  for (int i = 0; i < n; ++i) {
    const double t = i / params.sample_rate;
    st += t, sv += values[i], stt += t * t, stv += t * values[i];
  }
  const double slope = (n * stv - st * sv) / (n * stt - st * st);
  const double intercept = (sv - slope * st) / n;
  // Standard errors: slope sigma / sqrt(sum (t - tbar)^2) = 1.1e-11; intercept ~6e-9.
  EXPECT_NEAR(slope, 2e-9, 5 * 1.1e-11);
  EXPECT_NEAR(intercept, 5e-6, 5 * 6.3e-9);
}

TEST(Sensors, SameSeedSameSeriesOtherSeedOther) {
  const SensorParams params{.noise_sd = 1.0};
  EXPECT_EQ(series(params, 0, 100, 7), series(params, 0, 100, 7));
  EXPECT_NE(series(params, 0, 100, 7), series(params, 0, 100, 8));
}

TEST(Sensors, SuiteSamplesEachSensorAtItsRateAndAddsEffectOffsets) {
  SensorSuiteParams params;
  params.normal_force = {.sample_rate = 10};
  params.torque = {.sample_rate = 2};
  SensorSuite suite(params, 3);
  EffectSet effects;
  EffectSetting drift{"force_sensor_drift", {1e-4, 3.6e-4}};  // 0.1 mN + 0.36 mN per hour
  effects.set(drift);
  SensorTruth truth;
  truth.value[0] = 1e-3;
  truth.value[1] = 2e-7;
  for (int cycle = 0; cycle <= 100; ++cycle) suite.observe(truth, cycle * 0.1, effects);  // 10 s
  auto recorded = suite.take_series();
  ASSERT_EQ(recorded[0].time.size(), 101u);  // 0, 0.1, ... 10 s
  ASSERT_EQ(recorded[1].time.size(), 21u);   // 0, 0.5, ... 10 s
  EXPECT_DOUBLE_EQ(recorded[1].time.back(), 10.0);
  // Force reading = truth + bias + drift * t (no noise, no quantization set).
  EXPECT_NEAR(recorded[0].value.back(), 1e-3 + 1e-4 + 3.6e-4 * 10 / 3600, 1e-15);
  EXPECT_NEAR(recorded[1].value.back(), 2e-7, 1e-20);  // the force effect leaves the torque alone
  EXPECT_TRUE(suite.take_series()[0].time.empty());
}

TEST(Sensors, DerivedStressesOnTheDisc) {
  const double radius = 1e-3;
  EXPECT_NEAR(normal_stress(500 * std::numbers::pi * 1e-6, radius), 500, 1e-9);
  // A uniform tau over the disc: T = 2 pi R^3 tau / 3, integrated numerically in rings.
  const double tau = 250;
  double torque = 0;
  const int rings = 100000;
  for (int i = 0; i < rings; ++i) {
    const double r = (i + 0.5) * radius / rings;
    torque += tau * r * 2 * std::numbers::pi * r * radius / rings;
  }
  EXPECT_NEAR(shear_stress(torque, radius), tau, 1e-6 * tau);
}

TEST(Sensors, ValidateReportsEveryProblem) {
  SensorSuiteParams params;
  params.torque.noise_sd = -1;
  params.upper_angle.sample_rate = 0;
  const auto problems = params.validate();
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_EQ(problems[0], "torque: noise_sd must be >= 0");
  EXPECT_EQ(problems[1], "upper_angle: sample_rate must be > 0");
  EXPECT_TRUE(SensorSuiteParams{}.validate().empty());
}

}  // namespace
}  // namespace vmst::instrument
