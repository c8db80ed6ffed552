// The Schulze/Jenike evaluation of a yield locus (issue 8 part 2) on constructed Mohr circles.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "vmst/analysis/yield_locus.h"

namespace vmst::analysis {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

// A locus tau = c + tan(phi) sigma and the steady-flow circle of centre s tangent to it, with
// the preshear point at the tangent point; failure points on the locus at smaller sigma.
struct Constructed {
  StressPoint preshear;
  std::vector<StressPoint> failure;
  double radius;
};
Constructed construct(double c, double phi, double s) {
  Constructed k;
  const double mu = std::tan(phi);
  k.radius = (mu * s + c) * std::cos(phi);
  k.preshear = {s - k.radius * std::sin(phi), k.radius * std::cos(phi)};
  for (const double f : {0.2, 0.4, 0.6, 0.8}) {
    const double sigma = f * k.preshear.sigma;
    k.failure.push_back({sigma, c + mu * sigma});
  }
  return k;
}

TEST(YieldLocus, RecoversTheConstructedCircles) {
  const double c = 1.5, phi = 30 * kDeg, s = 20;
  const Constructed k = construct(c, phi, s);
  const YieldLocus y = yield_locus(k.preshear, k.failure);
  ASSERT_TRUE(y.is_valid);
  EXPECT_NEAR(y.cohesion, c, 1e-12);
  EXPECT_NEAR(y.friction_angle, phi, 1e-12);
  EXPECT_NEAR(y.sigma_c, 2 * c * (1 + std::sin(phi)) / std::cos(phi), 1e-10);
  EXPECT_NEAR(y.sigma_1, s + k.radius, 1e-9);
  EXPECT_NEAR(y.sigma_2, s - k.radius, 1e-9);
  EXPECT_NEAR(y.effective_angle, std::asin(k.radius / s), 1e-12);
  EXPECT_NEAR(y.ff_c, (s + k.radius) / y.sigma_c, 1e-9);
  // sigma_c: the circle through the origin is tangent to the locus.
  const double centre = 0.5 * y.sigma_c;
  EXPECT_NEAR((std::tan(phi) * centre + c) * std::cos(phi), centre, 1e-10);
}

TEST(YieldLocus, CohesionlessLocusIsFreeFlowing) {
  const Constructed k = construct(0, 25 * kDeg, 10);
  const YieldLocus y = yield_locus(k.preshear, k.failure);
  ASSERT_TRUE(y.is_valid);
  EXPECT_NEAR(y.cohesion, 0, 1e-12);
  EXPECT_EQ(y.sigma_c, 0);
  EXPECT_TRUE(std::isinf(y.ff_c));
  EXPECT_EQ(y.flowability, Flowability::free_flowing);
  EXPECT_NEAR(y.effective_angle, 25 * kDeg, 1e-12);  // without cohesion phi_e = phi_i
}

TEST(YieldLocus, JenikeClasses) {
  EXPECT_EQ(jenike_class(0.5), Flowability::not_flowing);
  EXPECT_EQ(jenike_class(1.5), Flowability::very_cohesive);
  EXPECT_EQ(jenike_class(3), Flowability::cohesive);
  EXPECT_EQ(jenike_class(7), Flowability::easy_flowing);
  EXPECT_EQ(jenike_class(12), Flowability::free_flowing);
  EXPECT_EQ(name(Flowability::cohesive), "cohesive");
}

TEST(YieldLocus, NeedsTwoDistinctNormalStresses) {
  const std::vector<StressPoint> one{{1, 1}};
  EXPECT_FALSE(yield_locus({2, 1.5}, one).is_valid);
  const std::vector<StressPoint> same{{1, 1}, {1, 1.2}};
  EXPECT_FALSE(yield_locus({2, 1.5}, same).is_valid);
}

}  // namespace
}  // namespace vmst::analysis
