// Conservation laws of the integrator and the pair loop in a dense elastic packing.
#include <gtest/gtest.h>

#include <random>

#include "dem_test_support.h"
#include "vmst/dem/diagnostics.h"

namespace vmst::dem {
namespace {

// 6^3 spheres on a simple cubic lattice of spacing 30 um in a periodic box, radii in
// [15, 15.15] um so that every lattice neighbour overlaps (up to 1 % of a diameter), with
// random velocities: a dense, preloaded, moving packing.
struct Packing {
  Model model;
  State state;
};

Packing dense_packing(double damping, const contact::FrictionParams& friction) {
  Packing p;
  const int n = 6;
  const double a = 30e-6;
  p.model = testing::box_model(testing::hertz_laws(1e7, damping, friction), n * a, true, 2e-8);
  std::mt19937_64 g(99);
  std::uniform_real_distribution<double> u(0, 1);
  std::uint64_t id = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        p.state.particles.add_sphere(id++, Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5) * a, 15e-6 + 0.15e-6 * u(g), 2500);
        p.state.particles.vx.back() = 0.2 * (u(g) - 0.5);
        p.state.particles.vy.back() = 0.2 * (u(g) - 0.5);
        p.state.particles.vz.back() = 0.2 * (u(g) - 0.5);
        p.state.particles.wz.back() = 200 * (u(g) - 0.5);
      }
  return p;
}

TEST(Conservation, EnergyDriftBelow1e4Over1e4StepsWithoutDampingAndFriction) {
  Packing p = dense_packing(0, testing::frictionless());
  Workspace ws(p.model, p.state);
  refresh(p.model, p.state, ws);
  const Diagnostics before = diagnose(p.model, p.state);
  ASSERT_GT(before.touching_pairs, 500u) << "a dense packing: every lattice neighbour touches";
  ASSERT_GT(before.kinetic_energy, 0.1 * before.elastic_energy) << "and it moves";
  const RunReport r = run(p.model, p.state, ws, 10000);
  ASSERT_FALSE(r.failure.has_failed()) << r.failure.message();
  EXPECT_GT(r.rebuilds, 0) << "the list was rebuilt on the way";
  const Diagnostics after = diagnose(p.model, p.state);
  EXPECT_LT(std::abs(after.total_energy() - before.total_energy()) / before.total_energy(), 1e-4);
  // The energy really was exchanged between its forms meanwhile.
  EXPECT_GT(std::abs(after.kinetic_energy - before.kinetic_energy), 1e-3 * before.total_energy());
}

TEST(Conservation, MomentumConservedToRoundOffInAPeriodicBox) {
  // With friction and damping: every internal force comes in equal and opposite pairs.
  Packing p = dense_packing(0.5, contact::FrictionParams{.k_t = 10, .k_r = 10, .k_o = 10});
  auto momentum = [](const ParticleState& s) {
    Eigen::Vector3d total = Eigen::Vector3d::Zero();
    double scale = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      total += s.mass[i] * testing::velocity(s, i);
      scale += s.mass[i] * testing::velocity(s, i).norm();
    }
    return std::pair{total, scale};
  };
  Workspace ws(p.model, p.state);
  refresh(p.model, p.state, ws);
  const auto [before, scale] = momentum(p.state.particles);
  const RunReport r = run(p.model, p.state, ws, 3000);
  ASSERT_FALSE(r.failure.has_failed()) << r.failure.message();
  const auto [after, unused] = momentum(p.state.particles);
  EXPECT_LT((after - before).norm(), 1e-12 * scale);
  // ... while individual momenta changed a lot.
  EXPECT_GT(diagnose(p.model, p.state).touching_pairs, 100u);
}

}  // namespace
}  // namespace vmst::dem
