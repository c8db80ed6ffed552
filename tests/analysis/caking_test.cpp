// The caking-study measurements (issue 8): the velocity profile of a Lees-Edwards cell, the
// local shear rate with the boundary jump, and the fit of eq. 8 on constructed profiles.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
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

// Slab rates drawn from eq. 8 (or homogeneous shear for w <= 0) with independent Gaussian
// noise of `noise` gamma_dot per slab.
ShearRateProfile noisy_profile(double height, std::size_t bins, double y_sb, double w, double gamma_dot, double noise,
                               std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, noise * gamma_dot);
  ShearRateProfile p;
  p.height = height;
  for (std::size_t k = 0; k < bins; ++k) {
    const double y = static_cast<double>(k + 1) * height / static_cast<double>(bins);
    p.y.push_back(y);
    p.rate.push_back((w > 0 ? band_profile(y, y_sb, w, height, gamma_dot) : gamma_dot) + normal(rng));
  }
  return p;
}

// The information criterion on noisy profiles: homogeneous shear with noise of half the rate
// per slab is rarely taken for a band (eq. 8's two parameters must pay for themselves; the
// likelihood ratio of two nested parameters exceeds 2 ln 20 = 6 with probability 5 % for
// chi^2_2, more with the scan over y_sb, so 12 % allows for that), and a band of width L_y/10
// in the same noise is always found, its width on average within 5 % (single fits scatter
// by about 10 %).
TEST(CakingMeasurement, InformationCriterionTellsBandsFromNoisyHomogeneousShear) {
  const double height = 20, gamma_dot = 0.01, w = 2;
  std::mt19937_64 rng(7);
  int false_bands = 0, missed_bands = 0;
  double width_sum = 0;
  const int trials = 200;
  for (int t = 0; t < trials; ++t) {
    const BandFit flat = fit_band(noisy_profile(height, 20, 0, 0, gamma_dot, 0.5, rng), gamma_dot);
    false_bands += !flat.is_homogeneous;
    const BandFit band = fit_band(noisy_profile(height, 20, 6.3, w, gamma_dot, 0.5, rng), gamma_dot);
    missed_bands += band.is_homogeneous;
    EXPECT_LT(band.delta_bic, 0);
    width_sum += band.w_sb;
  }
  EXPECT_LT(false_bands, 0.12 * trials) << false_bands << " of " << trials;
  EXPECT_EQ(missed_bands, 0);
  EXPECT_NEAR(width_sum / trials, w, 0.05 * w);
}

// Noise-free: a band half the cell wide is a band; one wider than the cell is homogeneous flow
// although eq. 8 fits it exactly.
TEST(CakingMeasurement, BandAsWideAsTheCellIsHomogeneousFlow) {
  const double height = 20, gamma_dot = 0.01;
  std::mt19937_64 rng(1);
  const BandFit half = fit_band(noisy_profile(height, 40, 5, 0.5 * height, gamma_dot, 0, rng), gamma_dot);
  EXPECT_FALSE(half.is_homogeneous);
  EXPECT_NEAR(half.w_sb, 0.5 * height, 1e-3 * height);
  const BandFit wide = fit_band(noisy_profile(height, 40, 5, 1.2 * height, gamma_dot, 0, rng), gamma_dot);
  EXPECT_TRUE(wide.is_homogeneous);
  EXPECT_NEAR(wide.w_sb, 1.2 * height, 1e-3 * height);
  EXPECT_DOUBLE_EQ(peak_inertial_number(wide, height, gamma_dot, 1, 1, 1), gamma_dot);
  // The peak of eq. 8: gamma_dot L_y / (sqrt(2 pi) w erf(L_y / (2 sqrt 2 w))).
  EXPECT_NEAR(peak_inertial_number(half, height, gamma_dot, 1, 1, 1),
              gamma_dot * height / (std::sqrt(2 * std::numbers::pi) * half.w_sb * std::erf(height / (2 * std::sqrt(2.0) * half.w_sb))),
              1e-12);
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
