// Head-on Hertz impact of two spheres through the full step (neighbour list, pair loop,
// velocity Verlet), against the closed-form solution and an independent ODE integration.
#include <gtest/gtest.h>

#include <cmath>

#include "dem_test_support.h"

namespace vmst::dem {
namespace {

constexpr double kRadius = 15e-6, kDensity = 2500, kModulus = 1e7;

struct Impact {
  double duration = 0, max_overlap = 0, restitution = 0;
};

double sphere_mass() { return kDensity * 4.0 / 3.0 * M_PI * std::pow(kRadius, 3); }

// Closed form for the undamped collision: xi_max from the energy balance, the duration
// T = 2 xi_max / v * int_0^1 du / sqrt(1 - u^(5/2)) (integral by Simpson's rule here).
Impact hertz_closed_form(double v) {
  const double m_eff = sphere_mass() / 2, r_eff = kRadius / 2;
  Impact a;
  a.max_overlap = std::pow(15 * m_eff * v * v / (16 * kModulus * std::sqrt(r_eff)), 0.4);
  // u = 1 - s^2 removes the end-point singularity.
  auto f = [](double s) {
    if (s == 0) return 2 / std::sqrt(2.5);
    return 2 * s / std::sqrt(1 - std::pow(1 - s * s, 2.5));
  };
  const int n = 20000;
  double integral = f(0) + f(1);
  for (int k = 1; k < n; ++k) integral += (k % 2 ? 4 : 2) * f(static_cast<double>(k) / n);
  integral /= 3.0 * n;
  a.duration = 2 * a.max_overlap / v * integral;
  a.restitution = 1;
  return a;
}

// Restitution from an RK4 integration of m_eff xi'' = -(k sqrt(r_eff) xi^1.5 + gamma sqrt(xi) xi').
double restitution_ode(double v, double damping) {
  const double m_eff = sphere_mass() / 2, r_eff = kRadius / 2;
  const double k = 4.0 / 3.0 * kModulus * std::sqrt(r_eff), gamma = damping * std::sqrt(4.0 / 3.0 * kModulus * m_eff);
  auto acc = [&](double xi, double xd) {
    const double s = std::sqrt(std::max(xi, 0.0));
    return -(k * xi * s + gamma * s * xd) / m_eff;
  };
  double xi = 0, xd = v;
  const double h = hertz_closed_form(v).duration / 2e5;
  do {
    const double k1x = xd, k1v = acc(xi, xd);
    const double k2x = xd + 0.5 * h * k1v, k2v = acc(xi + 0.5 * h * k1x, xd + 0.5 * h * k1v);
    const double k3x = xd + 0.5 * h * k2v, k3v = acc(xi + 0.5 * h * k2x, xd + 0.5 * h * k2v);
    const double k4x = xd + h * k3v, k4v = acc(xi + h * k3x, xd + h * k3v);
    xi += h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
    xd += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
  } while (xi > 0);
  return -xd / v;
}

// Two spheres approaching at relative speed v along x, simulated by the engine.
Impact simulate(double v, double damping) {
  const double T = hertz_closed_form(v).duration;
  const Model model = testing::box_model(testing::hertz_laws(kModulus, damping, testing::frictionless()), 200e-6,
                                         false, T / 2000);
  State state;
  state.particles.add_sphere(0, Eigen::Vector3d(100e-6 - kRadius - 1e-6, 100e-6, 100e-6), kRadius, kDensity);
  state.particles.add_sphere(1, Eigen::Vector3d(100e-6 + kRadius + 1e-6, 100e-6, 100e-6), kRadius, kDensity);
  state.particles.vx = {0.5 * v, -0.5 * v};
  Workspace ws(model, state);
  refresh(model, state, ws);
  Impact result;
  double t_start = -1;
  for (int s = 0; s < 100000; ++s) {
    const StepReport r = step(model, state, ws);
    EXPECT_FALSE(r.failure.has_failed()) << r.failure.message();
    const ParticleState& p = state.particles;
    const double overlap = 2 * kRadius - std::abs(p.x[testing::index_of(p, 1)] - p.x[testing::index_of(p, 0)]);
    if (overlap > 0 && t_start < 0) t_start = state.time;
    result.max_overlap = std::max(result.max_overlap, overlap);
    if (t_start >= 0 && overlap <= 0) {
      result.duration = state.time - t_start;
      break;
    }
  }
  const ParticleState& p = state.particles;
  const double v_after = p.vx[testing::index_of(p, 1)] - p.vx[testing::index_of(p, 0)];
  result.restitution = v_after / v;
  return result;
}

TEST(HertzImpact, DurationAndMaxOverlapMatchTheClosedForm) {
  for (double v : {0.02, 0.2}) {
    const Impact expected = hertz_closed_form(v), got = simulate(v, 0);
    EXPECT_NEAR(got.duration / expected.duration, 1, 0.01) << "v = " << v;
    EXPECT_NEAR(got.max_overlap / expected.max_overlap, 1, 0.01) << "v = " << v;
    EXPECT_NEAR(got.restitution, 1, 1e-4) << "no damping, no loss";
  }
}

// With gamma_n sqrt(xi) dxi/dt the damping grows relative to the elastic force as v^(1/5),
// so e falls with the damping and, more slowly, with the impact speed.
TEST(HertzImpact, RestitutionAgainstTheDampingFollowsTheOde) {
  for (double v : {0.02, 0.2}) {
    double previous = 1;
    for (double damping : {0.1, 0.3, 0.6}) {
      const double e_ode = restitution_ode(v, damping), e = simulate(v, damping).restitution;
      EXPECT_NEAR(e, e_ode, 0.002) << "v = " << v << ", damping " << damping;
      EXPECT_LT(e, previous);
      previous = e;
    }
  }
  EXPECT_LT(simulate(0.2, 0.3).restitution, simulate(0.02, 0.3).restitution);
}

}  // namespace
}  // namespace vmst::dem
