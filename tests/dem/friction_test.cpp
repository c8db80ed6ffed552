// Friction through the full step: a sphere on a plane wall (the wall limit of the laws).
// Large sphere (r = 1 mm) and soft modulus so that a few thousand steps cover the motion.
#include <gtest/gtest.h>

#include <cmath>

#include "dem_test_support.h"

namespace vmst::dem {
namespace {

constexpr double kRadius = 1e-3, kDensity = 2500, kModulus = 1e7, kG = 9.81, kDt = 2e-5;

contact::FrictionParams friction(double mu, double mu_r, double mu_o) {
  contact::FrictionParams f;
  f.k_t = f.k_r = f.k_o = 100;  // ~ 2/7 of the normal stiffness at rest
  f.gamma_t_ratio = f.gamma_r_ratio = f.gamma_o_ratio = 2;
  f.mu = mu, f.mu_r = mu_r, f.mu_r_load = 0, f.mu_o = mu_o;
  return f;
}

struct Sphere {
  Model model;
  State state;
};

Sphere sphere_on_floor(const contact::FrictionParams& f, const Eigen::Vector3d& gravity) {
  Sphere s;
  s.model = testing::floor_model(testing::hertz_laws(kModulus, 1.0, f), 0.05, kDt, gravity, s.state.walls);
  s.model.neighbor.skin = 0.1 * kRadius;
  // Resting at its static overlap under the normal load.
  const double m = kDensity * 4.0 / 3.0 * M_PI * std::pow(kRadius, 3);
  const double xi = std::pow(m * -gravity.z() / (4.0 / 3.0 * kModulus * std::sqrt(kRadius)), 2.0 / 3.0);
  s.state.particles.add_sphere(0, Eigen::Vector3d(0, 0, kRadius - xi), kRadius, kDensity);
  return s;
}

// Runs for `seconds` and returns the state then.
void advance(Sphere& s, Workspace& ws, double seconds) {
  const auto steps = static_cast<std::int64_t>(std::llround(seconds / kDt));
  const RunReport r = run(s.model, s.state, ws, steps);
  ASSERT_FALSE(r.failure.has_failed()) << r.failure.message();
}

// A sphere that cannot roll (rolling threshold above tan(theta)) behaves as a block.
TEST(Friction, InclineSticksBelowAndSlidesAboveAtanMu) {
  const double mu = 0.5;
  for (double degrees : {20.0, 25.0, 28.0, 35.0}) {
    const double theta = degrees * M_PI / 180;
    Sphere s = sphere_on_floor(friction(mu, 2.0, 0.5), kG * Eigen::Vector3d(std::sin(theta), 0, -std::cos(theta)));
    Workspace ws(s.model, s.state);
    refresh(s.model, s.state, ws);
    advance(s, ws, 0.02);
    const double v1 = s.state.particles.vx[0], x1 = s.state.particles.x[0];
    advance(s, ws, 0.03);
    const double v2 = s.state.particles.vx[0], x2 = s.state.particles.x[0];
    if (std::tan(theta) < mu) {
      // At rest after the first transient; displaced only by the tangential and rolling
      // springs, each stretched by about m g sin(theta) / k.
      const double m = s.state.particles.mass[0], stretch = m * kG * std::sin(theta) / 100;
      EXPECT_LT(std::abs(x2 - x1), 1e-3 * stretch) << degrees << " deg: sticks";
      EXPECT_LT(std::abs(x2), 4 * stretch) << degrees << " deg";
    } else {
      const double expected = kG * (std::sin(theta) - mu * std::cos(theta));
      EXPECT_NEAR((v2 - v1) / 0.03 / expected, 1, 0.01) << degrees << " deg: slides";
    }
  }
}

TEST(Friction, SlidingSphereRollsOnAtFiveSeventhsOfItsSpeed) {
  Sphere s = sphere_on_floor(friction(0.3, 0, 0), Eigen::Vector3d(0, 0, -kG));
  const double v0 = 0.1;
  s.state.particles.vx[0] = v0;
  Workspace ws(s.model, s.state);
  refresh(s.model, s.state, ws);
  advance(s, ws, 0.03);  // sliding ends after 2/7 v0 / (mu g) = 9.7 ms
  const ParticleState& p = s.state.particles;
  EXPECT_NEAR(p.vx[0] / v0, 5.0 / 7.0, 0.005);
  EXPECT_NEAR(p.wy[0] * kRadius / p.vx[0], 1, 0.005) << "rolling without slipping";
}

TEST(Friction, RollingResistanceDeceleratesAtFiveSeventhsMuRG) {
  const double mu_r = 0.1, v0 = 0.1;
  Sphere s = sphere_on_floor(friction(0.5, mu_r, 0), Eigen::Vector3d(0, 0, -kG));
  s.state.particles.vx[0] = v0;
  s.state.particles.wy[0] = v0 / kRadius;
  Workspace ws(s.model, s.state);
  refresh(s.model, s.state, ws);
  advance(s, ws, 0.02);
  const double v1 = s.state.particles.vx[0];
  advance(s, ws, 0.06);
  const double v2 = s.state.particles.vx[0];
  // (m + I/r^2) a = -mu_r r m g / r  =>  a = 5/7 mu_r g; the sphere stops after v0 / a = 143 ms.
  EXPECT_NEAR((v1 - v2) / 0.06 / (5.0 / 7.0 * mu_r * kG), 1, 0.02);
  advance(s, ws, 0.1);
  EXPECT_LT(std::abs(s.state.particles.vx[0]), 1e-4 * v0) << "stopped and held by the rolling spring";
}

TEST(Friction, TwistingResistanceStopsASpinningSphere) {
  const double mu_o = 0.5, w0 = 100;
  Sphere s = sphere_on_floor(friction(0.5, 0, mu_o), Eigen::Vector3d(0, 0, -kG));
  s.state.particles.wz[0] = w0;
  Workspace ws(s.model, s.state);
  refresh(s.model, s.state, ws);
  advance(s, ws, 0.002);
  const double w1 = s.state.particles.wz[0];
  advance(s, ws, 0.004);
  const double w2 = s.state.particles.wz[0];
  // I dw/dt = -mu_o r m g with I = 2/5 m r^2: dw/dt = -5/2 mu_o g / r; stops after 8.2 ms.
  EXPECT_NEAR((w1 - w2) / 0.004 / (2.5 * mu_o * kG / kRadius), 1, 0.02);
  advance(s, ws, 0.01);
  EXPECT_LT(std::abs(s.state.particles.wz[0]), 1e-3 * w0);
}

}  // namespace
}  // namespace vmst::dem
