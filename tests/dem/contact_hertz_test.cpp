// Model 1 (Hertz viscoelastic with constant adhesion) against closed-form answers: head-on
// impact (duration, maximum overlap), restitution as a function of damping against an
// independent fine-step integration, and the pull-off force.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "contact_testing.h"
#include "vmst/dem/contact/registry.h"

namespace vmst::dem::contact {
namespace {

using testing::TwoBody;

constexpr double kE = 1e7;  // a reduced modulus, as the runs use [Pa]
constexpr PackingScales kScales{.mean_diameter = 30e-6, .mean_r_eff = 7.5e-6};

FrictionParams frictionless() {
  FrictionParams f;
  f.mu = f.mu_r = f.mu_r_load = f.mu_o = 0;
  return f;
}

// Head-on collision of two unequal glass beads at speed v; returns the pair after the contact.
struct HeadOn {
  double duration = 0;     // [s]
  double max_overlap = 0;  // [m]
  double restitution = 0;  // -(relative normal speed after) / (before)
};

HeadOn head_on(double damping, double v, int steps_per_collision) {
  TwoBody<HertzAdhesive> tb;
  tb.model = {HertzAdhesive({.e_el = kE, .damping = damping, .f_adh = 0}, kScales), Friction(frictionless())};
  tb.i = testing::sphere(15e-6, 2500);
  tb.j = testing::sphere(12e-6, 2500);
  tb.i.x = {tb.i.radius + tb.j.radius + 1e-9, 0, 0};
  tb.i.v = {-v, 0, 0};
  const PairKinematics k0 = testing::kinematics(tb.i, tb.j, 0);
  tb.dt = tb.model.normal.collision_time(k0.r_eff, k0.m_eff, v) / steps_per_collision;
  HeadOn out;
  int first = -1, last = -1;
  // The contact starts and ends between steps: interpolate xi linearly to its zero crossings.
  double xi_prev = testing::kinematics(tb.i, tb.j, tb.dt).xi, t_start = 0, t_end = 0;
  for (int s = 1; s < 4 * steps_per_collision; ++s) {
    tb.step();
    const double xi = testing::kinematics(tb.i, tb.j, tb.dt).xi;
    if (xi > 0 && first < 0) {
      first = s;
      t_start = (s - xi / (xi - xi_prev)) * tb.dt;
    }
    if (first >= 0 && xi <= 0 && last < 0) {
      last = s;
      t_end = (s - xi / (xi - xi_prev)) * tb.dt;
    }
    out.max_overlap = std::max(out.max_overlap, xi);
    xi_prev = xi;
  }
  EXPECT_GT(first, 0);
  EXPECT_GT(last, first);
  out.duration = t_end - t_start;
  out.restitution = (tb.i.v - tb.j.v).x() / v;
  return out;
}

// The analytic Hertz impact, computed here from its definition: 1/2 m v^2 = 2/5 K xi_max^(5/2)
// with K = 4/3 E sqrt(r_eff), and T = 2 xi_max / v * int_0^1 (1 - u^(5/2))^(-1/2) du, the
// integral by the substitution u = 1 - w^2 (removes the end singularity) and Simpson's rule.
double hertz_integral() {
  const int n = 200000;
  const auto f = [](double w) {
    const double u = 1 - w * w;
    const double g = 1 - std::pow(u, 2.5);
    return w == 0 ? 2 / std::sqrt(2.5) : 2 * w / std::sqrt(g);  // du = 2 w dw
  };
  double sum = f(0) + f(1);
  for (int k = 1; k < n; ++k) sum += (k % 2 ? 4 : 2) * f(static_cast<double>(k) / n);
  return sum / (3.0 * n);
}

TEST(HertzAdhesive, HeadOnImpactMatchesTheAnalyticHertzSolution) {
  const auto bi = testing::sphere(15e-6, 2500), bj = testing::sphere(12e-6, 2500);
  const double r_eff = bi.radius * bj.radius / (bi.radius + bj.radius);
  const double m_eff = bi.mass * bj.mass / (bi.mass + bj.mass);
  for (const double v : {0.01, 0.1}) {
    const double K = 4.0 / 3.0 * kE * std::sqrt(r_eff);
    const double xi_max = std::pow(5 * m_eff * v * v / (4 * K), 0.4);
    const double duration = 2 * xi_max / v * hertz_integral();

    const HeadOn h = head_on(0, v, 1000);
    // Measured 5e-7 at 1000 steps per collision; the issue asks for 1 %.
    EXPECT_NEAR(h.max_overlap, xi_max, 1e-5 * xi_max) << "v = " << v;
    EXPECT_NEAR(h.duration, duration, 1e-5 * duration) << "v = " << v;
    EXPECT_NEAR(h.restitution, 1, 1e-4) << "v = " << v;

    const HertzAdhesive law({.e_el = kE, .damping = 0, .f_adh = 0}, kScales);
    EXPECT_NEAR(law.max_overlap(r_eff, m_eff, v), xi_max, 1e-9 * xi_max);
    EXPECT_NEAR(law.collision_time(r_eff, m_eff, v), duration, 1e-6 * duration);
  }
}

// The reference: the scalar equation m_eff xi'' = -(K xi^(3/2) + gamma_n sqrt(xi) xi'),
// written out here and integrated with RK4 at 100x finer steps than the two-body run.
double restitution_reference(double damping, double v) {
  const auto bi = testing::sphere(15e-6, 2500), bj = testing::sphere(12e-6, 2500);
  const double r_eff = bi.radius * bj.radius / (bi.radius + bj.radius);
  const double m_eff = bi.mass * bj.mass / (bi.mass + bj.mass);
  const double K = 4.0 / 3.0 * kE * std::sqrt(r_eff);
  const double gamma_n = damping * std::sqrt(4.0 / 3.0 * kE * m_eff);
  const auto acc = [&](double x, double u) {
    const double s = std::sqrt(std::max(x, 0.0));
    return -(K * x * s + gamma_n * s * u) / m_eff;
  };
  const double xi_max = std::pow(5 * m_eff * v * v / (4 * K), 0.4);
  const double dt = 2.94 * xi_max / v / 100000;
  double x = 0, u = v;
  for (int s = 0; s < 10000000; ++s) {
    const double k1x = u, k1u = acc(x, u);
    const double k2x = u + 0.5 * dt * k1u, k2u = acc(x + 0.5 * dt * k1x, u + 0.5 * dt * k1u);
    const double k3x = u + 0.5 * dt * k2u, k3u = acc(x + 0.5 * dt * k2x, u + 0.5 * dt * k2u);
    const double k4x = u + dt * k3u, k4u = acc(x + dt * k3x, u + dt * k3u);
    const double x_next = x + dt / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
    const double u_next = u + dt / 6 * (k1u + 2 * k2u + 2 * k3u + k4u);
    if (x_next <= 0 && s > 0) return -u_next / v;  // separated; no force acts at xi <= 0
    x = x_next;
    u = u_next;
  }
  return NAN;
}

TEST(HertzAdhesive, RestitutionFallsMonotonicallyWithDampingAndMatchesAFineStepReference) {
  const double v = 0.05;
  std::vector<double> e;
  for (const double damping : {0.0, 0.05, 0.1, 0.2, 0.5, 1.0}) {
    e.push_back(head_on(damping, v, 2000).restitution);
    EXPECT_NEAR(e.back(), restitution_reference(damping, v), 1e-4) << "damping " << damping;  // measured <= 1.4e-5
  }
  EXPECT_NEAR(e.front(), 1, 1e-4);
  for (std::size_t k = 1; k < e.size(); ++k) EXPECT_LT(e[k], e[k - 1]) << "damping step " << k;
  EXPECT_LT(e.back(), 0.9);  // damping 1 dissipates visibly
}

// Pull-off: a bead bonded to a heavy partner is pulled by a slowly ramped force; the contact
// opens when the pull reaches F_adh r_eff/<r_eff> (the constant adhesion, theta(xi) cut).
TEST(HertzAdhesive, PullOffForceEqualsTheScaledAdhesion) {
  const double f_adh = 5e-8;
  for (const double radius : {15e-6, 7.5e-6}) {
    TwoBody<HertzAdhesive> tb;
    tb.model = {HertzAdhesive({.e_el = kE, .damping = 1, .f_adh = f_adh}, kScales), Friction(frictionless())};
    tb.i = testing::sphere(radius, 2500);
    tb.j = testing::sphere(radius, 2500 * 1e9);  // practically immovable
    const double r_eff = radius / 2;
    const double pull_off = f_adh * r_eff / kScales.mean_r_eff;
    // Start at the equilibrium overlap under the adhesion alone.
    const double xi_eq = std::pow(pull_off / (4.0 / 3.0 * kE * std::sqrt(r_eff)), 2.0 / 3.0);
    tb.i.x = {2 * radius - xi_eq, 0, 0};
    const double m_eff = tb.i.mass * tb.j.mass / (tb.i.mass + tb.j.mass);
    tb.dt = tb.model.normal.collision_time(r_eff, m_eff, 1e-3) / 500;
    tb.evaluate();
    const double ramp_steps = 1e5;  // a slow ramp: many contact periods to reach the pull-off
    double f_at_opening = -1;
    for (int s = 0; s < 1.5e5; ++s) {
      tb.external_i = {1.5 * pull_off * s / ramp_steps, 0, 0};
      tb.step();
      if (!tb.history.is_touching) {
        f_at_opening = tb.external_i.x();
        break;
      }
    }
    EXPECT_NEAR(f_at_opening, pull_off, 0.01 * pull_off) << "radius " << radius;
  }
}

}  // namespace
}  // namespace vmst::dem::contact
