// One conformance suite run over every contact law (STYLE.md): zero force apart, Newton's third
// law with swapped roles, history symmetric in i and j, normal stiffness equal to a finite
// difference of the force, and no energy gained over a closed load-unload cycle.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "contact_testing.h"
#include "vmst/dem/contact/registry.h"

namespace vmst::dem::contact {
namespace {

using testing::Body;
using testing::TwoBody;

// Each case: a pair of unequal spheres, an impact speed, and the law with damping, adhesion and
// friction switched on; `conservative` is the same law with every dissipative part off
// (frictionless: a friction spring still loaded when the contact opens is lost energy).
struct HertzCase {
  using Law = HertzAdhesive;
  static constexpr bool kIsElastic = true;
  static constexpr double kSpeed = 0.05;  // [m/s]
  static Body body_i() { return testing::sphere(15e-6, 2500); }
  static Body body_j() { return testing::sphere(12e-6, 2500); }
  static PackingScales scales() { return {.mean_diameter = 30e-6, .mean_r_eff = 7.5e-6}; }
  static FrictionParams friction() {
    const double k_t = 2.0 / 7.0 * 4.0 / 3.0 * 1e7 * 15e-6;
    return {.k_t = k_t, .gamma_t_ratio = 2, .mu = 0.5, .k_r = k_t, .gamma_r_ratio = 2, .mu_r = 0,
            .mu_r_load = 1, .k_o = k_t, .gamma_o_ratio = 2, .mu_o = 0.5};
  }
  static PairModel<Law> model() {
    return {Law({.e_el = 1e7, .damping = 0.5, .f_adh = 5e-8}, scales()), Friction(friction())};
  }
  static PairModel<Law> conservative() {
    FrictionParams f = friction();
    f.gamma_t_ratio = f.gamma_r_ratio = f.gamma_o_ratio = 0;
    f.mu = f.mu_r = f.mu_r_load = f.mu_o = 0;
    return {Law({.e_el = 1e7, .damping = 0, .f_adh = 0}, scales()), Friction(f)};
  }
};

struct LinearCase {
  using Law = LinearAging;
  static constexpr bool kIsElastic = true;
  static constexpr double kSpeed = 1;  // natural units of chapter table 1
  static Body body_i() { return testing::sphere(0.5, 1); }
  static Body body_j() { return testing::sphere(0.4, 1); }
  static PackingScales scales() { return {.mean_diameter = 1, .mean_r_eff = 0.25}; }
  static FrictionParams friction() {
    return {.k_t = 5e4, .gamma_t_ratio = 2, .mu = 0.5, .k_r = 5e4, .gamma_r_ratio = 2, .mu_r = 0.1,
            .mu_r_load = 0, .k_o = 5e4, .gamma_o_ratio = 2, .mu_o = 0.5};
  }
  static PairModel<Law> model() {
    return {Law({.k_n = 1e5, .damping = 0.5, .f_adh_max = 10, .t_c = 1e-3}, scales()), Friction(friction())};
  }
  static PairModel<Law> conservative() {
    FrictionParams f = friction();
    f.gamma_t_ratio = f.gamma_r_ratio = f.gamma_o_ratio = 0;
    f.mu = f.mu_r = f.mu_r_load = f.mu_o = 0;
    return {Law({.k_n = 1e5, .damping = 0, .f_adh_max = 0, .t_c = 0}, scales()), Friction(f)};
  }
};

struct ElastoplasticCase {
  using Law = ElastoplasticCement;
  static constexpr bool kIsElastic = false;  // plastic loading always dissipates
  static constexpr double kSpeed = 1;        // [m/s]
  static Body body_i() { return testing::sphere(10e-6, 1990); }
  static Body body_j() { return testing::sphere(7e-6, 1990); }
  static PackingScales scales() { return {.mean_diameter = 20e-6, .mean_r_eff = 5e-6}; }
  static FrictionParams friction() {
    return {.k_t = 3e3, .gamma_t_ratio = 2, .mu = 0.5, .k_r = 3e3, .gamma_r_ratio = 2, .mu_r = 0.2,
            .mu_r_load = 0, .k_o = 3e3, .gamma_o_ratio = 2, .mu_o = 0.5};
  }
  static ElastoplasticCementParams normal() {
    ElastoplasticCementParams p;
    p.t_c = 2e-8;  // comparable to the collision, so that cementation sets in during it
    return p;
  }
  static PairModel<Law> model() { return {Law(normal(), scales()), Friction(friction())}; }
  static PairModel<Law> conservative() { return model(); }
};

template <class Case>
class ContactConformance : public ::testing::Test {
 protected:
  using Law = typename Case::Law;

