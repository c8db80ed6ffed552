#include "vmst/dem/size_distribution.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <vector>

namespace vmst::dem {
namespace {

double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

TEST(SizeDistribution, UniformStaysInRangeWithTheExpectedMean) {
  SizeDistribution s;  // uniform 27-32 um
  const auto d = sample_diameters(s, 200000, 7);
  EXPECT_GE(*std::min_element(d.begin(), d.end()), 27e-6);
  EXPECT_LE(*std::max_element(d.begin(), d.end()), 32e-6);
  const double mean = std::accumulate(d.begin(), d.end(), 0.0) / static_cast<double>(d.size());
  // Standard error of the mean: 5 um / sqrt(12 * 2e5) = 3.2 nm; allow 5 sigma.
  EXPECT_NEAR(mean, 29.5e-6, 16e-9);
}

TEST(SizeDistribution, LognormalHasItsMedianAndSpread) {
  SizeDistribution s;
  s.kind = SizeDistribution::Kind::lognormal;
  s.median = 20e-6;
  s.geometric_sd = 1.8;
  s.d_min = s.d_max = 0;
  const auto d = sample_diameters(s, 200000, 3);
  EXPECT_NEAR(quantile(d, 0.5) / 20e-6, 1.0, 0.01);
  // The 84.13 % quantile of a lognormal is median * geometric_sd.
  EXPECT_NEAR(quantile(d, 0.8413) / (20e-6 * 1.8), 1.0, 0.01);
}

TEST(SizeDistribution, TruncatedLognormalStaysInRange) {
  SizeDistribution s;
  s.kind = SizeDistribution::Kind::lognormal;
  s.median = 20e-6, s.geometric_sd = 2, s.d_min = 3e-6, s.d_max = 50e-6;
  const auto d = sample_diameters(s, 50000, 5);
  EXPECT_GE(*std::min_element(d.begin(), d.end()), 3e-6 * (1 - 1e-12));
  EXPECT_LE(*std::max_element(d.begin(), d.end()), 50e-6 * (1 + 1e-12));
}

TEST(SizeDistribution, TabulatedReproducesSieveQuantiles) {
  const SizeDistribution s = SizeDistribution::from_x10_x50_x90(20e-6, 30e-6, 40e-6);  // BSGMS
  ASSERT_TRUE(s.validate().empty());
  const auto d = sample_diameters(s, 200000, 11);
  EXPECT_NEAR(quantile(d, 0.1) / 20e-6, 1.0, 0.01);
  EXPECT_NEAR(quantile(d, 0.5) / 30e-6, 1.0, 0.01);
  EXPECT_NEAR(quantile(d, 0.9) / 40e-6, 1.0, 0.01);
}

TEST(SizeDistribution, TruncatedTableDrawsTheConditionedDistribution) {
  // KCl's sieve data cut to [x50/2, 2 x50], as the plane-shear calibration cuts it.
  SizeDistribution s = SizeDistribution::from_x10_x50_x90(3e-6, 20e-6, 50e-6);
  s.d_min = 10e-6, s.d_max = 40e-6;
  ASSERT_TRUE(s.validate().empty());
  EXPECT_EQ(s.smallest(), 10e-6);
  EXPECT_EQ(s.largest(), 40e-6);
  const auto d = sample_diameters(s, 200000, 13);
  EXPECT_GE(*std::min_element(d.begin(), d.end()), 10e-6);
  EXPECT_LE(*std::max_element(d.begin(), d.end()), 40e-6);
  // The table's CDF, by hand: F(10) = 0.1 + 7/17 0.4, F(20) = 0.5, F(40) = 0.5 + 2/3 0.4. Drawn
  // within the cut, the fraction below x50 is (F(20) - F(10)) / (F(40) - F(10)) = 0.4688; its
  // standard error over 2e5 draws is 1.1e-3, allow 5 of them.
  const double f10 = 0.1 + 7.0 / 17 * 0.4, f40 = 0.5 + 2.0 / 3 * 0.4;
  const double below = static_cast<double>(std::count_if(d.begin(), d.end(), [](double x) { return x < 20e-6; }));
  EXPECT_NEAR(below / static_cast<double>(d.size()), (0.5 - f10) / (f40 - f10), 5.6e-3);
  // One bound alone truncates one end only.
  SizeDistribution upper = SizeDistribution::from_x10_x50_x90(3e-6, 20e-6, 50e-6);
  upper.d_max = 40e-6;
  EXPECT_EQ(upper.smallest(), upper.table_diameter.front());
  const auto u = sample_diameters(upper, 20000, 17);
  EXPECT_LE(*std::max_element(u.begin(), u.end()), 40e-6);
  EXPECT_LT(*std::min_element(u.begin(), u.end()), 3e-6);
}

TEST(SizeDistribution, TruncationOfATableIsValidated) {
  SizeDistribution s = SizeDistribution::from_x10_x50_x90(20e-6, 30e-6, 40e-6);
  s.d_min = 35e-6, s.d_max = 30e-6;
  EXPECT_EQ(s.validate(), std::vector<std::string>{"d_max must exceed d_min"});
  s.d_min = 60e-6, s.d_max = 70e-6;  // beyond the table's largest diameter (42.5 um)
  EXPECT_EQ(s.validate(), std::vector<std::string>{"d_min and d_max leave no part of the table to draw from"});
  s.d_min = -1, s.d_max = 0;
  EXPECT_EQ(s.validate(), std::vector<std::string>{"d_min and d_max must not be negative"});
}

TEST(SizeDistribution, SameSeedSameSizes) {
  SizeDistribution s;
  EXPECT_EQ(sample_diameters(s, 100, 42), sample_diameters(s, 100, 42));
  EXPECT_NE(sample_diameters(s, 100, 42), sample_diameters(s, 100, 43));
}

TEST(SizeDistribution, ValidateListsEveryProblem) {
  SizeDistribution s;
  s.kind = SizeDistribution::Kind::tabulated;
  s.table_diameter = {3e-6, 2e-6};
  s.table_cumulative = {0.1, 0.5, 1.0};
  const auto problems = s.validate();
  EXPECT_EQ(problems.size(), 3u);  // not ascending, length mismatch, does not start at 0
  SizeDistribution u;
  u.d_min = -1, u.d_max = -2;
  EXPECT_EQ(u.validate().size(), 3u);  // d_min, d_max not positive, d_max < d_min
}

}  // namespace
}  // namespace vmst::dem
