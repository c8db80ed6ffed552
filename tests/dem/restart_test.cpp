// Checkpoint/restart and the determinism rule of step.h.
#include <gtest/gtest.h>

#include <filesystem>

#include "dem_test_support.h"
#include "vmst/dem/checkpoint.h"

#include "temp_path.h"

namespace vmst::dem {
namespace {

std::string temp_file(const std::string& name) {
  return vmst::test_support::temp_path("dem_" + name).string();
}

void expect_same_particles(const ParticleState& a, const ParticleState& b) {
  ASSERT_EQ(a.id, b.id);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.z, b.z);
  EXPECT_EQ(a.vx, b.vx);
  EXPECT_EQ(a.vz, b.vz);
  EXPECT_EQ(a.wx, b.wx);
  EXPECT_EQ(a.fz, b.fz);
  EXPECT_EQ(a.tz, b.tz);
}

void expect_same_histories(const ContactList& a, const ContactList& b) {
  ASSERT_EQ(a.partner, b.partner);
  ASSERT_EQ(a.history.size(), b.history.size());
  for (std::size_t k = 0; k < a.history.size(); ++k) {
    EXPECT_EQ(a.history[k].tangential_spring, b.history[k].tangential_spring);
    EXPECT_EQ(a.history[k].rolling_spring, b.history[k].rolling_spring);
    EXPECT_EQ(a.history[k].age, b.history[k].age);
    EXPECT_EQ(a.history[k].is_touching, b.history[k].is_touching);
  }
}

// A poured, settled small cell (computed once, on one thread), then `steps` steps on
// `threads` threads with the cylinder turning fast enough to force list rebuilds.
TorsionCell sheared_cell(int threads, std::int64_t steps) {
  static const TorsionCell settled = [] {
    TorsionCell cell = testing::small_torsion_cell(300, 21);
    Workspace ws(cell.model, cell.state, 1);
    refresh(cell.model, cell.state, ws);
    const RunReport r = run(cell.model, cell.state, ws, 7000);
    EXPECT_FALSE(r.failure.has_failed()) << r.failure.message();
    return cell;
  }();
  TorsionCell cell = settled;
  cell.state.walls[cell.bodies.cylinder].angular_velocity = 500;  // 10 cm/s at the wall
  Workspace ws(cell.model, cell.state, threads);
  const RunReport r = run(cell.model, cell.state, ws, steps);
  EXPECT_FALSE(r.failure.has_failed()) << r.failure.message();
  return cell;
}

TEST(Restart, CheckpointRoundTripsTheFullState) {
  TorsionCell cell = sheared_cell(1, 100);
  const std::string file_name = temp_file("roundtrip.h5");
  {
    h5::File file(file_name, h5::Mode::create_truncate);
    write_checkpoint(file.create_group("entry/dem/checkpoint"), cell.state);
  }
  h5::File file(file_name, h5::Mode::read_only);
  const State back = read_checkpoint(file.group("entry/dem/checkpoint"));
  expect_same_particles(back.particles, cell.state.particles);
  expect_same_histories(back.contacts, cell.state.contacts);
  EXPECT_EQ(back.contacts.wall_feature, cell.state.contacts.wall_feature);
  EXPECT_EQ(back.step, cell.state.step);
  EXPECT_EQ(back.time, cell.state.time);
  ASSERT_EQ(back.walls.size(), cell.state.walls.size());
  EXPECT_EQ(back.walls[2].position, cell.state.walls[2].position);
  EXPECT_EQ(back.walls[0].angular_velocity, 500);
  EXPECT_EQ(file.group("entry/dem/checkpoint/particles").dataset("x").attribute_string("units"), "m");
  std::size_t touching = 0;
  for (const auto& h : back.contacts.history) touching += h.is_touching;
  EXPECT_GT(touching, 300u) << "histories with content were round-tripped";
}

TEST(Restart, RestartedRunContinuesBitwise) {
  for (int threads : {1, 2}) {
    TorsionCell cell = sheared_cell(threads, 100);
    const std::string file_name = temp_file("restart.h5");
    {
      h5::File file(file_name, h5::Mode::create_truncate);
      write_checkpoint(file.create_group("checkpoint"), cell.state);
    }
    const std::int64_t builds = cell.state.contacts.builds;
    Workspace ws(cell.model, cell.state, threads);
    ASSERT_FALSE(run(cell.model, cell.state, ws, 300).failure.has_failed());
    EXPECT_GT(cell.state.contacts.builds, builds) << "the list was rebuilt after the checkpoint";

    h5::File file(file_name, h5::Mode::read_only);
    State restarted = read_checkpoint(file.group("checkpoint"));
    Workspace fresh(cell.model, restarted, threads);
    ASSERT_FALSE(run(cell.model, restarted, fresh, 300).failure.has_failed());
    expect_same_particles(restarted.particles, cell.state.particles);
    expect_same_histories(restarted.contacts, cell.state.contacts);
    EXPECT_EQ(restarted.walls[cell.bodies.cylinder].torque, cell.state.walls[cell.bodies.cylinder].torque);
  }
}

TEST(Determinism, SameThreadCountIsBitwiseIdentical) {
  const TorsionCell a = sheared_cell(2, 300), b = sheared_cell(2, 300);
  expect_same_particles(a.state.particles, b.state.particles);
  expect_same_histories(a.state.contacts, b.state.contacts);
}

TEST(Determinism, TheListRebuildIsTheSameOnAnyThreadCount) {
  // Each thread lists a range of owners and the ranges are appended in order: the list, its
  // carried histories and the wall candidates must not depend on how many threads built them.
  const TorsionCell cell = sheared_cell(1, 100);
  State one = cell.state, two = cell.state;
  Workspace w1(cell.model, one, 1), w2(cell.model, two, 2);
  build_contact_list(cell.model, one, w1);
  build_contact_list(cell.model, two, w2);
  EXPECT_EQ(one.contacts.offsets, two.contacts.offsets);
  EXPECT_EQ(one.contacts.image, two.contacts.image);
  expect_same_histories(one.contacts, two.contacts);
  EXPECT_EQ(one.contacts.wall_particle, two.contacts.wall_particle);
  EXPECT_EQ(one.contacts.wall_feature, two.contacts.wall_feature);
  std::size_t touching = 0;
  for (std::size_t k = 0; k < one.contacts.wall_history.size(); ++k) {
    EXPECT_EQ(one.contacts.wall_history[k].tangential_spring, two.contacts.wall_history[k].tangential_spring);
    touching += one.contacts.wall_history[k].is_touching;
  }
  EXPECT_GT(touching, 50u) << "wall histories were carried over";
  expect_same_particles(one.particles, two.particles);
}

TEST(Determinism, OtherThreadCountsAgreeToRoundOff) {
  // Another thread count sums the contact forces of a particle in another order: the states
  // differ by round-off, which sheared granular flow amplifies about tenfold per step (measured:
  // 1e-23 N after one step, 1e-7 N after a hundred). So the rule promises bitwise equality only
  // for a fixed thread count; here the first steps agree to round-off.
  const TorsionCell a = sheared_cell(1, 10), b = sheared_cell(2, 10);
  const ParticleState &p = a.state.particles, &q = b.state.particles;
  ASSERT_EQ(p.id, q.id);
  double dx = 0, df = 0, f = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    dx = std::max({dx, std::abs(p.x[i] - q.x[i]), std::abs(p.y[i] - q.y[i]), std::abs(p.z[i] - q.z[i])});
    df = std::max({df, std::abs(p.fx[i] - q.fx[i]), std::abs(p.fz[i] - q.fz[i])});
    f = std::max({f, std::abs(p.fx[i]), std::abs(p.fz[i])});
  }
  EXPECT_LT(dx, 1e-18);      // [m], 3e-14 of a diameter
  EXPECT_LT(df, 1e-12 * f);
}

TEST(Determinism, SameSeedSamePourOtherSeedAnother) {
  const TorsionCell a = testing::small_torsion_cell(200, 8), b = testing::small_torsion_cell(200, 8);
  const TorsionCell c = testing::small_torsion_cell(200, 9);
  EXPECT_EQ(a.state.particles.x, b.state.particles.x);
  EXPECT_EQ(a.state.particles.radius, b.state.particles.radius);
  EXPECT_NE(a.state.particles.radius, c.state.particles.radius);
}

}  // namespace
}  // namespace vmst::dem
