#include "vmst/dem/cells.h"

#include <gtest/gtest.h>

#include <cmath>

#include "dem_test_support.h"
#include "vmst/dem/diagnostics.h"

namespace vmst::dem {
namespace {

TEST(TorsionCell, PouredParticlesSettleInsideTheCell) {
  TorsionCell cell = testing::small_torsion_cell(300, 3);
  Workspace ws(cell.model, cell.state);
  refresh(cell.model, cell.state, ws);
  const RunReport r = settle(cell.model, cell.state, ws, 40000, 1e-18);
  ASSERT_FALSE(r.failure.has_failed()) << r.failure.message();
  ASSERT_LT(r.steps_done, 40000) << "settled before the step limit";
  const ParticleState& p = cell.state.particles;
  const double R = 0.2e-3;
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_LT(std::hypot(p.x[i], p.y[i]), R - 0.95 * p.radius[i]) << "id " << p.id[i];
    EXPECT_GT(p.z[i], 0.95 * p.radius[i]) << "id " << p.id[i];
  }
  const Diagnostics d = diagnose(cell.model, cell.state);
  EXPECT_GT(d.coordination + 2.0 * static_cast<double>(d.touching_walls) / static_cast<double>(p.size()), 3.0)
      << "a packing, not a gas";
  // The walls carry the weight of the settled bed: the lower piston and, by friction, the cylinder.
  // The bed still rings (KE ~ 1e-18 J per particle), so the load of one step depends on the phase
  // it is read at (2.5 % off the weight after a mere change of rounding in the force code); its
  // mean over 1000 steps (0.2 ms) is the weight within 2 %, as the momentum stays bounded.
  double weight = 0;
  for (double m : p.mass) weight += m * 981;
  double carried = 0;
  const int average_steps = 1000;
  for (int s = 0; s < average_steps; ++s) {
    ASSERT_FALSE(step(cell.model, cell.state, ws).failure.has_failed());
    carried -= cell.state.walls[cell.bodies.lower_piston].force.z() + cell.state.walls[cell.bodies.cylinder].force.z();
  }
  EXPECT_NEAR(carried / average_steps / weight, 1, 0.02);
}

TEST(TorsionCell, InvalidParametersListEveryProblem) {
  TorsionCellParams params;
  params.geometry.gap = -1;
  params.particle_count = 0;
  params.density = 0;
  try {
    make_torsion_cell(params, testing::soft_glass_laws());
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string text = e.what();
    EXPECT_NE(text.find("gap"), std::string::npos);
    EXPECT_NE(text.find("particle_count"), std::string::npos);
    EXPECT_NE(text.find("density"), std::string::npos);
  }
}

// Plane shear: under a normal force F on the upper wall the packing compresses until the wall
// is in equilibrium; the Love-Weber stress between flat walls then equals F / A (with vanes
// the load enters at the vane tips too, so the volume would have to shrink accordingly).
TEST(PlaneShearCell, ForceControlledWallReachesTheLoadAndTheStressMatches) {
  PlaneShearCellParams params;
  params.geometry.length_x = 0.3e-3, params.geometry.length_y = 0.2e-3;
  params.geometry.upper_z = 0.32e-3;  // just above the lattice column
  params.geometry.vane_count = 0;
  params.geometry.vane_height = 30e-6, params.geometry.vane_thickness = 20e-6;
  params.particle_count = 250;
  params.upper_wall_mass = 1e-8;  // ~300 beads
  PlaneShearCell cell = make_plane_shear_cell(params, testing::soft_glass_laws(1.0));
  cell.model.integration.time_step = 2e-7;
  const double area = params.geometry.length_x * params.geometry.length_y, load = 500 * area;  // 0.5 kPa, the tester's lowest normal stress
  Workspace ws(cell.model, cell.state);
  refresh(cell.model, cell.state, ws);
  // Load ramped up over 5000 steps as a controller would (a sudden load hammers the packing).
  for (int s = 1; s <= 15000; ++s) {
    cell.state.walls[cell.bodies.upper].applied_force = Eigen::Vector3d(0, 0, -load * std::min(1.0, s / 5000.0));
    const StepReport r = step(cell.model, cell.state, ws);
    ASSERT_FALSE(r.failure.has_failed()) << r.failure.message();
  }
  const WallState& upper = cell.state.walls[cell.bodies.upper];
  EXPECT_NEAR(upper.force.z() / load, 1, 0.02) << "wall in equilibrium";
  EXPECT_NEAR(-cell.state.walls[cell.bodies.lower].force.z() / load, 1, 0.02) << "the load reaches the lower wall";
  DiagnosticsOptions options;
  options.volume = area * (upper.position.z() - params.geometry.lower_z);
  const Diagnostics d = diagnose(cell.model, cell.state, options);
  EXPECT_NEAR(d.stress(2, 2) / (load / area), 1, 0.03);

  // Shear: the upper wall moves along x; the top of the packing follows faster than the bottom.
  cell.state.walls[cell.bodies.upper].velocity.x() = 0.05;
  ASSERT_FALSE(run(cell.model, cell.state, ws, 3000).failure.has_failed());
  double top = 0, bottom = 0;
  int n_top = 0, n_bottom = 0;
  const ParticleState& p = cell.state.particles;
  const double h = upper.position.z();
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.z[i] > 0.8 * h) top += p.vx[i], ++n_top;
    if (p.z[i] < 0.2 * h) bottom += p.vx[i], ++n_bottom;
  }
  ASSERT_GT(n_top, 0);
  ASSERT_GT(n_bottom, 0);
  EXPECT_GT(top / n_top, 0.3 * 0.05);
  EXPECT_GT(top / n_top - bottom / n_bottom, 0.2 * 0.05);
  EXPECT_GT(std::abs(upper.force.x()), 0.05 * load) << "the sheared packing resists";
}

}  // namespace
}  // namespace vmst::dem
