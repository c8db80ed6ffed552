// Lees-Edwards boundary in y (issue 8): images displaced and moving along x, the velocity
// jump of a particle crossing the boundary, and a homogeneous shear flow carried across it.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <set>
#include <stdexcept>
#include <utility>

#include "dem_test_support.h"
#include "vmst/dem/contact/friction.h"

namespace vmst::dem {
namespace {

contact::ContactModel linear_laws(double f_adh_max) {
  contact::ContactLawParams<contact::LinearAgingParams> laws;
  laws.materials.resize(1);
  laws.materials[0].normal = {.k_n = 1e4, .damping = 0.3, .f_adh_max = f_adh_max, .t_c = 0};
  laws.materials[0].friction = contact::caking_2d_friction(1e4);
  laws.materials[0].wall.e_el = 1;
  laws.scales = {.mean_diameter = 1, .mean_r_eff = 0.25};
  return contact::make_contact_model(contact::ContactParams{laws});
}

Model sheared_box(double lx, double ly, double f_adh_max) {
  Model model;
  model.laws = linear_laws(f_adh_max);
  model.domain.dimension = 2;
  model.domain.lo = Eigen::Vector3d(0, 0, -1);
  model.domain.hi = Eigen::Vector3d(lx, ly, 1);
  model.domain.is_periodic = {true, true, false};
  model.domain.is_lees_edwards = true;
  model.integration.gravity.setZero();
  model.integration.time_step = 1e-3;
  model.neighbor.skin = 0.1;
  return model;
}

void add_disk(State& state, std::uint64_t id, double x, double y, double d) {
  ParticleState& p = state.particles;
  p.add_sphere(id, Eigen::Vector3d(x, y, 0), 0.5 * d, 1.0);
  p.mass.back() = std::numbers::pi / 4 * d * d;
  p.inv_inertia.back() = 8 / (p.mass.back() * d * d);
}

TEST(LeesEdwards, ValidationNeedsPeriodicXAndY) {
  Domain d;
  d.is_lees_edwards = true;
  d.is_periodic = {true, false, false};
  EXPECT_FALSE(d.validate().empty());
  d.is_periodic = {true, true, false};
  EXPECT_TRUE(d.validate().empty());
}

// A disk leaving through the top re-enters at the bottom displaced by -offset along x and
// with v_x reduced by the image velocity.
TEST(LeesEdwards, CrossingTheTopAppliesOffsetAndVelocityJump) {
  const double lx = 10, ly = 8, u = 0.8;
  Model model = sheared_box(lx, ly, 0);
  State state;
  add_disk(state, 0, 5.0, ly - 0.05, 1.0);
  state.particles.vx[0] = 0.3;
  state.particles.vy[0] = 0.5;
  state.lees_edwards.velocity = u;
  state.lees_edwards.offset = 3.0;
  Workspace ws(model, state);
  refresh(model, state, ws);  // wraps nothing yet: the disk is inside
  for (int s = 0; s < 400; ++s) step(model, state, ws);  // y passes ly after 0.1, list rebuilt after skin/2
  const double offset = state.lees_edwards.offset;
  // Lab-frame position of the particle: it moved 0.4 in time; now below, shifted.
  const ParticleState& p = state.particles;
  EXPECT_NEAR(p.y[0], ly - 0.05 + 0.5 * 0.4 - ly, 1e-9);
  EXPECT_NEAR(p.vx[0], 0.3 - u, 1e-12);
  EXPECT_NEAR(p.vy[0], 0.5, 1e-12);
  // x = 5 + 0.3 t_w - offset(t_w) at the wrap, then v_x - u: 1.8 whenever the wrap happened.
  EXPECT_NEAR(p.x[0], 1.8, 1e-9);
  EXPECT_NEAR(offset, std::remainder(3.0 + u * 0.4, lx), 1e-9);
}

// Equal disks on a square lattice under an affine simple shear v_x = gamma_dot (y - L_y/2):
// every disk sees the same neighbourhood, the boundary rows through the Lees-Edwards images
// included, so all keep the same velocity relative to the affine field and the same spin. A
// missing or wrong velocity jump or offset would load the boundary rows differently.
TEST(LeesEdwards, HomogeneousShearIsCarriedAcrossTheBoundary) {
  const int nx = 6, ny = 6;
  const double a = 0.999, gamma_dot = 0.05;  // lattice spacing: 1e-3 overlap, compressed
  const double lx = nx * a, ly = ny * a;
  Model model = sheared_box(lx, ly, 0);
  State state;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      add_disk(state, j * nx + i, (i + 0.5) * a, (j + 0.5) * a, 1.0);
      state.particles.vx.back() = gamma_dot * ((j + 0.5) * a - 0.5 * ly);
    }
  state.lees_edwards.velocity = gamma_dot * ly;
  Workspace ws(model, state);
  refresh(model, state, ws);
  // Checked while the rows slide over each other (the vertical contacts are loaded, the disks
  // spin up) and after they have parted.
  const ParticleState& p = state.particles;
  double spin_max = 0;
  for (int s = 1; s <= 3000; ++s) {
    ASSERT_FALSE(step(model, state, ws).failure.has_failed());
    if (s % 100 != 0) continue;
    for (std::size_t i = 0; i < p.size(); ++i) {
      spin_max = std::max(spin_max, std::abs(p.wz[i]));
      ASSERT_NEAR(p.vx[i] - gamma_dot * (p.y[i] - 0.5 * ly), 0.0, 1e-9) << "disk " << p.id[i] << ", step " << s;
      ASSERT_NEAR(p.vy[i], 0.0, 1e-9) << "disk " << p.id[i] << ", step " << s;
      ASSERT_NEAR(p.wz[i], p.wz[0], 1e-9) << "disk " << p.id[i] << ", step " << s;
    }
  }
  EXPECT_GT(spin_max, 1e-3) << "the contacts were loaded";
  EXPECT_GT(std::abs(state.lees_edwards.offset), 0.0);
}

// Cohesive, frictional, polydisperse disks sheared through the boundary: the contact forces
// sum to zero every step (Newton's third law holds across the images), so the momentum
// changes only by the jumps m u of disks crossing the boundary.
TEST(LeesEdwards, MomentumChangesOnlyByBoundaryCrossings) {
  const double lx = 12, ly = 12, gamma_dot = 0.2;
  Model model = sheared_box(lx, ly, 5);
  State state;
  std::mt19937_64 g(7);
  std::uniform_real_distribution<double> u(0, 1);
  int id = 0;
  for (int j = 0; j < 10; ++j)
    for (int i = 0; i < 10; ++i) {
      add_disk(state, id++, (i + 0.5) * 1.2, (j + 0.5) * 1.2, 0.8 + 0.35 * u(g));
      state.particles.vx.back() = gamma_dot * ((j + 0.5) * 1.2 - 0.5 * ly) + 0.2 * (u(g) - 0.5);
      state.particles.vy.back() = 1.0 * (u(g) - 0.5);
    }
  const double jump = gamma_dot * ly;
  state.lees_edwards.velocity = jump;
  Workspace ws(model, state);
  refresh(model, state, ws);
  const ParticleState& p = state.particles;
  auto momentum = [&] {
    Eigen::Vector2d m(0, 0);
    for (std::size_t i = 0; i < p.size(); ++i) m += p.mass[i] * Eigen::Vector2d(p.vx[i], p.vy[i]);
    return m;
  };
  const Eigen::Vector2d start = momentum();
  double crossing_sum = 0;
  std::size_t touching = 0;
  for (int s = 0; s < 4000; ++s) {
    // Stable ids: the list build may reorder the particles.
    std::vector<double> y_of_id(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) y_of_id[p.id[i]] = p.y[i];
    ASSERT_FALSE(step(model, state, ws).failure.has_failed());
    Eigen::Vector2d force(0, 0);
    double scale = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      force += Eigen::Vector2d(p.fx[i], p.fy[i]);
      scale += std::abs(p.fx[i]) + std::abs(p.fy[i]);
      const double dy = p.y[i] - y_of_id[p.id[i]];
      if (dy < -0.5 * ly) crossing_sum -= p.mass[i] * jump;  // left through the top
      if (dy > 0.5 * ly) crossing_sum += p.mass[i] * jump;   // through the bottom
    }
    EXPECT_LT(force.norm(), 1e-12 * (scale + 1)) << "step " << s;
  }
  for (const auto& h : state.contacts.history) touching += h.is_touching;
  EXPECT_GT(touching, 20u);
  EXPECT_NE(crossing_sum, 0.0) << "some disks crossed the boundary";
  const Eigen::Vector2d change = momentum() - start;
  EXPECT_NEAR(change.x(), crossing_sum, 1e-10 * std::abs(crossing_sum));
  EXPECT_NEAR(change.y(), 0.0, 1e-10);
}

