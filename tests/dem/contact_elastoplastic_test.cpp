// Model 3 (elastoplastic with adhesion turning into cementation, chapter eqs. 6-7): the
// loading/unloading loop, the residual plastic overlap, the unloading stiffness growing as
// sqrt(xi_max), and the transition of the tensile threshold from adhesion to cementation.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "contact_testing.h"
#include "vmst/dem/contact/registry.h"

namespace vmst::dem::contact {
namespace {

constexpr double kREff = 4e-6;  // [m]
const ElastoplasticCementParams kParams{};  // the KCl defaults

PairModel<ElastoplasticCement> model(const ElastoplasticCementParams& p = kParams) {
  return {ElastoplasticCement(p, PackingScales{}), Friction(FrictionParams{})};
}

PairKinematics at_rest(double xi, double dt) {
  PairKinematics k;
  k.n = {0, 0, 1};
  k.xi = xi;
  k.r_eff = kREff;
  k.m_eff = 1e-12;
  k.lever_i = k.lever_j = 8e-6;
  k.v_t.setZero();
  k.v_roll.setZero();
  k.dt = dt;
  return k;
}

// The branch stiffnesses written out from eq. 6 with the documented constants.
double k1() { return kParams.sigma_pl * kParams.c_pl * kREff; }
double k2(double xi_max) { return std::max(k1(), kParams.e_el * kParams.c_el * std::sqrt(kREff * xi_max)); }

constexpr double kXMax = 4e-8;  // well above the overlap where k2 overtakes k1

TEST(ElastoplasticCement, LoadingUnloadingLoopAndResidualPlasticOverlap) {
  ASSERT_GT(k2(kXMax), 2 * k1());
  const auto m = model();
  History h;
  const int n = 400;
  for (int s = 1; s <= n; ++s) {  // virgin loading on k_1
    const double xi = kXMax * s / n;
    EXPECT_NEAR(interact(m, at_rest(xi, 0), h).f_n, k1() * xi, 1e-9 * k1() * xi);
  }
  // Unload: a straight line of slope k_2(xi_max) through (xi_max, k_1 xi_max) into tension, down
  // to the tensile threshold (age 0: the adhesive term); find the zero crossing from the
  // sampled forces alone.
  const double f_adh = kParams.sigma_adh * kParams.chi_adh * kREff * kREff * (1 + kXMax / kREff);
  double xi_prev = kXMax, f_prev = k1() * kXMax, crossing = -1;
  for (int s = n - 1; s >= 1; --s) {  // stop short of xi = 0, where the bond would open
    const double xi = kXMax * s / n;
    const double f = interact(m, at_rest(xi, 0), h).f_n;
    const double line = k1() * kXMax - k2(kXMax) * (kXMax - xi);
    EXPECT_NEAR(f, std::max(line, -f_adh), 1e-6 * k1() * kXMax) << "xi = " << xi;
    if (f_prev > 0 && f <= 0) crossing = xi_prev - f_prev * (xi_prev - xi) / (f_prev - f);
    xi_prev = xi;
    f_prev = f;
  }
  const double xi_pl = kXMax * (1 - k1() / k2(kXMax));
  EXPECT_GT(crossing, 0.3 * kXMax) << "a visible plastic overlap";
  EXPECT_NEAR(crossing, xi_pl, 1e-6 * kXMax);
  EXPECT_NEAR(h.xi_plastic, xi_pl, 1e-9 * kXMax);
  // Reload: back up the same line to (xi_max, k_1 xi_max), then on along k_1 (memory of xi_max).
  for (int s = 1; s <= n; ++s) {
    const double xi = kXMax * s / n;
    const double f = interact(m, at_rest(xi, 0), h).f_n;
    if (xi >= xi_pl) {
      EXPECT_NEAR(f, k2(kXMax) * (xi - xi_pl), 1e-6 * k1() * kXMax);
    }
  }
  EXPECT_NEAR(interact(m, at_rest(1.5 * kXMax, 0), h).f_n, 1.5 * k1() * kXMax, 1e-9 * k1() * kXMax);
  EXPECT_DOUBLE_EQ(h.xi_max, 1.5 * kXMax);
}

double unloading_slope(double x_max) {
  const auto m = model();
  History h;
  for (int s = 1; s <= 100; ++s) interact(m, at_rest(x_max * s / 100, 0), h);
  const double d = 1e-4 * x_max;
  History a = h, b = h;
  const double x = 0.98 * x_max;  // still in compression for every x_max tested
  return (interact(m, at_rest(x + d, 0), a).f_n - interact(m, at_rest(x - d, 0), b).f_n) / (2 * d);
}

TEST(ElastoplasticCement, UnloadingStiffnessScalesWithSqrtXiMax) {
  const double slope = unloading_slope(kXMax);
  EXPECT_NEAR(slope, kParams.e_el * kParams.c_el * std::sqrt(kREff * kXMax), 1e-6 * slope);
  EXPECT_NEAR(unloading_slope(4 * kXMax) / slope, 2, 1e-6);
  EXPECT_NEAR(unloading_slope(9 * kXMax) / slope, 3, 1e-6);
  // Below the overlap where E_el L_el reaches k_1, the contact is elastic along k_1.
  const double x_small = 0.1 * k1() * k1() / (std::pow(kParams.e_el * kParams.c_el, 2) * kREff);
  EXPECT_NEAR(unloading_slope(x_small), k1(), 1e-6 * k1());
}

// Tensile threshold at age t_k after loading to kXMax: the most tensile force reached while
// pulling apart quasi-statically.
double pull_off(const ElastoplasticCementParams& p, double age) {
  const auto m = model(p);
  History h;
  for (int s = 1; s <= 100; ++s) interact(m, at_rest(kXMax * s / 100, 0), h);
  const int hold_steps = 200;
  for (int s = 0; s < hold_steps; ++s) interact(m, at_rest(kXMax, age / hold_steps), h);
  // Steps of 1e-10 m until the bond opens, then again from the last closed state in 1e-13 m.
  double min_force = 0, xi = kXMax;
  for (const double step : {1e-10, 1e-13}) {
    for (; xi > -kXMax; xi -= step) {
      const History before = h;
      const ContactForce c = interact(m, at_rest(xi, 0), h);
      if (!c.is_closed) {
        h = before;
        xi += step;
        break;
      }
      min_force = std::min(min_force, c.f_n);
    }
  }
  if (xi <= -kXMax) ADD_FAILURE() << "the contact never opened";
  return -min_force;
}

TEST(ElastoplasticCement, TensileThresholdTurnsFromAdhesionIntoCementation) {
  ElastoplasticCementParams p = kParams;
  p.sigma_cem = 5e7;  // a strong cement, so that the transition is clear
  const double adhesive = p.sigma_adh * p.chi_adh * kREff * kREff * (1 + kXMax / kREff);
  const double cement = p.sigma_cem * p.chi_cem * kREff * kXMax;
  ASSERT_GT(cement, 2 * adhesive) << "choose parameters where the transition is visible";
  std::vector<double> thresholds;
  for (const double a : {0.0, 0.5, 1.0, 3.0, 20.0}) {
    const double expected = adhesive * std::exp(-a) + cement * (1 - std::exp(-a));
    thresholds.push_back(pull_off(p, a * p.t_c));
    EXPECT_NEAR(thresholds.back(), expected, 1e-6 * cement) << "age " << a << " t_c";
  }
  EXPECT_NEAR(thresholds.front(), adhesive, 1e-6 * cement);
  EXPECT_NEAR(thresholds.back(), cement, 1e-6 * cement);
  for (std::size_t k = 1; k < thresholds.size(); ++k) EXPECT_GT(thresholds[k], thresholds[k - 1]);
}

// Collision time: a quarter period on k_1 in, a quarter period on k_2 out.
TEST(ElastoplasticCement, CollisionTimeMatchesAnUndampedImpact) {
  ElastoplasticCementParams p = kParams;
  p.damping = 0;
  p.sigma_adh = p.sigma_cem = 0;
  testing::TwoBody<ElastoplasticCement> tb;
  FrictionParams f;
  f.mu = f.mu_r = f.mu_r_load = f.mu_o = 0;
  tb.model = {ElastoplasticCement(p, PackingScales{}), Friction(f)};
  tb.i = testing::sphere(10e-6, 1990);
  tb.j = testing::sphere(7e-6, 1990);
  tb.i.x = {17e-6 + 1e-12, 0, 0};
  tb.i.v = {-1, 0, 0};
  const PairKinematics k0 = testing::kinematics(tb.i, tb.j, 0);
  const double t = tb.model.normal.collision_time(k0.r_eff, k0.m_eff, 1);
  tb.dt = t / 2000;
  // Count the steps that carry force: after unloading, the spheres part over the plastic
  // overlap without force (no adhesion here).
  int steps = 0;
  for (int s = 0; s < 6000; ++s) {
    tb.step();
    if (tb.last.f_n > 0) ++steps;
  }
  EXPECT_NEAR(steps * tb.dt, t, 2e-3 * t);
  // Restitution of the plastic impact: sqrt(k_1/k_2), from the energy kept on the k_2 branch.
  const double x_max = 1 * std::sqrt(k0.m_eff / (p.sigma_pl * p.c_pl * k0.r_eff));
  const double k2_max = tb.model.normal.unloading_stiffness(k0.r_eff, x_max);
  EXPECT_NEAR((tb.i.v - tb.j.v).x(), std::sqrt(p.sigma_pl * p.c_pl * k0.r_eff / k2_max), 2e-3);
}

}  // namespace
}  // namespace vmst::dem::contact
