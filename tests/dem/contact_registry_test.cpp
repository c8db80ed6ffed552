// The registry: every parameter problem reported by name, mixing rules, explicit pair
// parameters, walls as the non-adhesive Hertz law, and the shortest collision time.
#include <gtest/gtest.h>

#include <algorithm>
#include <stdexcept>
#include <string>

#include "vmst/dem/contact/registry.h"

namespace vmst::dem::contact {
namespace {

bool has(const std::vector<std::string>& problems, const std::string& prefix) {
  return std::any_of(problems.begin(), problems.end(), [&](const std::string& p) { return p.rfind(prefix, 0) == 0; });
}

PairKinematics at(double xi, double xi_dot = 0) {
  PairKinematics k;
  k.n = {1, 0, 0};
  k.xi = xi;
  k.xi_dot = xi_dot;
  k.r_eff = 7.5e-6;
  k.m_eff = 1e-11;
  k.lever_i = k.lever_j = 15e-6;
  k.v_t = {0, 1e-3, 0};
  k.v_roll = {0, 0, 1e-3};
  k.v_twist = 1e-3;
  k.dt = 1e-8;
  return k;
}

template <class Law>
ContactForce once(const PairModel<Law>& m, const PairKinematics& k) {
  History h;
  return interact(m, k, h);
}

TEST(ContactRegistry, DefaultsAreValid) {
  EXPECT_TRUE(HertzAdhesiveParams{}.validate().empty());
  EXPECT_TRUE(LinearAgingParams{}.validate().empty());
  EXPECT_TRUE(ElastoplasticCementParams{}.validate().empty());
  EXPECT_TRUE(FrictionParams{}.validate().empty());
  ContactLawParams<HertzAdhesiveParams> p;
  p.materials.resize(1);
  EXPECT_TRUE(validate(ContactParams{p}).empty());
}

TEST(ContactRegistry, ValidationReportsEveryProblemByField) {
  ContactLawParams<LinearAgingParams> p;
  p.materials.resize(2);
  p.materials[0].normal.k_n = -1;
  p.materials[0].wall.e_el = 1e7;
  p.materials[1].friction.mu = -0.1;
  p.materials[1].normal.t_c = NAN;  // the wall of material 1 has no modulus either
  p.pairs.push_back({.material_i = 0, .material_j = 2, .normal = {}, .friction = {}});
  p.pairs.push_back({.material_i = 1, .material_j = 0, .normal = {}, .friction = {}});
  p.pairs.push_back({.material_i = 0, .material_j = 1, .normal = {}, .friction = {}});
  p.scales.mean_diameter = 0;
  const auto problems = validate(ContactParams{p});
  EXPECT_TRUE(has(problems, "materials[0].normal.k_n: "));
  EXPECT_TRUE(has(problems, "materials[1].friction.mu: "));
  EXPECT_TRUE(has(problems, "materials[1].normal.t_c: "));
  EXPECT_TRUE(has(problems, "materials[1].wall.e_el: "));
  EXPECT_FALSE(has(problems, "materials[0].wall"));
  EXPECT_TRUE(has(problems, "pairs[0].material_j: "));
  EXPECT_TRUE(has(problems, "pairs[2]: the same pair as pairs[1]"));
  EXPECT_TRUE(has(problems, "scales.mean_diameter: "));
  EXPECT_EQ(problems.size(), 7u) << ::testing::PrintToString(problems);

  try {
    make_contact_model(ContactParams{p});
    FAIL() << "invalid parameters accepted";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    for (const auto& problem : problems) EXPECT_NE(what.find(problem), std::string::npos) << problem;
  }
}

TEST(ContactRegistry, MixingRulesAndExplicitPairs) {
  ContactLawParams<HertzAdhesiveParams> p;
  p.materials.resize(3);
  p.materials[0].normal = {.e_el = 1e7, .damping = 0.2, .f_adh = 1e-8};
  p.materials[1].normal = {.e_el = 3e7, .damping = 0.6, .f_adh = 4e-8};
  p.materials[1].friction.mu = 0.3;
  p.materials[2].normal = {.e_el = 5e7, .damping = 0.1, .f_adh = 0};
  p.pairs.push_back({.material_i = 2, .material_j = 0, .normal = {.e_el = 9e7, .damping = 0, .f_adh = 2e-8},
                     .friction = {}});
  const auto model = std::get<PairTable<HertzAdhesive>>(make_contact_model(ContactParams{p}));
  ASSERT_EQ(model.material_count, 3);
  const PairKinematics k = at(1e-8, 1e-3);

  // Like with like: the material's own parameters.
  const PairModel<HertzAdhesive> own{HertzAdhesive(p.materials[1].normal, p.scales), Friction(p.materials[1].friction)};
  EXPECT_EQ(once(model.pair(1, 1), k).force, once(own, k).force);
  // Unlike: harmonic E_el, arithmetic damping and friction, geometric adhesion; symmetric.
  const HertzAdhesiveParams mixed{.e_el = 2 * 1e7 * 3e7 / 4e7, .damping = 0.4, .f_adh = 2e-8};
  FrictionParams friction = p.materials[0].friction;
  friction.mu = 0.4;
  const PairModel<HertzAdhesive> expected{HertzAdhesive(mixed, p.scales), Friction(friction)};
  const ContactForce c01 = once(model.pair(0, 1), k);
  const ContactForce c_expected = once(expected, k);
  EXPECT_LE((c01.force - c_expected.force).norm(), 1e-12 * c_expected.force.norm());
  EXPECT_LE((c01.torque_i - c_expected.torque_i).norm(), 1e-12 * c_expected.torque_i.norm());
  EXPECT_EQ(once(model.pair(1, 0), k).force, c01.force);
  // The explicit pair replaces the rule, in both orders.
  const PairModel<HertzAdhesive> explicit_pair{HertzAdhesive(p.pairs[0].normal, p.scales), Friction(p.pairs[0].friction)};
  EXPECT_EQ(once(model.pair(0, 2), k).force, once(explicit_pair, k).force);
  EXPECT_EQ(once(model.pair(2, 0), k).force, once(explicit_pair, k).force);
}

TEST(ContactRegistry, WallsAreTheViscoelasticHertzLawWithoutAdhesion) {
  // Model 1: the material's own E_el and damping, adhesion dropped.
  ContactLawParams<HertzAdhesiveParams> hertz;
  hertz.materials.resize(1);
  hertz.materials[0].normal = {.e_el = 2e7, .damping = 0.3, .f_adh = 1e-7};
  const auto table = std::get<PairTable<HertzAdhesive>>(make_contact_model(ContactParams{hertz}));
  const PairKinematics k = at(1e-10);  // tiny overlap: the particle law is tensile here
  EXPECT_LT(once(table.pair(0, 0), k).f_n, 0);
  const HertzAdhesive no_adhesion({.e_el = 2e7, .damping = 0.3, .f_adh = 0}, hertz.scales);
  History h;
  const ContactForce wall = interact_wall(table.wall(0), k, h);
  EXPECT_GT(wall.f_n, 0);
  EXPECT_DOUBLE_EQ(wall.f_n, once(PairModel<HertzAdhesive>{no_adhesion, Friction(hertz.materials[0].friction)}, k).f_n);
  // The other laws: the wall modulus given per material.
  ContactLawParams<ElastoplasticCementParams> cement;
  cement.materials.resize(1);
  cement.materials[0].wall = {.e_el = 4e7, .damping = 0.5, .mu = {}};
  const auto table3 = std::get<PairTable<ElastoplasticCement>>(make_contact_model(ContactParams{cement}));
  const HertzAdhesive wall3({.e_el = 4e7, .damping = 0.5, .f_adh = 0}, cement.scales);
  EXPECT_DOUBLE_EQ(once(table3.wall(0), at(1e-8)).f_n,
                   once(PairModel<HertzAdhesive>{wall3, Friction(cement.materials[0].friction)}, at(1e-8)).f_n);
}

TEST(ContactRegistry, AWallMayHaveItsOwnSlidingCoefficient) {
  // A fast slide: the tangential force sits on the Coulomb cap mu |F_n| (no adhesion at walls).
  ContactLawParams<HertzAdhesiveParams> hertz;
  hertz.materials.resize(1);
  hertz.materials[0].normal = {.e_el = 2e7, .damping = 0.3, .f_adh = 0};
  hertz.materials[0].friction.mu = 0.5;
  PairKinematics k = at(1e-8);
  k.v_t = {0, 10, 0};
  const auto sliding = [&](const ContactLawParams<HertzAdhesiveParams>& p) {
    const auto table = std::get<PairTable<HertzAdhesive>>(make_contact_model(ContactParams{p}));
    History h;
    const ContactForce c = interact_wall(table.wall(0), k, h);
    return std::abs(c.force.y()) / std::abs(c.f_n);
  };
  EXPECT_NEAR(sliding(hertz), 0.5, 1e-12);
  hertz.materials[0].wall.mu = 0.2;
  EXPECT_NEAR(sliding(hertz), 0.2, 1e-12);
  // Particles among themselves keep the material's coefficient.
  const auto table = std::get<PairTable<HertzAdhesive>>(make_contact_model(ContactParams{hertz}));
  EXPECT_EQ(table.pair(0, 0).friction.mu(), 0.5);
  hertz.materials[0].wall.mu = -0.1;
  EXPECT_TRUE(has(validate(ContactParams{hertz}), "materials[0].wall.mu: "));
}

TEST(ContactRegistry, ShortestCollisionTimeIsTheMinimumOverPairsAndWalls) {
  ContactLawParams<LinearAgingParams> p;
  p.materials.resize(2);
  p.materials[0].normal.k_n = 1e3;
  p.materials[1].normal.k_n = 4e3;
  for (auto& m : p.materials) {
    m.friction.k_t = m.friction.k_r = m.friction.k_o = 1;  // soft: the normal springs decide
    m.wall = {.e_el = 1e6, .damping = 0, .mu = {}};
  }
  const ContactModel model = make_contact_model(ContactParams{p});
  const double radius = 10e-6, mass = 1e-11, v = 0.1;
  const auto& table = std::get<PairTable<LinearAging>>(model);
  double expected = 1e300;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) expected = std::min(expected, collision_time(table.pair(i, j), radius / 2, mass / 2, v));
  for (int i = 0; i < 2; ++i) expected = std::min(expected, collision_time(table.wall(i), radius, mass, v));
  EXPECT_DOUBLE_EQ(shortest_collision_time(model, radius, mass, v), expected);
  // The stiffest pair (4e3 N/m, like with like) against the wall: compare with the formulas.
  const double linear = M_PI * std::sqrt(mass / 2 / 4e3);
  EXPECT_LE(shortest_collision_time(model, radius, mass, v), linear * (1 + 1e-12));
}

}  // namespace
}  // namespace vmst::dem::contact