  // A pair approaching head-on plus sideways, with spins, so that the contact slides, rolls and
  // twists while it lasts.
  static TwoBody<Law> oblique_collision(const PairModel<Law>& model) {
    TwoBody<Law> tb;
    tb.model = model;
    tb.i = Case::body_i();
    tb.j = Case::body_j();
    const double v = Case::kSpeed;
    const double gap = 1e-3 * tb.j.radius;
    tb.i.x = {tb.i.radius + tb.j.radius + gap, 0.1 * tb.j.radius, 0};
    tb.i.v = {-v, 0.3 * v, 0.1 * v};
    tb.i.w = {2 * v / tb.i.radius, -1 * v / tb.i.radius, 3 * v / tb.i.radius};
    tb.j.w = {-1 * v / tb.j.radius, 0.5 * v / tb.j.radius, 0};
    const PairKinematics k = testing::kinematics(tb.i, tb.j, 0);
    tb.dt = collision_time(model, k.r_eff, k.m_eff, v) / 2000;
    return tb;
  }

  // Prescribed quasi-static normal motion of a head-on pair: overlap xi, at rest.
  static PairKinematics at_overlap(double xi, double dt) {
    const Body bi = Case::body_i(), bj = Case::body_j();
    PairKinematics k;
    k.n = {0, 0, 1};
    k.xi = xi;
    k.r_eff = bi.radius * bj.radius / (bi.radius + bj.radius);
    k.m_eff = bi.mass * bj.mass / (bi.mass + bj.mass);
    k.lever_i = bi.radius - 0.5 * xi;
    k.lever_j = bj.radius - 0.5 * xi;
    k.v_t.setZero();
    k.v_roll.setZero();
    k.dt = dt;
    return k;
  }

