// The plane-shear calibration (issue 8 part 2): the steady-state rule on constructed series,
// the root search on a closed-form curve, and on a small 3D vane cell of glass beads: mu_macro
// rises with the contact friction, is low without it, and the search recovers a friction
// from its own mu_macro.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>

#include "vmst/instrument/calibration.h"

namespace vmst::instrument {
namespace {

// A transient decaying onto 0.4 with a fixed +-0.01 alternation: MSER cuts the transient and
// the mean is the plateau; the standard error is that of the alternation.
TEST(SteadyState, CutsTheTransientAndAveragesThePlateau) {
  std::vector<double> x;
  for (int i = 0; i < 30; ++i) x.push_back(0.4 + 0.3 * std::exp(-i / 1.5) + (i % 2 ? 0.01 : -0.01));
  const SteadyState s = steady_state(x);
  EXPECT_GE(s.warmup, 4u) << "0.3 exp(-i/1.5) is below the noise only from i ~ 5";
  EXPECT_LE(s.warmup, 15u);
  EXPECT_NEAR(s.mean, 0.4, 0.003);
  const double m = static_cast<double>(x.size() - s.warmup);
  EXPECT_NEAR(s.standard_error, 0.01 / std::sqrt(m), 0.5 * 0.01 / std::sqrt(m));
  EXPECT_THROW(steady_state({1, 2, 3}), std::invalid_argument);
}

TEST(SteadyState, AStationarySeriesKeepsEveryBlock) {
  const std::vector<double> x{0.50, 0.52, 0.49, 0.51, 0.50, 0.48, 0.52, 0.50};
  const SteadyState s = steady_state(x);
  EXPECT_LE(s.warmup, 1u);
  EXPECT_NEAR(s.mean, 0.5025, 0.005);
}

// mu_macro = 0.1 + 0.5 mu / (0.2 + mu) reaches 0.4 at mu = 0.3 exactly.
FrictionPoint closed_form(double mu) { return {mu, 0.1 + 0.5 * mu / (0.2 + mu), 0.002}; }

// The DEM curve's shape: steep at small mu, levelling off. A line over a wide range misfits it,
// and the fit must say so (the scatter ratio); on a narrow range about the root it recovers it.
TEST(FrictionFit, ACurvedRangeShowsInTheScatterRatioAndANarrowOneFindsTheRoot) {
  FrictionFitParams p;
  p.target = 0.4;
  p.mu_low = 0.02, p.mu_high = 1.5;
  const FrictionFit wide = fit_friction(p, closed_form);
  EXPECT_GT(wide.scatter_ratio, 10) << "a line through a saturating curve, errors of 0.002";
  EXPECT_GT(std::abs(wide.mu - 0.3), 3 * 0.002 / 0.4) << "the wide line's root is off";
  EXPECT_GT(wide.mu_uncertainty, wide.scatter_ratio * 0.002 / 0.4 / std::sqrt(5.0)) << "and its interval says so";
  p.mu_low = 0.27, p.mu_high = 0.33;
  const FrictionFit narrow = fit_friction(p, closed_form);
  // The curvature (f'' = -1.6) bends the points by at most 0.0007 from a line over +-0.03: within
  // their errors, so no widening; the line's root is biased by f''/2 <(mu - 0.3)^2> / f' = 0.0009,
  // inside its interval (0.0022). Over +-0.05 that bias is 0.0025 and would not be.
  EXPECT_DOUBLE_EQ(narrow.scatter_ratio, 1);
  EXPECT_TRUE(narrow.is_increasing && narrow.is_bracketed);
  EXPECT_NEAR(narrow.mu, 0.3, narrow.mu_uncertainty);
  EXPECT_LT(narrow.mu_uncertainty, 0.004);
}

// A line with scatter five times the errors the points claim (as the small DEM cell's runs):
// mu_macro = 0.1 + 2 mu + e_k, e_k up to 0.012 against a claimed 0.002; target 0.26 at mu = 0.08.
FrictionPoint scattered_line(double mu) {
  const double e[5] = {0.01, -0.012, 0.004, 0.008, -0.01};
  return {mu, 0.1 + 2 * mu + e[std::lround(mu / 0.025)], 0.002};
}

TEST(FrictionFit, AnExactLineGivesItsRootAndThePropagatedError) {
  FrictionFitParams p;
  p.target = 0.26;
  p.target_uncertainty = 0.003;
  p.mu_low = 0, p.mu_high = 0.1;
  const FrictionFit f = fit_friction(p, [](double mu) { return FrictionPoint{mu, 0.1 + 2 * mu, 0.002}; });
  ASSERT_EQ(f.curve.size(), 5u);
  EXPECT_NEAR(f.slope, 2, 1e-12);
  EXPECT_NEAR(f.intercept, 0.1, 1e-12);
  EXPECT_DOUBLE_EQ(f.scatter_ratio, 1) << "no scatter: the points' errors stand";
  EXPECT_NEAR(f.mu, 0.08, 1e-12);
  // var = (u^2/n + (mu - mean)^2 u^2 / Sxx + u_t^2) / b^2 with Sxx = 0.00625 (unit weights).
  const double u = 0.002, expected = std::sqrt(u * u / 5 + 0.03 * 0.03 * u * u / 0.00625 + 0.003 * 0.003) / 2;
  EXPECT_NEAR(f.mu_uncertainty, expected, 1e-12);
  EXPECT_TRUE(f.is_increasing);
  EXPECT_TRUE(f.is_bracketed);
}

TEST(FrictionFit, ScatterBeyondThePointsErrorsWidensTheInterval) {
  FrictionFitParams p;
  p.target = 0.26;
  p.mu_low = 0, p.mu_high = 0.1;
  const FrictionFit f = fit_friction(p, scattered_line);
  std::printf("fit: mu = %.5f +- %.5f (Birge ratio %.2f), slope %.3f +- %.3f\n", f.mu, f.mu_uncertainty,
              f.scatter_ratio, f.slope, f.slope_error);
  EXPECT_GT(f.scatter_ratio, 3) << "the residuals are ~5x the claimed errors";
  EXPECT_NEAR(f.mu, 0.08, 2 * f.mu_uncertainty);
  // The points' own errors would put the truth 2 of them away: the scaling is what covers it.
  EXPECT_GT(std::abs(f.mu - 0.08), 1.5 * f.mu_uncertainty / f.scatter_ratio);
  EXPECT_TRUE(f.is_increasing);
}

TEST(FrictionFit, AFlatCurveHasNoRootAndBadInputThrows) {
  FrictionFitParams p;
  p.mu_low = 0, p.mu_high = 0.1;
  const FrictionFit f = fit_friction(p, [](double mu) { return FrictionPoint{mu, 0.3 + (mu > 0.04 ? 0.005 : -0.005), 0.01}; });
  EXPECT_FALSE(f.is_increasing) << "a step of one error bar over the range is no slope";
  p.points = 2;
  EXPECT_THROW(fit_friction(p, scattered_line), std::invalid_argument);
  p.points = 5;
  EXPECT_THROW(fit_friction(p, [](double mu) { return FrictionPoint{mu, mu, 0}; }), std::invalid_argument);
}

// A small cell of glass beads at 5 kPa: 8 x 5 x50 periodic box, 150 beads, short runs.
PlaneShearParams small_glass() {
  PlaneShearParams p;
  p.material = material_defaults(MaterialKind::glass_beads);
  p.sizes = dem::SizeDistribution::from_x10_x50_x90(20e-6, 30e-6, 40e-6);
  p.length_x = 8, p.length_y = 5;  // periodic lengths >= 3 (d_max + skin)
  p.particle_count = 150;
  p.strain = 0.6;
  p.block_strain = 0.075;
  return p;
}

class PlaneShear : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { bench_ = new PlaneShearBench(small_glass()); }
  static void TearDownTestSuite() {
    delete bench_;
    bench_ = nullptr;
  }
  // One run per friction, kept for the whole program. A map: a test holds references to several
  // runs at once, which a vector's growth would leave dangling (ASan caught exactly that).
  static const PlaneShearResult& at(double mu) {
    if (const auto it = runs().find(mu); it != runs().end()) return it->second;
    const PlaneShearResult& r = runs().emplace(mu, bench_->shear(mu)).first->second;
    std::printf("mu = %.3f: mu_macro = %.4f +- %.4f (warm-up %zu of %zu), sigma = %.0f Pa, I = %.3g, phi = %.3f, %.1f s\n",
                mu, r.mu_macro, r.mu_uncertainty, r.warmup_blocks, r.block_mu.size(), r.sigma, r.inertial_number,
                r.solid_fraction, r.seconds);
    return r;
  }
  static std::map<double, PlaneShearResult>& runs() {
    static std::map<double, PlaneShearResult> cache;
    return cache;
  }
  static PlaneShearBench* bench_;
};
PlaneShearBench* PlaneShear::bench_ = nullptr;

TEST_F(PlaneShear, HoldsTheNormalStressAndShearsQuasiStatically) {
  const PlaneShearResult& r = at(0.1);
  EXPECT_NEAR(r.sigma / 5e3, 1, 0.03) << "the force-controlled wall holds sigma";
  EXPECT_NEAR(r.inertial_number, 1e-2, 1e-3);
  EXPECT_GT(r.solid_fraction, 0.45);
  EXPECT_LT(r.solid_fraction, 0.66);
  EXPECT_GE(r.block_mu.size() - r.warmup_blocks, 4u) << "MSER searches the first half only";
}

// Frictionless spheres flow at mu_macro ~ 0.1 in the quasi-static limit (Peyneau & Roux,
// PRE 77, 011307, 2008); the rolling arm sqrt(2 r_eff xi) the chapter keeps at mu = 0, the
// vanes and I = 1e-2 add a little, so "a few tenths at most": below 0.3.
TEST_F(PlaneShear, MacroscopicFrictionRisesWithContactFrictionFromALowValue) {
  const PlaneShearResult& r0 = at(0);
  const PlaneShearResult& r05 = at(0.05);
  const PlaneShearResult& r1 = at(0.1);
  EXPECT_GT(r0.mu_macro, 0.03);
  EXPECT_LT(r0.mu_macro, 0.3);
  const auto rises = [](const PlaneShearResult& a, const PlaneShearResult& b) {
    return b.mu_macro - a.mu_macro > 2 * std::hypot(a.mu_uncertainty, b.mu_uncertainty);
  };
  EXPECT_TRUE(rises(r0, r05)) << r0.mu_macro << " -> " << r05.mu_macro;
  EXPECT_TRUE(rises(r0, r1)) << r0.mu_macro << " -> " << r1.mu_macro;
  EXPECT_GE(r1.mu_macro, r05.mu_macro - 2 * std::hypot(r05.mu_uncertainty, r1.mu_uncertainty));
}

// The calibration run backwards: the target is mu_macro measured at mu = 0.05 on the same
// packing (the runs are deterministic); the line is fitted through five runs on [0, 0.1], where
// the curve is steep (above mu ~ 0.15 it flattens into the noise of this small cell). The runs
// scatter about the line by more than their block errors (measured: 0.177, 0.228, 0.329, 0.267,
// 0.403 with errors 0.012-0.037, Birge ratio 2.2; the false-position search this replaces
// trusted each run to its own error), which the fit carries into the interval; the target, one
// such run, is uncertain by its own error scaled alike.
TEST_F(PlaneShear, LineFitRecoversAFrictionFromItsOwnMacroscopicFriction) {
  const double truth = 0.05;
  const PlaneShearResult& at_truth = at(truth);
  FrictionFitParams p;
  p.target = at_truth.mu_macro;
  p.mu_low = 0, p.mu_high = 0.1;
  p.points = 5;
  const FrictionFit f = fit_friction(p, [](double mu) {
    const PlaneShearResult& r = at(mu);
    return FrictionPoint{mu, r.mu_macro, r.mu_uncertainty};
  });
  const double target_part = f.scatter_ratio * at_truth.mu_uncertainty / f.slope;
  const double uncertainty = std::hypot(f.mu_uncertainty, target_part);
  std::printf("fit: mu_macro = %.4f + %.3f mu (slope +- %.3f, Birge ratio %.2f); recovered mu = %.4f +- %.4f (truth %.2f)\n",
              f.intercept, f.slope, f.slope_error, f.scatter_ratio, f.mu, uncertainty, truth);
  ASSERT_TRUE(f.is_increasing);
  ASSERT_TRUE(f.is_bracketed);
  EXPECT_NEAR(f.mu, truth, 3 * uncertainty);
  EXPECT_LT(uncertainty, 0.02) << "the calibration resolves mu to 40 % of the truth";
}

}  // namespace
}  // namespace vmst::instrument

