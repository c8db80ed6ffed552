// Sliding, rolling and twisting friction (friction.h) on prescribed kinematics: stick below the
// Coulomb threshold, slide at it above, threshold |F_n + F_adh| through interact(), the spring
// kept in the tangent plane under a rotating normal, and no spring energy from nothing.
#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Geometry>

#include "vmst/dem/contact/registry.h"

namespace vmst::dem::contact {
namespace {

constexpr double kK = 100;       // [N/m]
constexpr double kMEff = 1e-3;   // [kg]
constexpr double kREff = 1e-3;   // [m]
constexpr double kDt = 1e-6;     // [s]

FrictionParams params(double gamma_ratio) {
  return {.k_t = kK, .gamma_t_ratio = gamma_ratio, .mu = 0.5, .k_r = 2 * kK, .gamma_r_ratio = gamma_ratio,
          .mu_r = 0.1, .mu_r_load = 0, .k_o = 3 * kK, .gamma_o_ratio = gamma_ratio, .mu_o = 0.4};
}

PairKinematics kinematics() {
  PairKinematics k;
  k.n = {0, 0, 1};
  k.xi = 1e-6;
  k.r_eff = kREff;
  k.m_eff = kMEff;
  k.lever_i = k.lever_j = 2e-3;
  k.v_t.setZero();
  k.v_roll.setZero();
  k.dt = kDt;
  return k;
}

ContactForce apply(const Friction& f, const PairKinematics& k, double threshold, History& h) {
  ContactForce out;
  f.apply(k, threshold, std::sqrt(k.m_eff), h, out);
  return out;
}

TEST(Friction, SticksBelowTheThresholdAsASpringDashpot) {
  const double gamma_ratio = 0.3;
  const Friction f(params(gamma_ratio));
  PairKinematics k = kinematics();
  k.v_t = {1e-3, 2e-3, 0};
  k.v_roll = {0, -1e-3, 0};
  k.v_twist = 5e-4;
  History h;
  ContactForce c;
  const int n = 50;
  for (int s = 0; s < n; ++s) c = apply(f, k, 1e6, h);
  const double g = gamma_ratio * std::sqrt(kK * kMEff);
  const Eigen::Vector3d f_t = -kK * (n * kDt) * k.v_t - g * k.v_t;
  EXPECT_LE((c.force - f_t).norm(), 1e-12 * f_t.norm());
  EXPECT_LE((h.tangential_spring - n * kDt * k.v_t).norm(), 1e-15);
  // Rolling and twisting: torques r_eff n x f_r and r_eff f_o n, opposite on j.
  const Eigen::Vector3d f_r = -2 * kK * (n * kDt) * k.v_roll - gamma_ratio * std::sqrt(2 * kK * kMEff) * k.v_roll;
  const double f_o = -3 * kK * (n * kDt) * k.v_twist - gamma_ratio * std::sqrt(3 * kK * kMEff) * k.v_twist;
  const Eigen::Vector3d pure = kREff * (k.n.cross(f_r) + f_o * k.n);
  const Eigen::Vector3d tangential = -k.lever_i * k.n.cross(f_t);
  EXPECT_LE((c.torque_i - (tangential + pure)).norm(), 1e-12 * c.torque_i.norm());
  EXPECT_LE((c.torque_j - (tangential - pure)).norm(), 1e-12 * c.torque_j.norm());
}

TEST(Friction, SlidesAtMuTimesTheThresholdAgainstTheMotion) {
  const Friction f(params(0.3));
  PairKinematics k = kinematics();
  k.v_t = {0.3, -0.4, 0};
  const double threshold = 1e-3;  // [N]
  History h;
  ContactForce c;
  for (int s = 0; s < 1000; ++s) c = apply(f, k, threshold, h);
  EXPECT_NEAR(c.force.norm(), 0.5 * threshold, 1e-12 * threshold);
  EXPECT_NEAR(c.force.normalized().dot(-k.v_t.normalized()), 1, 1e-9);
  // The spring holds exactly the Coulomb force, not more.
  EXPECT_NEAR(kK * h.tangential_spring.norm(), 0.5 * threshold, 1e-12 * threshold);
}

// At the onset of a fast slide the dashpot alone exceeds the threshold: the force sits on the
// threshold but the spring only holds what it was stretched by (no energy from nothing).
TEST(Friction, FastSlideOnsetDoesNotLoadTheSpring) {
  const Friction f(params(2));
  PairKinematics k = kinematics();
  k.v_t = {1, 0, 0};
  const double threshold = 1e-3;
  History h;
  const ContactForce c = apply(f, k, threshold, h);
  EXPECT_NEAR(c.force.norm(), 0.5 * threshold, 1e-12 * threshold);
  EXPECT_NEAR(h.tangential_spring.x(), kDt * 1, 1e-18);  // v dt, as if in stick
}

// The threshold is mu |F_n + F_adh|: with adhesion, the tangential force a Hertz contact
// carries at slide is mu times the elastic Hertz force, not mu |F_n|.
TEST(Friction, ThresholdIsMuTimesFnPlusFadhInInteract) {
  const double f_adh = 1e-6, e_el = 1e7;
  const PackingScales scales{.mean_diameter = 4 * kREff, .mean_r_eff = kREff};
  const PairModel<HertzAdhesive> m{HertzAdhesive({.e_el = e_el, .damping = 0, .f_adh = f_adh}, scales),
                                   Friction(params(0))};
  PairKinematics k = kinematics();
  k.xi = 1e-9;  // small overlap: F_n is tensile
  k.v_t = {1, 0, 0};
  History h;
  const ContactForce c = interact(m, k, h);
  const double hertz = 4.0 / 3.0 * e_el * std::sqrt(kREff) * std::pow(k.xi, 1.5);
  ASSERT_LT(c.f_n, 0);
  EXPECT_NEAR(c.f_n, hertz - f_adh, 1e-12 * f_adh);
  const Eigen::Vector3d f_t = c.force - c.f_n * k.n;
  EXPECT_NEAR(f_t.norm(), 0.5 * hertz, 1e-9 * hertz);
}

// A pair turning rigidly: n rotates, the relative tangential velocity is zero. The spring must
// stay in the tangent plane with its length; for a spring along the direction n turns to, or
// along the rotation axis, it must turn exactly with the pair.
TEST(Friction, SpringStaysInTheTangentPlaneUnderARotatingNormal) {
  const Friction f(params(0));
  const Eigen::Vector3d axis = Eigen::Vector3d::UnitY();  // n = z turns towards x
  const double step = M_PI / 180;
  for (const Eigen::Vector3d& s0 : {Eigen::Vector3d(1e-5, 0, 0), Eigen::Vector3d(0, 1e-5, 0),
                                   Eigen::Vector3d(1e-5, 2e-5, 0)}) {
    History h;
    h.tangential_spring = s0;
    h.rolling_spring = s0;
    PairKinematics k = kinematics();
    for (int s = 1; s <= 90; ++s) {
      k.n = Eigen::AngleAxisd(s * step, axis) * Eigen::Vector3d::UnitZ();
      apply(f, k, 1e6, h);
      EXPECT_NEAR(h.tangential_spring.dot(k.n), 0, 1e-18);
      EXPECT_NEAR(h.tangential_spring.norm(), s0.norm(), 1e-13 * s0.norm());  // a bare projection loses 1.5e-4 per step
      EXPECT_NEAR(h.rolling_spring.norm(), s0.norm(), 1e-13 * s0.norm());
    }
    if (s0.y() == 0 || s0.x() == 0) {
      const Eigen::Vector3d turned = Eigen::AngleAxisd(90 * step, axis) * s0;
      EXPECT_LE((h.tangential_spring - turned).norm(), 1e-12 * s0.norm());
    }
  }
}

TEST(Friction, RollingTorqueIsCappedAtTheRollingArm) {
  const double threshold = 1e-3;
  PairKinematics k = kinematics();
  k.v_roll = {0.5, 0, 0};
  // Constant arm mu_r r_eff.
  {
    History h;
    ContactForce c;
    for (int s = 0; s < 100; ++s) c = apply(Friction(params(0.5)), k, threshold, h);
    EXPECT_NEAR(c.torque_i.norm(), 0.1 * kREff * threshold, 1e-12 * kREff * threshold);
    EXPECT_LE((c.torque_i + c.torque_j).norm(), 1e-15 * c.torque_i.norm());
    // Opposes the rolling: torque along n x f_r with f_r against v_roll.
    EXPECT_NEAR(c.torque_i.normalized().dot(-k.n.cross(k.v_roll).normalized()), 1, 1e-9);
  }
  // Load-dependent arm sqrt(2 r_eff xi) (the glass-bead choice).
  {
    FrictionParams p = params(0.5);
    p.mu_r = 0;
    p.mu_r_load = 1;
    History h;
    ContactForce c;
    for (int s = 0; s < 100; ++s) c = apply(Friction(p), k, threshold, h);
    EXPECT_NEAR(c.torque_i.norm(), std::sqrt(2 * kREff * k.xi) * threshold, 1e-12 * kREff * threshold);
  }
}

TEST(Friction, TwistingTorqueIsCappedAtMuOTimesREff) {
  const double threshold = 1e-3;
  PairKinematics k = kinematics();
  k.v_twist = -0.5;
  History h;
  ContactForce c;
  for (int s = 0; s < 100; ++s) c = apply(Friction(params(0.5)), k, threshold, h);
  EXPECT_NEAR(c.torque_i.dot(k.n), 0.4 * kREff * threshold, 1e-12 * kREff * threshold);  // against v_twist < 0
  EXPECT_NEAR(c.torque_i.cross(k.n).norm(), 0, 1e-18);
  EXPECT_LE((c.torque_i + c.torque_j).norm(), 1e-15 * c.torque_i.norm());
  EXPECT_NEAR(3 * kK * std::abs(h.twisting_spring), 0.4 * threshold, 1e-12 * threshold);
}

// Stick-slip reversal: after sliding one way the force reverses smoothly when the motion does,
// and a closed back-and-forth cycle dissipates (work done on the contact > 0).
TEST(Friction, BackAndForthCycleDissipates) {
  const Friction f(params(0.3));
  PairKinematics k = kinematics();
  const double threshold = 1e-3;
  History h;
  double work = 0;  // work done on the contact by the driving: -f . v dt
  for (int s = 0; s < 4000; ++s) {
    k.v_t = {(s % 2000 < 1000 ? 1.0 : -1.0) * 5, 0, 0};
    const ContactForce c = apply(f, k, threshold, h);
    work += -c.force.dot(k.v_t) * kDt;
  }
  EXPECT_GT(work, 0);
  // Sliding distance per half cycle is 5 mm, minus the spring travel 2 mu F/k: the dissipated
  // work is mu F times the slid distance, up to the dashpot's share in the stick phases.
  const double slid = 4 * (1000 * 5 * kDt) - 4 * 2 * 0.5 * threshold / kK;
  EXPECT_NEAR(work, 0.5 * threshold * slid, 0.02 * 0.5 * threshold * slid);
}

// The presets give the DESIGN.md choices: the rolling arm sqrt(2 r_eff xi) and twisting arm
// r_eff mu for glass beads, the arm 0.1 r_eff of table 1.
TEST(Friction, PresetsGiveTheDesignArms) {
  const FrictionParams glass = glass_bead_friction(14.8e9, 30e-6, 0.4);
  EXPECT_TRUE(glass.validate().empty());
  EXPECT_DOUBLE_EQ(glass.k_t, 2.0 / 7.0 * 4.0 / 3.0 * 14.8e9 * 15e-6);
  EXPECT_DOUBLE_EQ(FrictionParams{}.k_t, glass.k_t);  // the defaults are the glass beads at x50 = 30 um
  const double threshold = 1e-3;
  PairKinematics k = kinematics();
  k.v_roll = {1, 0, 0};
  History h;
  ContactForce c = apply(Friction(glass), k, threshold, h);
  EXPECT_NEAR(c.torque_i.norm(), std::sqrt(2 * kREff * k.xi) * threshold, 1e-12 * kREff * threshold);
  k.v_roll.setZero();
  k.v_twist = 1;
  h = History{};
  c = apply(Friction(glass), k, threshold, h);
  EXPECT_NEAR(std::abs(c.torque_i.dot(k.n)), kREff * 0.4 * threshold, 1e-12 * kREff * threshold);

  const FrictionParams table1 = caking_2d_friction(1e5);
  EXPECT_TRUE(table1.validate().empty());
  EXPECT_DOUBLE_EQ(table1.k_t, 5e4);
  k.v_twist = 0;
  k.v_roll = {1, 0, 0};
  h = History{};
  c = apply(Friction(table1), k, threshold, h);
  EXPECT_NEAR(c.torque_i.norm(), 0.1 * kREff * threshold, 1e-12 * kREff * threshold);
}

}  // namespace
}  // namespace vmst::dem::contact
