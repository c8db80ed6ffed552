#include "vmst/dem/size_distribution.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>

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
