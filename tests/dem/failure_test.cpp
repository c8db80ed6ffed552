// Failure detection: the run stops naming particle, step and cause, and keeps the last good state.
#include <gtest/gtest.h>

#include <limits>

#include "dem_test_support.h"

namespace vmst::dem {
namespace {

struct Pair {
  Model model;
  State state;
};

Pair two_spheres(double modulus, double speed) {
  Pair p;
  p.model = testing::box_model(testing::hertz_laws(modulus, 0, testing::frictionless()), 200e-6, false, 1e-8);
  p.state.particles.add_sphere(7, Eigen::Vector3d(80e-6, 100e-6, 100e-6), 15e-6, 2500);
  p.state.particles.add_sphere(9, Eigen::Vector3d(120e-6, 100e-6, 100e-6), 15e-6, 2500);
  p.state.particles.vx = {0.5 * speed, -0.5 * speed};
  return p;
}

TEST(Failure, OverlapBeyondTheLimitStopsAndKeepsTheLastGoodState) {
  Pair p = two_spheres(1e5, 20);  // soft and fast: the overlap runs far past 5 % of a diameter
  Workspace ws(p.model, p.state);
  refresh(p.model, p.state, ws);
  const RunReport r = run(p.model, p.state, ws, 100000);
  ASSERT_EQ(r.failure.cause, Failure::Cause::overlap) << r.failure.message();
  EXPECT_TRUE(r.failure.particle == 7 || r.failure.particle == 9);
  EXPECT_EQ(r.failure.other, r.failure.particle == 7 ? 9 : 7);
  EXPECT_GT(r.failure.value, 0.05);
  EXPECT_LT(r.failure.value, 0.06) << "caught in the step that crossed the limit";
  EXPECT_EQ(p.state.step, r.failure.step - 1) << "the state is the last good step";
  EXPECT_EQ(r.steps_done, r.failure.step - 1);
  const double overlap = 30e-6 - (p.state.particles.x[1] - p.state.particles.x[0]);
  EXPECT_LE(overlap / 30e-6, 0.05);
  EXPECT_NE(r.failure.message().find("overlap of particles"), std::string::npos) << r.failure.message();
  // The run kept a snapshot only every Workspace::kSnapshotEvery steps (here the one at its
  // start) and replayed from it: the state it hands back is bitwise the one an uninterrupted
  // run reaches one step before the failure.
  ASSERT_GT(r.failure.step, 2) << "steps were replayed";
  Pair q = two_spheres(1e5, 20);
  Workspace fresh(q.model, q.state);
  refresh(q.model, q.state, fresh);
  for (std::int64_t s = 1; s < r.failure.step; ++s) ASSERT_FALSE(step(q.model, q.state, fresh).failure.has_failed());
  EXPECT_EQ(p.state.particles.x, q.state.particles.x);
  EXPECT_EQ(p.state.particles.vx, q.state.particles.vx);
  EXPECT_EQ(p.state.particles.fx, q.state.particles.fx);
  EXPECT_EQ(p.state.time, q.state.time);
}

TEST(Failure, NonFiniteValuesAreNamed) {
  Pair p = two_spheres(1e7, 0.1);
  Workspace ws(p.model, p.state);
  refresh(p.model, p.state, ws);
  ASSERT_FALSE(run(p.model, p.state, ws, 10).failure.has_failed());
  p.state.particles.vy[1] = std::numeric_limits<double>::quiet_NaN();
  const RunReport r = run(p.model, p.state, ws, 10);
  EXPECT_EQ(r.failure.cause, Failure::Cause::not_finite);
  EXPECT_EQ(r.failure.particle, 9u);
  EXPECT_EQ(r.failure.step, 11);
  EXPECT_EQ(p.state.step, 10);
}

TEST(Failure, ParticleLeavingTheCellIsNamed) {
  Pair p = two_spheres(1e7, 0);
  p.state.particles.vz[0] = 10;  // up and out of the 200 um box
  Workspace ws(p.model, p.state);
  refresh(p.model, p.state, ws);
  const RunReport r = run(p.model, p.state, ws, 100000);
  ASSERT_EQ(r.failure.cause, Failure::Cause::left_cell);
  EXPECT_EQ(r.failure.particle, 7u);
  EXPECT_GT(r.failure.value, 200e-6);
  EXPECT_LE(p.state.particles.z[testing::index_of(p.state.particles, 7)], 200e-6);
  EXPECT_NE(r.failure.message().find("left the cell"), std::string::npos);
}

}  // namespace
}  // namespace vmst::dem
