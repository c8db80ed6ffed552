// The caking-study measurements (issue 8): the velocity profile of a Lees-Edwards cell, the
// local shear rate with the boundary jump, and the fit of eq. 8 on constructed profiles.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "vmst/analysis/caking.h"

namespace vmst::analysis {
namespace {

// Particles at `per_length` per unit height whose v_x integrates the periodic band of eq. 8
// from y = 0 (trapezoids on a fine grid): v jumps by gamma_dot L_y only across y = 0 = L_y.
struct Sample {
  std::vector<double> y, vx, mass;
};
Sample banded(double height, double y_sb, double w, double gamma_dot, int per_length) {
  Sample s;
  const int n = static_cast<int>(height * per_length);
  const double h = height / n;
  double v = -0.5 * gamma_dot * height, previous = band_profile(0, y_sb, w, height, gamma_dot);
  for (int k = 0; k < n; ++k) {
    const double y = (k + 0.5) * h;
    const double mid = band_profile(y, y_sb, w, height, gamma_dot);
    v += 0.25 * h * (previous + mid);  // half a cell: to the particle
    s.y.push_back(y), s.vx.push_back(v), s.mass.push_back(1.0);
    const double next = band_profile((k + 1) * h, y_sb, w, height, gamma_dot);
    v += 0.25 * h * (mid + next);
    previous = next;
  }
  return s;
}

TEST(CakingMeasurement, ShearRateSumsToTheImposedVelocityAcrossTheBoundary) {
  const double height = 30, gamma_dot = 0.01;
  const Sample s = banded(height, 7.0, 2.0, gamma_dot, 100);
  VelocityProfile profile(30);
  profile.add(s.y, s.vx, s.mass, height);
  const ShearRateProfile rate = shear_rate_profile(profile, gamma_dot * height);
  double integral = 0;
  for (double g : rate.rate) integral += g * height / 30;
  EXPECT_NEAR(integral, gamma_dot * height, 1e-12);
  EXPECT_NEAR(rate.height, height, 1e-12);
}

// The fitted width is that of the band convolved with the slab average and the difference
// (a triangle of half width dy: variance dy^2/6); the centre is found also across y = 0.
TEST(CakingMeasurement, FitOfEquationEightReturnsCentreAndWidth) {
  const double height = 40, gamma_dot = 0.02;
  const std::size_t bins = 40;
  const double dy = height / bins;
  for (const double y_sb : {11.3, 39.0}) {
    for (const double w : {1.5, 4.0}) {
      const Sample s = banded(height, y_sb, w, gamma_dot, 200);
      VelocityProfile profile(bins);
      profile.add(s.y, s.vx, s.mass, height);
      const BandFit fit = fit_band(shear_rate_profile(profile, gamma_dot * height), gamma_dot);
      EXPECT_NEAR(fit.w_sb, std::sqrt(w * w + dy * dy / 6), 0.01 * w) << "y_sb " << y_sb << ", w " << w;
      double miss = fit.y_sb - y_sb;
      miss -= height * std::round(miss / height);
      EXPECT_LT(std::abs(miss), 0.02 * dy) << "y_sb " << y_sb << ", w " << w;
      EXPECT_FALSE(fit.is_homogeneous);
    }
  }
}

TEST(CakingMeasurement, UniformShearIsReportedHomogeneous) {
  const double height = 20, gamma_dot = 0.01;
  std::vector<double> y, vx, mass;
  for (int k = 0; k < 2000; ++k) {
    y.push_back((k + 0.5) * height / 2000);
    vx.push_back(gamma_dot * (y.back() - 0.5 * height));
    mass.push_back(1);
  }
  VelocityProfile profile(20);
  profile.add(y, vx, mass, height);
  const ShearRateProfile rate = shear_rate_profile(profile, gamma_dot * height);
  for (double g : rate.rate) EXPECT_NEAR(g, gamma_dot, 1e-12);
  EXPECT_TRUE(fit_band(rate, gamma_dot).is_homogeneous);
}

TEST(CakingMeasurement, ExponentialDecayFitReturnsRateAndAmplitude) {
  std::vector<double> x, y;
  for (int k = 0; k <= 20; ++k) x.push_back(0.5 * k), y.push_back(0.9 * std::exp(-0.3 * 0.5 * k));
  y.push_back(0);  // a cell that lost every caked contact: left out of the log fit
  x.push_back(11);
  const ExponentialDecay exact = fit_exponential_decay(x, y);
  EXPECT_NEAR(exact.rate, 0.3, 1e-12);
  EXPECT_NEAR(exact.amplitude, 0.9, 1e-12);
  EXPECT_NEAR(exact.r_squared, 1, 1e-12);
  EXPECT_EQ(exact.points, 21u);
  // A linear decay 1 - x/10 is not exponential: its log-linear fit explains visibly less.
  std::vector<double> linear;
  for (double v : x) linear.push_back(1 - v / 10.5);
  EXPECT_LT(fit_exponential_decay(x, linear).r_squared, 0.9);
  EXPECT_EQ(fit_exponential_decay(std::vector<double>{1, 2}, std::vector<double>{1, 0.5}).points, 0u);
}

TEST(CakingMeasurement, QuantilesInterpolateLinearly) {
  EXPECT_DOUBLE_EQ(quantile({4, 1, 3, 2, 5}, 0.5), 3);
  EXPECT_DOUBLE_EQ(quantile({1, 2, 3, 4, 5}, 0.1), 1.4);
  EXPECT_DOUBLE_EQ(quantile({1, 2, 3, 4, 5}, 0.9), 4.6);
  EXPECT_TRUE(std::isnan(quantile({}, 0.5)));
}

}  // namespace
}  // namespace vmst::analysis
