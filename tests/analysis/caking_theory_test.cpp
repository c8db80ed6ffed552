// The minimal-dissipation theory of caking shear bands (chapter eqs. 8-12) against closed
// forms: the limits t_c -> 0 and infinity, the profile's normalisation, a minimiser on a
// function with a known minimum, and the chapter's qualitative claims.
#include "vmst/analysis/caking_theory.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace vmst::analysis {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The 2D study in natural units: P = <d> = m = 1, shear rate 5e-4 sqrt(P/m), width 88 <d>.
ShearBandGeometry chapter_cell(double l_y = 88, double y_sb = 0) {
  ShearBandGeometry g;
  g.l_x = 88;
  g.l_y = l_y;
  g.gamma_dot = 5e-4;
  g.y_sb = y_sb;
  return g;
}

CakingRheologyParams rheology(double gamma_dot_t_c, double gamma_dot = 5e-4) {
  CakingRheologyParams p;
  p.t_c = gamma_dot_t_c / gamma_dot;
  return p;
}

TEST(CakingTheory, ValidateNamesEveryBadField) {
  CakingRheologyParams p;
  p.mass = 0;
  p.pressure = -1;
  p.t_c = -1;
  p.b_0 = -1;
  EXPECT_EQ(p.validate().size(), 4u);
  ShearBandGeometry g;
  g.y_sb = 1e3;
  g.gamma_dot = 0;
  EXPECT_EQ(g.validate().size(), 2u);
  EXPECT_TRUE(CakingRheologyParams{}.validate().empty());
  EXPECT_TRUE(ShearBandGeometry{}.validate().empty());
}

TEST(CakingTheory, AccommodationFractionLimitsAndEq10) {
  EXPECT_EQ(accommodated_fraction(1.0, 0), 1.0);
  EXPECT_EQ(accommodated_fraction(1.0, kInf), 0.0);
  EXPECT_NEAR(accommodated_fraction(2.0, 0.5), 1 - std::exp(-1.0), 1e-15);
  // Faster layers have younger contacts, so less adhesion: shear weakening.
  EXPECT_GT(accommodated_fraction(0.1, 3.0), accommodated_fraction(1.0, 3.0));
}

TEST(CakingTheory, ProfileCarriesTheWallVelocity) {
  // With tau = 1 and b = 0 the dissipation is L_x int G dy = L_x gamma_dot L_y (eq. 8's
  // normalisation) for every band width.
  CakingRheologyParams p;
  p.tau_0 = 1, p.tau_1 = 0, p.b_0 = 0, p.b_1 = 0;
  const ShearBandGeometry g = chapter_cell();
  for (double w : {0.5, 3.0, 20.0, 200.0}) {
    EXPECT_NEAR(dissipation_rate(p, g, w), g.l_x * g.gamma_dot * g.l_y, 1e-12 * g.l_x * g.l_y * g.gamma_dot)
        << "w = " << w;
  }
}

TEST(CakingTheory, IntegralMatchesClosedFormInBothLimits) {
  for (double y_sb : {0.0, 17.0}) {
    const ShearBandGeometry g = chapter_cell(88, y_sb);
    for (double w : {0.5, 2.0, 11.0, 60.0, 500.0}) {
      CakingRheologyParams p = rheology(1);
      p.t_c = 0;
      const double adh = dissipation_rate_limit(p, g, w, CakingLimit::kAdhesionDominated);
      EXPECT_NEAR(dissipation_rate(p, g, w), adh, 1e-10 * adh) << "t_c = 0, w = " << w << ", y_sb = " << y_sb;
      p.t_c = kInf;
      const double cem = dissipation_rate_limit(p, g, w, CakingLimit::kCementationDominated);
      EXPECT_NEAR(dissipation_rate(p, g, w), cem, 1e-10 * cem) << "t_c = inf, w = " << w << ", y_sb = " << y_sb;
      EXPECT_GT(adh, cem);  // the adhesive bulk is stronger
    }
  }
}

TEST(CakingTheory, FiniteTcApproachesTheLimits) {
  // The finite-t_c integrand tends to the limits; the remainder is bounded by
  // tau_1 L_x L_y / t_c (t_c large) and by the band's peak factor (t_c small).
  const ShearBandGeometry g = chapter_cell();
  for (double w : {1.0, 10.0, 100.0}) {
    const CakingRheologyParams slow = rheology(1e6);
    const double cem = dissipation_rate_limit(slow, g, w, CakingLimit::kCementationDominated);
    EXPECT_GT(dissipation_rate(slow, g, w), cem);
    EXPECT_LT(dissipation_rate(slow, g, w) - cem, 1.01 * slow.tau_1 * g.l_x * g.l_y / slow.t_c);
    const CakingRheologyParams fast = rheology(1e-6);
    const double adh = dissipation_rate_limit(fast, g, w, CakingLimit::kAdhesionDominated);
    EXPECT_NEAR(dissipation_rate(fast, g, w), adh, 1e-12 * adh);
  }
}

