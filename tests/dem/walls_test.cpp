#include "vmst/dem/walls.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "dem_test_support.h"

namespace vmst::dem {
namespace {

constexpr std::array<bool, 3> kNotPeriodic{false, false, false};
const Eigen::Vector3d kNoLength = Eigen::Vector3d::Ones();

TEST(WallGeometry, PlaneCylinderAndBoxDistances) {
  WallState body;
  body.position = Eigen::Vector3d(0, 0, 1);
  WallFeature plane;
  plane.normal = Eigen::Vector3d(0, 0, -1);
  const WallGeometry g = wall_geometry(place(plane, body), Eigen::Vector3d(0.3, 0.2, 0.25), kNotPeriodic, kNoLength);
  EXPECT_DOUBLE_EQ(g.distance, 0.75);
  EXPECT_EQ(g.normal, Eigen::Vector3d(0, 0, -1));
  EXPECT_TRUE(g.point.isApprox(Eigen::Vector3d(0.3, 0.2, 1)));

  WallFeature cylinder;
  cylinder.kind = WallFeature::Kind::cylinder_inside;
  cylinder.radius = 2;
  const WallGeometry c = wall_geometry(place(cylinder, WallState{}), Eigen::Vector3d(0.6, 0.8, 5), kNotPeriodic, kNoLength);
  EXPECT_DOUBLE_EQ(c.distance, 1);
  EXPECT_TRUE(c.normal.isApprox(Eigen::Vector3d(-0.6, -0.8, 0)));
  EXPECT_TRUE(c.point.isApprox(Eigen::Vector3d(1.2, 1.6, 5)));

  // A vane along x, rotated by 90 degrees with its body: it now lies along y.
  WallFeature box;
  box.kind = WallFeature::Kind::box;
  box.point = Eigen::Vector3d(1, 0, 0);
  box.half_extent = Eigen::Vector3d(0.5, 0.1, 0.2);
  WallState turned;
  turned.angle = M_PI / 2;
  const PlacedFeature vane = place(box, turned);
  const WallGeometry side = wall_geometry(vane, Eigen::Vector3d(0.4, 1.2, 0), kNotPeriodic, kNoLength);
  EXPECT_NEAR(side.distance, 0.3, 1e-12);
  EXPECT_TRUE(side.normal.isApprox(Eigen::Vector3d(1, 0, 0)));
  const WallGeometry corner = wall_geometry(vane, Eigen::Vector3d(0.4, 1.8, 0.6), kNotPeriodic, kNoLength);
  EXPECT_NEAR(corner.distance, std::sqrt(0.3 * 0.3 + 0.3 * 0.3 + 0.4 * 0.4), 1e-12);
  const WallGeometry inside = wall_geometry(vane, Eigen::Vector3d(0.05, 1.0, 0), kNotPeriodic, kNoLength);
  EXPECT_NEAR(inside.distance, -0.05, 1e-12);
  EXPECT_TRUE(inside.normal.isApprox(Eigen::Vector3d(1, 0, 0)));
  // Periodic in x with period 4: a point at x = 4.1 lies inside the image of the box
  // [-0.3, 0.7] shifted by 4, 0.4 from its face at x = 3.7.
  WallFeature plate = box;
  plate.point = Eigen::Vector3d(0.2, 0, 0);
  plate.half_extent = Eigen::Vector3d(0.5, 1, 1);
  const WallGeometry image =
      wall_geometry(place(plate, WallState{}), Eigen::Vector3d(4.1, 0, 0), {true, false, false}, Eigen::Vector3d(4, 1, 1));
  EXPECT_NEAR(image.distance, -0.4, 1e-12);
  EXPECT_TRUE(image.normal.isApprox(Eigen::Vector3d(-1, 0, 0)));
}

TEST(TorsionWalls, VanesStopTheGapShortOfTheWall) {
  TorsionCellGeometry g;
  std::vector<WallBody> bodies;
  std::vector<WallFeature> features;
  std::vector<WallState> walls;
  const TorsionCellBodies ids = add_torsion_walls(g, 0, bodies, features, walls);
  ASSERT_EQ(bodies.size(), 3u);
  ASSERT_EQ(features.size(), 1u + 2 * (1 + g.vane_count));
  int vanes = 0;
  for (const WallFeature& f : features) {
    if (f.kind != WallFeature::Kind::box) continue;
    ++vanes;
    const PlacedFeature placed = place(f, walls[f.body]);
    // The outer end of the vane, on its axis, lies at R - gap from the cell axis.
    const Eigen::Vector3d tip = placed.point + placed.axes.col(0) * f.half_extent.x();
    EXPECT_NEAR(std::hypot(tip.x(), tip.y()), g.cylinder_radius - g.gap, 1e-12);
    EXPECT_NEAR(2 * f.half_extent.z(), g.vane_height, 1e-15);
    // Lower vanes stand up from the lower face, upper vanes hang from the upper face.
    const double face = f.body == ids.lower_piston ? g.lower_z : g.upper_z;
    EXPECT_NEAR(std::abs(placed.point.z() - face), 0.5 * g.vane_height, 1e-12);
  }
  EXPECT_EQ(vanes, 2 * g.vane_count);
}

// Pointed tips: the vane's body stops half a thickness short and a square turned 45 degrees
// carries it to the tip, where only an edge remains: a point beside the flat tip face's corner
// is outside the pointed vane, one on the vane's axis just inside the tip is inside.
TEST(TorsionWalls, PointedVanesEndInAnEdgeAtTheTip) {
  TorsionCellGeometry g;
  g.pointed_vane_tips = true;
  ASSERT_TRUE(g.validate().empty());
  std::vector<WallBody> bodies;
  std::vector<WallFeature> features;
  std::vector<WallState> walls;
  const TorsionCellBodies ids = add_torsion_walls(g, 0, bodies, features, walls);
  ASSERT_EQ(features.size(), 1u + 2 * (1 + 2 * g.vane_count));
  const double tip = g.cylinder_radius - g.gap, t = g.vane_thickness, z = g.lower_z + 0.5 * g.vane_height;
  // The nearest distance to the lower piston's vanes (the face itself is below z = lower_z).
  const auto distance = [&](const Eigen::Vector3d& c) {
    double d = std::numeric_limits<double>::infinity();
    for (const WallFeature& f : features)
      if (f.body == ids.lower_piston && f.kind == WallFeature::Kind::box)
        d = std::min(d, wall_geometry(place(f, walls[f.body]), c, {false, false, false}, Eigen::Vector3d::Zero()).distance);
    return d;
  };
  EXPECT_NEAR(distance(Eigen::Vector3d(tip + 1e-6, 0, z)), 1e-6, 1e-12) << "the edge is at the tip";
  EXPECT_LT(distance(Eigen::Vector3d(tip - 1e-6, 0, z)), 0) << "inside, just short of the edge";
  // At the flat face's corner (tip, t/2) the pointed vane's surface is t/2 / sqrt(2) away
  // (perpendicular to the 45-degree face through (tip - t/2, t/2)).
  EXPECT_NEAR(distance(Eigen::Vector3d(tip, 0.5 * t, z)), 0.5 * t / std::sqrt(2.0), 1e-12);
  g.gap = g.cylinder_radius - 1.2 * g.vane_thickness;
  EXPECT_FALSE(g.validate().empty()) << "no room for a pointed vane";
}

// A sphere stuck (high sliding and rolling thresholds) on a floor that spins up at constant
// angular acceleration alpha is carried along rigidly: the floor must supply the torque
// (m rho^2 + I) alpha, and reports the opposite.
TEST(Walls, RotatingWallDragsAStuckParticleWithTheExpectedTorque) {
  contact::FrictionParams f;
  f.k_t = f.k_r = f.k_o = 100;
  f.mu = 0.5, f.mu_r = 2, f.mu_r_load = 0, f.mu_o = 2;
  State state;
  const double g = 9.81, dt = 2e-5, r = 1e-3, rho = 5e-3, alpha = 20;
  Model model = testing::floor_model(testing::hertz_laws(1e7, 1.0, f), 0.05, dt, {0, 0, -g}, state.walls);
  model.bodies[0].reach = 0.05;
  model.neighbor.skin = 0.1 * r;
  const double m0 = 2500 * 4.0 / 3.0 * M_PI * r * r * r;
  const double xi = std::pow(m0 * g / (4.0 / 3.0 * 1e7 * std::sqrt(r)), 2.0 / 3.0);
  state.particles.add_sphere(0, Eigen::Vector3d(rho, 0, r - xi), r, 2500);
  Workspace ws(model, state);
  refresh(model, state, ws);
  const ParticleState& p = state.particles;
  const double m = p.mass[0], inertia = 1 / p.inv_inertia[0];
  auto angular_momentum = [&] {
    return m * (p.x[0] * p.vy[0] - p.y[0] * p.vx[0]) + inertia * p.wz[0];
  };
  double l_before = 0;
  for (int s = 1; s <= 5000; ++s) {
    state.walls[0].angular_velocity = alpha * s * dt;
    const StepReport report = step(model, state, ws);
    ASSERT_FALSE(report.failure.has_failed()) << report.failure.message();
    if (s == 4000) l_before = angular_momentum();
  }
  const double rho_now = std::hypot(p.x[0], p.y[0]);
  const double expected = -(m * rho_now * rho_now + inertia) * alpha;
  EXPECT_NEAR(state.walls[0].torque.z() / expected, 1, 0.01);
  EXPECT_NEAR(p.wz[0] / (alpha * 5000 * dt), 1, 0.01) << "the sphere turns with the floor";
  // The torque is what changes the sphere's angular momentum about the axis.
  const double dl_dt = (angular_momentum() - l_before) / (1000 * dt);
  EXPECT_NEAR(-state.walls[0].torque.z() / dl_dt, 1, 0.01);
  EXPECT_NEAR(state.walls[0].force.z() / (-m * g), 1, 1e-3) << "the floor carries the weight";
}

// In a poured cell with the cylinder and upper piston turning, the torques the walls report
// are exactly what changes the particles' angular momentum about the axis (gravity is along
// the axis and exerts none): sum over walls of torque_z = -dL_z/dt.
TEST(Walls, WallTorquesBalanceTheParticlesAngularMomentum) {
  TorsionCell cell = testing::small_torsion_cell(300, 4);
  Workspace ws(cell.model, cell.state);
  refresh(cell.model, cell.state, ws);
  ASSERT_FALSE(run(cell.model, cell.state, ws, 3000).failure.has_failed());
  cell.state.walls[cell.bodies.cylinder].angular_velocity = 50;
  const ParticleState& p = cell.state.particles;
  auto angular_momentum = [&] {
    double l = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
      l += p.mass[i] * (p.x[i] * p.vy[i] - p.y[i] * p.vx[i]) + p.wz[i] / p.inv_inertia[i];
    return l;
  };
  auto wall_torque = [&] {
    double t = 0;
    for (const WallState& w : cell.state.walls) t += w.torque.z();
    return t;
  };
  ASSERT_FALSE(run(cell.model, cell.state, ws, 500).failure.has_failed());
  const double l0 = angular_momentum();
  double impulse = 0, largest = 0;
  double previous = wall_torque();
  for (int s = 0; s < 200; ++s) {
    ASSERT_FALSE(step(cell.model, cell.state, ws).failure.has_failed());
    const double now = wall_torque();
    impulse += 0.5 * ws.time_step * (previous + now);  // velocity Verlet's trapezoid
    previous = now;
    largest = std::max(largest, std::abs(cell.state.walls[cell.bodies.cylinder].torque.z()));
  }
  ASSERT_GT(largest, 0) << "the turning cylinder drags particles";
  EXPECT_NEAR(angular_momentum() - l0, -impulse, 1e-3 * largest * 200 * ws.time_step);
}

}  // namespace
}  // namespace vmst::dem