// Pairs within r_i + r_j + skin at the nearest Lees-Edwards image, by brute force: the partner
// row at +-L_y is displaced by +-offset along x.
std::set<std::pair<std::uint64_t, std::uint64_t>> sheared_pairs(const Model& model, const State& state) {
  const ParticleState& p = state.particles;
  const Eigen::Vector3d length = model.domain.length();
  std::set<std::pair<std::uint64_t, std::uint64_t>> pairs;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j)
      for (int sy = -1; sy <= 1; ++sy) {
        const double dy = p.y[i] - p.y[j] - sy * length.y();
        double dx = p.x[i] - p.x[j] - sy * state.lees_edwards.offset;
        dx -= length.x() * std::nearbyint(dx / length.x());
        const double cut = p.radius[i] + p.radius[j] + model.neighbor.skin;
        if (dx * dx + dy * dy < cut * cut) pairs.insert({std::min(p.id[i], p.id[j]), std::max(p.id[i], p.id[j])});
      }
  return pairs;
}

// A sheared cell whose height control has squeezed it to fewer than three grid cells (L_y
// between two and three cutoffs, as the caking cell's L_y ~ 5 <d>), and one also narrow in x:
// every pair across the boundary is listed, once. Two cells in y used to skip the boundary
// (the 16 x 5.5 <d> caking cell's disks then passed through each other), two in x listed the
// partners across it twice.
TEST(LeesEdwards, ANarrowSheetListsEveryPairAcrossTheBoundaryOnce) {
  const double cutoff = 1.5 + 0.1;  // d_max + skin
  for (const double lx : {2.5 * cutoff, 10.0}) {
    Model model = sheared_box(lx, 2.5 * cutoff, 0);
    State state;
    std::mt19937_64 g(5);
    std::uniform_real_distribution<double> u(0, 1);
    for (std::uint64_t k = 0; k < 60; ++k) add_disk(state, 2 * k + 1, u(g) * lx, u(g) * 2.5 * cutoff, 0.5 + u(g));
    Workspace ws(model, state);
    for (const double offset : {0.0, 0.3 * lx, -0.45 * lx, 0.49 * lx}) {
      state.lees_edwards.offset = offset;
      build_contact_list(model, state, ws);
      std::set<std::pair<std::uint64_t, std::uint64_t>> pairs;
      const ParticleState& p = state.particles;
      for (std::size_t i = 0; i < p.size(); ++i)
        for (std::uint32_t k = state.contacts.offsets[i]; k < state.contacts.offsets[i + 1]; ++k)
          EXPECT_TRUE(pairs.insert({p.id[i], p.id[state.contacts.partner[k]]}).second)
              << "pair listed twice, L_x " << lx << ", offset " << offset;
      EXPECT_EQ(pairs, sheared_pairs(model, state)) << "L_x " << lx << ", offset " << offset;
    }
  }
}

// Below two cutoffs a disk would meet two images of one partner: the build says so.
TEST(LeesEdwards, ASheetSqueezedBelowTwoCutoffsIsRefused) {
  Model model = sheared_box(10, 4, 0);
  State state;
  add_disk(state, 1, 1, 1, 1.5);
  add_disk(state, 2, 5, 3, 0.5);
  Workspace ws(model, state);
  build_contact_list(model, state, ws);
  model.domain.hi.y() = 3;  // squeezed: 2 (1.5 + 0.1) = 3.2
  EXPECT_THROW(build_contact_list(model, state, ws), std::runtime_error);
}

}  // namespace
}  // namespace vmst::dem