namespace vmst::instrument {
namespace {

// The yield locus on the 3D cell with the real parameter sets (chapter: ring shear tests found
// the glass beads free flowing, KCl very cohesive to cohesive). KCl's adhesion is eta = 1 at
// 0.5 kPa on x50 = 20 um (F_adh / (sigma_pre x50^2) = 0.5 at sigma_pre = 1 kPa), the glass
// beads' eta = 0.2 on x50 = 30 um (0.1): KCl's cohesion is clearly positive, the glass beads'
// a fraction of it and small against sigma_pre.
PlaneShearParams small(MaterialKind kind) {
  PlaneShearParams p;
  p.material = material_defaults(kind);
  p.normal_stress = 1e3;
  p.strain = 0.6;
  p.block_strain = 0.05;
  if (kind == MaterialKind::kcl) {
    // KCl cut to [x50/2, 2 x50] (x10 = 3 um would set a 7x shorter step), as vmst calibrate does.
    p.x50 = 20e-6;
    p.sizes.kind = dem::SizeDistribution::Kind::tabulated;
    p.sizes.table_diameter = {10e-6, 20e-6, 40e-6};
    p.sizes.table_cumulative = {0, 0.47, 1};
    p.sizes.d_min = p.sizes.d_max = 0;  // the table is the cut already
    p.length_x = 10, p.length_y = 7, p.particle_count = 220;
    p.overlap_fraction = 5e-4;  // the linear law does not stiffen in force chains (as vmst calibrate)
  } else {
    p.sizes = dem::SizeDistribution::from_x10_x50_x90(20e-6, 30e-6, 40e-6);
    p.length_x = 10, p.length_y = 5, p.particle_count = 250;
  }
  return p;
}

TEST(PlaneShearYieldLocus, KclIsCohesiveGlassBeadsNearlyCohesionless) {
  YieldTestResult r[2];
  const MaterialKind kinds[2] = {MaterialKind::kcl, MaterialKind::glass_beads};
  for (int k = 0; k < 2; ++k) {
    const PlaneShearBench bench(small(kinds[k]));
    r[k] = bench.yield_test({0.25, 0.5, 0.75}, 0.2, 0.04, 5);
    const auto& l = r[k].locus;
    std::printf("%s: preshear (%.0f, %.0f) Pa, failure", material_name(kinds[k]), r[k].preshear.sigma, r[k].preshear.tau);
    for (const auto& f : r[k].failure) std::printf(" (%.0f, %.0f)", f.sigma, f.tau);
    std::printf(" Pa; c = %.0f Pa, phi_i = %.1f deg, sigma_c = %.0f Pa, sigma_1 = %.0f Pa, ff_c = %.3g (%s)\n", l.cohesion,
                l.friction_angle * 180 / M_PI, l.sigma_c, l.sigma_1, l.ff_c, std::string(analysis::name(l.flowability)).c_str());
    EXPECT_NEAR(r[k].preshear.sigma / 1e3, 1, 0.03) << "the wall holds sigma_pre";
  }
  const auto& kcl = r[0].locus;
  const auto& glass = r[1].locus;
  EXPECT_GT(kcl.cohesion, 0.1e3) << "clearly cohesive: 10 % of sigma_pre";
  EXPECT_LT(std::abs(glass.cohesion), 0.05e3) << "nearly cohesionless";
  EXPECT_GT(kcl.cohesion, 2 * std::abs(glass.cohesion));
  // KCl: Jenike's cohesive or very cohesive (ff_c < 4), as the ring shear test found. The
  // glass beads' steady-flow circle is not asserted: in this 250-bead cell their preshear
  // point lies above the line through the failure points (no tangent circle); the larger
  // cell of vmst calibrate yield-locus gives ff_c > 10 (README).
  ASSERT_TRUE(kcl.is_valid);
  EXPECT_LT(kcl.ff_c, 4);
}

}  // namespace
}  // namespace vmst::instrument
