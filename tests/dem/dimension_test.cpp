// The dimension flag: a 2D domain keeps disks in their plane (the 2D cells of issue 8).
#include <gtest/gtest.h>

#include <random>

#include "dem_test_support.h"

namespace vmst::dem {
namespace {

TEST(Dimension, TwoDimensionalRunsStayInThePlaneAndConserveMomentum) {
  Model model = testing::box_model(testing::hertz_laws(1e7, 0.3, contact::FrictionParams{.k_t = 10, .k_r = 10, .k_o = 10}),
                                   300e-6, true, 2e-8);
  model.domain.dimension = 2;
  model.domain.is_periodic = {true, true, false};
  model.domain.lo.z() = -50e-6;
  model.domain.hi.z() = 50e-6;
  State state;
  std::mt19937_64 g(3);
  std::uniform_real_distribution<double> u(0, 1);
  for (int k = 0; k < 81; ++k) {
    state.particles.add_sphere(k, Eigen::Vector3d((k % 9 + 0.5) * 300e-6 / 9, (k / 9 + 0.5) * 300e-6 / 9, 0),
                               15e-6 + 2e-6 * u(g), 2500);
    state.particles.vx.back() = 0.5 * (u(g) - 0.5);
    state.particles.vy.back() = 0.5 * (u(g) - 0.5);
    state.particles.vz.back() = 0.1;  // removed by the first kick
    state.particles.wx.back() = 100;  // likewise
  }
  Eigen::Vector3d momentum = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < state.particles.size(); ++i)
    momentum += state.particles.mass[i] * Eigen::Vector3d(state.particles.vx[i], state.particles.vy[i], 0);
  Workspace ws(model, state);
  refresh(model, state, ws);
  const RunReport r = run(model, state, ws, 3000);
  ASSERT_FALSE(r.failure.has_failed()) << r.failure.message();
  Eigen::Vector3d after = Eigen::Vector3d::Zero();
  std::size_t touching = 0;
  for (const auto& h : state.contacts.history) touching += h.is_touching;
  for (std::size_t i = 0; i < state.particles.size(); ++i) {
    EXPECT_EQ(state.particles.z[i], 0.0);
    EXPECT_EQ(state.particles.vz[i], 0.0);
    EXPECT_EQ(state.particles.wx[i], 0.0);
    EXPECT_EQ(state.particles.wy[i], 0.0);
    after += state.particles.mass[i] * testing::velocity(state.particles, i);
  }
  EXPECT_GT(r.rebuilds + static_cast<std::int64_t>(touching), 0) << "the disks met";
  EXPECT_LT((after - momentum).norm(), 1e-12 * momentum.norm() + 1e-25);
}

}  // namespace
}  // namespace vmst::dem
