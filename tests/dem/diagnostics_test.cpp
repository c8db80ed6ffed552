#include "vmst/dem/diagnostics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "dem_test_support.h"

namespace vmst::dem {
namespace {

// Two overlapping spheres at rest across the periodic boundary in x: the stress, energy,
// coordination and contact age follow by hand.
TEST(Diagnostics, StressEnergyCoordinationAndAgesOfOneContact) {
  const double r = 15e-6, xi = 0.3e-6, length = 200e-6, e_el = 1e7, dt = 1e-9;
  Model model = testing::box_model(testing::hertz_laws(e_el, 0, testing::frictionless()), length, true, dt);
  State state;
  // Centres 2r - xi apart through the boundary at x = 0.
  state.particles.add_sphere(0, Eigen::Vector3d(0.5 * (2 * r - xi), 100e-6, 100e-6), r, 2500);
  state.particles.add_sphere(1, Eigen::Vector3d(length - 0.5 * (2 * r - xi), 100e-6, 100e-6), r, 2500);
  state.particles.mass = {1e30, 1e30};  // so heavy that nothing moves during the test
  state.particles.inv_inertia = {1e-30, 1e-30};
  Workspace ws(model, state);
  refresh(model, state, ws);
  for (int s = 0; s < 100; ++s) step(model, state, ws);

  const double r_eff = r / 2, force = 4.0 / 3.0 * e_el * std::sqrt(r_eff) * std::pow(xi, 1.5);
  DiagnosticsOptions options;
  options.caking_time = 50.5 * dt;
  options.age_bin_width = 10 * dt;
  const Diagnostics d = diagnose(model, state, options);
  EXPECT_EQ(d.touching_pairs, 1u);
  EXPECT_DOUBLE_EQ(d.coordination, 1.0);
  EXPECT_NEAR(d.elastic_energy / (8.0 / 15.0 * e_el * std::sqrt(r_eff) * std::pow(xi, 2.5)), 1, 1e-9);
  // Love-Weber: sigma_xx = F (2r - xi) / V, compression positive; nothing else.
  const double volume = length * length * length;
  EXPECT_NEAR(d.stress(0, 0) / (force * (2 * r - xi) / volume), 1, 1e-9);
  EXPECT_NEAR(d.stress(1, 1), 0, 1e-12 * d.stress(0, 0));
  EXPECT_NEAR(d.stress(0, 1), 0, 1e-12 * d.stress(0, 0));
  EXPECT_NEAR(d.pressure, d.stress(0, 0) / 3, 1e-12 * d.stress(0, 0));
  // The contact formed in the first force evaluation: age 100 dt now (within one step).
  ASSERT_EQ(d.age_histogram.size(), 20u);
  EXPECT_EQ(d.age_histogram[9] + d.age_histogram[10], 1u);
  EXPECT_DOUBLE_EQ(d.caked_fraction, 1.0);
  EXPECT_EQ(d.caked_pairs, 1u);
  options.caking_time = 200 * dt;
  const Diagnostics young = diagnose(model, state, options);
  EXPECT_DOUBLE_EQ(young.caked_fraction, 0.0);
  EXPECT_EQ(young.caked_pairs, 0u);
}

// Three resting pairs in a periodic box of four slabs in y: one straddling the boundary at
// y = 0 with its midpoint 3 um below it (so the last slab, after wrapping), two in slab 2, one
// of them young. Counts follow by hand.
TEST(Diagnostics, CountsTouchingAndCakedPairsBySlabOfTheirMidpoint) {
  const double r = 15e-6, xi = 0.3e-6, length = 200e-6, dt = 1e-9, half = r - 0.5 * xi;
  Model model = testing::box_model(testing::hertz_laws(1e7, 0, testing::frictionless()), length, true, dt);
  State state;
  std::uint64_t id = 0;
  auto add_pair = [&](double x, double y_mid) {
    state.particles.add_sphere(id++, Eigen::Vector3d(x, y_mid + half, 100e-6), r, 2500);
    state.particles.add_sphere(id++, Eigen::Vector3d(x, y_mid - half + (y_mid - half < 0 ? length : 0), 100e-6), r, 2500);
  };
  add_pair(30e-6, -3e-6);
  add_pair(100e-6, 110e-6);
  const std::size_t old_pairs = state.particles.size();
  for (std::size_t i = 0; i < old_pairs; ++i) state.particles.mass[i] = 1e30, state.particles.inv_inertia[i] = 1e-30;
  Workspace ws(model, state);
  refresh(model, state, ws);
  for (int s = 0; s < 100; ++s) step(model, state, ws);
  add_pair(170e-6, 140e-6);  // formed after the others: younger than the caking time below
  for (std::size_t i = old_pairs; i < state.particles.size(); ++i) state.particles.mass[i] = 1e30, state.particles.inv_inertia[i] = 1e-30;
  refresh(model, state, ws);
  for (int s = 0; s < 10; ++s) step(model, state, ws);

  DiagnosticsOptions options;
  options.caking_time = 50 * dt;
  options.slabs = 4;
  const Diagnostics d = diagnose(model, state, options);
  ASSERT_EQ(d.touching_pairs, 3u);
  EXPECT_EQ(d.caked_pairs, 2u);
  EXPECT_EQ(d.touching_by_slab, (std::vector<std::size_t>{0, 0, 2, 1}));
  EXPECT_EQ(d.caked_by_slab, (std::vector<std::size_t>{0, 0, 1, 1}));
  EXPECT_TRUE(diagnose(model, state).touching_by_slab.empty());
  // Three separate pairs: two caked clusters of two (the young pair joins none), or three
  // when every contact counts.
  EXPECT_EQ(caked_clusters(state, 50 * dt), (std::vector<std::size_t>{2, 2}));
  EXPECT_EQ(caked_clusters(state, 0), (std::vector<std::size_t>{2, 2, 2}));
}

// A chain of four disks touching in a row plus one apart: one cluster of four, through the
// periodic boundary as well.
TEST(Diagnostics, CakedClustersJoinChainsAcrossThePeriodicBoundary) {
  const double r = 15e-6, xi = 0.3e-6, length = 200e-6, dt = 1e-9, pitch = 2 * r - xi;
  Model model = testing::box_model(testing::hertz_laws(1e7, 0, testing::frictionless()), length, true, dt);
  State state;
  // x = length - pitch, 0 (wrapped: length), pitch, 2 pitch: neighbours a pitch apart.
  const double xs[] = {length - 0.5 * pitch, 0.5 * pitch, 1.5 * pitch, 2.5 * pitch, 120e-6};
  for (std::uint64_t id = 0; id < 5; ++id) state.particles.add_sphere(id, Eigen::Vector3d(xs[id], 100e-6, 100e-6), r, 2500);
  state.particles.mass.assign(5, 1e30);
  state.particles.inv_inertia.assign(5, 1e-30);
  Workspace ws(model, state);
  refresh(model, state, ws);
  for (int s = 0; s < 10; ++s) step(model, state, ws);
  ASSERT_EQ(diagnose(model, state).touching_pairs, 3u);
  EXPECT_EQ(caked_clusters(state, 0), (std::vector<std::size_t>{4}));
  EXPECT_TRUE(caked_clusters(state, 1.0).empty());  // none older than a second
}

TEST(Diagnostics, InertialNumber) {
  // I = gamma_dot d / sqrt(P / rho): 1 /s, 30 um, 500 Pa, 2500 kg/m^3.
  EXPECT_NEAR(inertial_number(1.0, 30e-6, 500, 2500), 30e-6 / std::sqrt(0.2), 1e-18);
}

}  // namespace
}  // namespace vmst::dem