  // A typical overlap: the maximum overlap of the head-on collision at the case's speed.
  static double typical_overlap() {
    TwoBody<Law> tb = oblique_collision(Case::model());
    tb.i.v = {-Case::kSpeed, 0, 0};
    tb.i.x.y() = 0;
    tb.i.w.setZero();
    tb.j.w.setZero();
    double xi_max = 0;
    for (int s = 0; s < 20000; ++s) {
      tb.step();
      xi_max = std::max(xi_max, testing::kinematics(tb.i, tb.j, tb.dt).xi);
    }
    return xi_max;
  }
};

using Cases = ::testing::Types<HertzCase, LinearCase, ElastoplasticCase>;
TYPED_TEST_SUITE(ContactConformance, Cases);

TYPED_TEST(ContactConformance, NoForceApartAndForAFreshRecord) {
  const auto model = TypeParam::model();
  for (const double xi : {-1e-3 * this->typical_overlap(), 0.0}) {
    History h;
    PairKinematics k = this->at_overlap(xi, 1e-9);
    k.v_t = {1, 2, 0};
    k.v_roll = {0, 1, 0};
    k.v_twist = 1;
    k.xi_dot = -1;
    const ContactForce c = interact(model, k, h);
    EXPECT_FALSE(c.is_closed) << "xi = " << xi;
    EXPECT_EQ(c.force, Eigen::Vector3d::Zero());
    EXPECT_EQ(c.torque_i, Eigen::Vector3d::Zero());
    EXPECT_EQ(c.torque_j, Eigen::Vector3d::Zero());
    EXPECT_FALSE(h.is_touching);
    EXPECT_EQ(h.tangential_spring, Eigen::Vector3d::Zero());
    EXPECT_EQ(elastic_energy(model, k, h), 0);
  }
}

// Both orders of the pair are evaluated side by side through a whole oblique collision: the
// force on j seen as "i" must be the opposite force, the torques must swap, and the two
// histories must stay mirror images (swapped()) of each other.
TYPED_TEST(ContactConformance, NewtonsThirdLawAndHistorySymmetricInIAndJ) {
  auto tb = this->oblique_collision(TypeParam::model());
  History h_ji;
  int touching_steps = 0;
  for (int s = 0; s < 20000; ++s) {
    tb.kick();
    tb.i.x += tb.dt * tb.i.v;
    tb.j.x += tb.dt * tb.j.v;
    const PairKinematics k_ij = testing::kinematics(tb.i, tb.j, tb.dt);
    const PairKinematics k_ji = testing::kinematics(tb.j, tb.i, tb.dt);
    ContactForce c_ij, c_ji;
    if (k_ij.xi > 0 || tb.history.is_touching) {
      c_ij = interact(tb.model, k_ij, tb.history);
      c_ji = interact(tb.model, k_ji, h_ji);
      ++touching_steps;
    }
    const double f = c_ij.force.norm() + 1e-300;
    const double t = c_ij.torque_i.norm() + c_ij.torque_j.norm() + 1e-300;
    ASSERT_EQ(c_ij.is_closed, c_ji.is_closed) << "step " << s;
    ASSERT_LE((c_ij.force + c_ji.force).norm(), 1e-9 * f) << "step " << s;
    ASSERT_LE((c_ij.torque_i - c_ji.torque_j).norm(), 1e-9 * t) << "step " << s;
    ASSERT_LE((c_ij.torque_j - c_ji.torque_i).norm(), 1e-9 * t) << "step " << s;
    const History mirror = swapped(tb.history);
    const double s_scale = tb.history.tangential_spring.norm() + tb.history.rolling_spring.norm() + 1e-300;
    ASSERT_LE((mirror.tangential_spring - h_ji.tangential_spring).norm(), 1e-9 * s_scale) << "step " << s;
    ASSERT_LE((mirror.rolling_spring - h_ji.rolling_spring).norm(), 1e-9 * s_scale) << "step " << s;
    ASSERT_NEAR(mirror.twisting_spring, h_ji.twisting_spring, 1e-9 * (std::abs(mirror.twisting_spring) + 1e-300));
    ASSERT_EQ(mirror.age, h_ji.age);
    ASSERT_EQ(mirror.xi_max, h_ji.xi_max);
    ASSERT_EQ(mirror.xi_plastic, h_ji.xi_plastic);
    ASSERT_EQ(mirror.is_touching, h_ji.is_touching);
    tb.last = c_ij;
    tb.kick();
  }
  EXPECT_GT(touching_steps, 100);
}

// dF_n/dxi from normal_stiffness() against central differences of the force on the unloading
// branch (after loading to x0 and unloading to 0.8 x0) and a forward difference on the loading
// branch, at rest and with the age frozen (dt = 0 in the probes).
TYPED_TEST(ContactConformance, NormalStiffnessIsTheDerivativeOfTheForce) {
  const auto model = TypeParam::model();
  const double x0 = this->typical_overlap();
  History h;
  for (int s = 1; s <= 100; ++s) interact(model, this->at_overlap(x0 * s / 100, 1e-12), h);
  const History loaded = h;
  for (int s = 99; s >= 80; --s) interact(model, this->at_overlap(x0 * s / 100, 1e-12), h);

  const auto force_at = [&](double xi, History copy) {
    return interact(model, this->at_overlap(xi, 0), copy).f_n;
  };
  const double x1 = 0.8 * x0, d = 1e-5 * x0;
  const double k_unload = model.normal.normal_stiffness(this->at_overlap(x1, 0), h);
  EXPECT_GT(k_unload, 0);
  EXPECT_NEAR((force_at(x1 + d, h) - force_at(x1 - d, h)) / (2 * d), k_unload, 1e-6 * k_unload);

  const double k_load = model.normal.normal_stiffness(this->at_overlap(x0, 0), loaded);
  EXPECT_GT(k_load, 0);
  EXPECT_NEAR((force_at(x0 + d, loaded) - force_at(x0, loaded)) / d, k_load, 1e-4 * k_load);
}

// A full oblique collision with damping, adhesion and friction: the total energy (kinetic plus
// the contact's stored energy) never rises above its initial value. With every dissipative
// part off, an elastic law keeps it constant.
TYPED_TEST(ContactConformance, NoEnergyGainedOverALoadUnloadCycle) {
  auto tb = this->oblique_collision(TypeParam::model());
  const double e0 = tb.energy();
  double e_max = e0;
  for (int s = 0; s < 20000; ++s) {
    tb.step();
    e_max = std::max(e_max, tb.energy());
  }
  EXPECT_LE(e_max, e0 * (1 + 1e-5));
  EXPECT_LT(tb.energy(), e0 * (1 - 1e-3)) << "the dissipative law dissipated nothing";

  if constexpr (TypeParam::kIsElastic) {
    auto el = this->oblique_collision(TypeParam::conservative());
    const double e_start = el.energy();
    double deviation = 0;
    for (int s = 0; s < 20000; ++s) {
      el.step();
      deviation = std::max(deviation, std::abs(el.energy() - e_start));
    }
    EXPECT_LE(deviation, 1e-4 * e_start);
  }
}

}  // namespace
}  // namespace vmst::dem::contact