TEST(CakingTheory, WideBandIsHomogeneousShear) {
  const ShearBandGeometry g = chapter_cell();
  const CakingRheologyParams p = rheology(3);
  const double e_hom = dissipation_rate_homogeneous(p, g);
  EXPECT_NEAR(dissipation_rate(p, g, 1e5), e_hom, 1e-8 * e_hom);
}

TEST(CakingTheory, MinimiserFindsAKnownMinimum) {
  // f(w) = a/w + c w + d has its only minimum at sqrt(a/c).
  BandSearchOptions opt;
  opt.w_min = 0.1, opt.w_max = 1e3;
  const BandMinimum m = minimise_band_width([](double w) { return 8 / w + 0.5 * w + 3; }, opt);
  ASSERT_TRUE(m.has_finite_minimum);
  EXPECT_NEAR(m.w_sb, 4.0, 4e-6);
  EXPECT_NEAR(m.e_dis, 7.0, 1e-12);
  // Of two minima the lower one is kept: f = (ln w)^2 (ln w - 3)^2 - 0.1 ln w has minima near
  // w = 1 and w = e^3, the second lower.
  const BandMinimum two = minimise_band_width(
      [](double w) {
        const double x = std::log(w);
        return x * x * (x - 3) * (x - 3) - 0.1 * x;
      },
      opt);
  ASSERT_TRUE(two.has_finite_minimum);
  EXPECT_NEAR(std::log(two.w_sb), 3.0, 0.02);
  // Monotone functions have none.
  EXPECT_FALSE(minimise_band_width([](double w) { return 1 / w; }, opt).has_finite_minimum);
  EXPECT_FALSE(minimise_band_width([](double w) { return w; }, opt).has_finite_minimum);
}

TEST(CakingTheory, NoFiniteMinimumInEitherLimit) {
  // Chapter: in the cementation and the adhesion dominated regime E decreases monotonically
  // with w, so the least dissipation is homogeneous shear.
  for (double l_y : {44.0, 88.0, 176.0}) {
    const ShearBandGeometry g = chapter_cell(l_y);
    CakingRheologyParams p;
    for (double t_c : {0.0, kInf}) {
      p.t_c = t_c;
      const BandMinimum m = predicted_band_width(p, g);
      EXPECT_FALSE(m.has_finite_minimum) << "L_y = " << l_y << ", t_c = " << t_c << ", w = " << m.w_sb;
    }
  }
}

TEST(CakingTheory, IntermediateRatesLocaliseIntoAFiniteBand) {
  const ShearBandGeometry g = chapter_cell(88);
  const BandMinimum m = predicted_band_width(rheology(3), g);
  ASSERT_TRUE(m.has_finite_minimum);
  EXPECT_TRUE(m.is_below_homogeneous());
  // The minimum is a minimum of the integrated E: no grid point of a fine scan is lower.
  for (int i = 0; i <= 400; ++i) {
    const double w = 0.5 * std::pow(1760.0, i / 400.0);
    EXPECT_GE(dissipation_rate(rheology(3), g, w), m.e_dis * (1 - 1e-12)) << "w = " << w;
  }
}

TEST(CakingTheory, BandWidthGrowsSubLinearlyWithGammaDotTc) {
  const ShearBandGeometry g = chapter_cell(88);
  double previous_w = 0;
  double previous_gt = 0;
  for (double gt : {1.0, 3.0, 10.0, 30.0}) {
    const BandMinimum m = predicted_band_width(rheology(gt), g);
    ASSERT_TRUE(m.has_finite_minimum) << "gamma_dot t_c = " << gt;
    if (previous_w > 0) {
      EXPECT_GT(m.w_sb, previous_w);
      EXPECT_LT(m.w_sb / previous_w, gt / previous_gt);
    }
    previous_w = m.w_sb;
    previous_gt = gt;
  }
}

TEST(CakingTheory, BandWidthScalesWithSystemSizeWhileNarrow) {
  // With w << L_y the erf factor is 1 and E / (gamma_dot L_y) depends on w only through
  // w / (gamma_dot L_y t_c): the local theory's band width is proportional to L_y at fixed
  // gamma_dot t_c. Larger cells localise at lower gamma_dot t_c.
  const BandMinimum small = predicted_band_width(rheology(10), chapter_cell(88));
  const BandMinimum large = predicted_band_width(rheology(10), chapter_cell(176));
  ASSERT_TRUE(small.has_finite_minimum && large.has_finite_minimum);
  EXPECT_NEAR(large.w_sb / small.w_sb, 2.0, 1e-3);
  EXPECT_FALSE(predicted_band_width(rheology(1), chapter_cell(44)).has_finite_minimum);
  EXPECT_TRUE(predicted_band_width(rheology(1), chapter_cell(176)).has_finite_minimum);
}

}  // namespace
}  // namespace vmst::analysis
