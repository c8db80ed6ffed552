// Image-based local shear deformation (eqs. 1-3) on rendered packings turned by known amounts.
#include <gtest/gtest.h>

#include <algorithm>

#include "vmst/analysis/shear.h"
#include "vmst/analysis/synthetic.h"

namespace vmst::analysis {
namespace {

constexpr double kVoxel = 2.2e-6, kD = 14.0;
constexpr double kCentre = 49.5, kRadius = 46.0;  // cylinder in a 100 x 100 slice [voxels]

// The packing, each particle turned about the cylinder axis by angle(r) and lifted by h.
template <typename Angle>
std::vector<synthetic::Sphere> moved(std::vector<synthetic::Sphere> s, Angle angle, double h) {
  for (auto& p : s) {
    const double dx = p.x - kCentre, dy = p.y - kCentre, a = angle(std::hypot(dx, dy));
    p.x = kCentre + std::cos(a) * dx - std::sin(a) * dy;
    p.y = kCentre + std::sin(a) * dx + std::cos(a) * dy;
    p.z += h;
  }
  return s;
}

class LocalShear : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto s = synthetic::pack_cylinder(kRadius, 56, kD, 0.5, 61);
    for (auto& p : s) p.x += kCentre, p.y += kCentre, p.z += 2;
    spheres_ = s;
  }
  static Volume image(const std::vector<synthetic::Sphere>& s, std::uint64_t seed) {
    synthetic::Imaging im;
    im.seed = seed;
    return synthetic::render(s, {100, 100, 64}, kVoxel, im);
  }
  static inline std::vector<synthetic::Sphere> spheres_;
};

// Two zones, each its own rigid motion: the inner five rings (half the area, r < R / sqrt 2)
// turn 1.0 deg and stay, the outer five turn 2.5 deg and rise 2 voxels. No particle straddles
// the zone boundary, so every ring's true motion is exact.
TEST(LocalShear2D, RingsRecoverTheirOwnRotationAndShift) {
  constexpr double kC = 63.5, kR = 60.0;
  const double boundary = kR / std::sqrt(2.0);
  auto s = synthetic::pack_cylinder(kR, 44, kD, 0.5, 71);
  std::vector<synthetic::Sphere> a_spheres, b_spheres;
  for (auto p : s) {
    const double r = std::hypot(p.x, p.y);
    if (r > boundary - 0.5 * kD - 1 && r < boundary + 0.5 * kD + 1) continue;
    const bool outer = r > boundary;
    p.x += kC, p.y += kC, p.z += 2;
    a_spheres.push_back(p);
    const double a = (outer ? 2.5 : 1.0) * kDegree, dx = p.x - kC, dy = p.y - kC;
    p.x = kC + std::cos(a) * dx - std::sin(a) * dy;
    p.y = kC + std::sin(a) * dx + std::cos(a) * dy;
    p.z += outer ? 2.0 : 0.0;
    b_spheres.push_back(p);
  }
  synthetic::Imaging im;
  im.seed = 1;
  const Volume a = synthetic::render(a_spheres, {128, 128, 50}, kVoxel, im);
  im.seed = 2;
  const Volume b = synthetic::render(b_spheres, {128, 128, 50}, kVoxel, im);
  ShearDeformationParams p;
  p.applied_angle = 2.5 * kDegree;
  p.radius = kR * kVoxel;
  p.z_step = 4;
  const LocalShearDeformation f = local_shear_2d(a, b, p, 2.0 * kVoxel);
  ASSERT_EQ(f.rings(), 10u);
  int checked = 0;
  double worst = 0, worst_shift = 0;
  for (std::size_t z = 0; z < f.z.size(); ++z) {
    const double height = f.z[z] / kVoxel;
    if (height < 10 || height > 38) continue;  // slices that see the packing in both tomograms
    // Checked: rings 1-3 and 6-9. Rings 4 and 5 lie in the particle-free gap between the zones
    // (nothing to correlate); ring 0 (r < R / sqrt 10 = 19 voxels) moves less than 0.33 voxel
    // per degree, so 0.1 deg there would need 0.03 voxel registration (it is reported, and
    // checked to 0.3 deg).
    for (std::size_t i = 0; i < f.rings(); ++i) {
      const bool outer = i >= 5;
      if (i == 4 || i == 5) continue;
      const double angle = (outer ? 2.5 : 1.0) * kDegree, shift = (outer ? 2.0 : 0.0) * kVoxel;
      if (i == 0) {
        EXPECT_NEAR(f.angle[z * 10 + i], angle, 0.3 * kDegree) << "z " << height;
        continue;
      }
      worst = std::max(worst, std::abs(f.angle[z * 10 + i] - angle) / kDegree);
      worst_shift = std::max(worst_shift, std::abs(f.shift[z * 10 + i] - shift) / kVoxel);
      EXPECT_NEAR(f.angle[z * 10 + i], angle, 0.1 * kDegree) << "z " << height << " ring " << i;
      EXPECT_NEAR(f.shift[z * 10 + i], shift, 0.5 * kVoxel) << "z " << height << " ring " << i;
      ++checked;
    }
  }
  std::printf("2D local shear: worst ring error %.3f deg, %.2f voxel over %d ring-slices\n", worst,
              worst_shift, checked);
  EXPECT_GE(checked, 40);
}

TEST_F(LocalShear, OneDimensionalAngleAndPistonRotation) {
  const double turn = 1.37 * kDegree;
  const Volume a = image(spheres_, 3), b = image(moved(
                                                     spheres_, [&](double) { return turn; }, 0.0),
                                                 4);
  ShearDeformationParams p;
  p.applied_angle = 1.5 * kDegree;
  p.radius = kRadius * kVoxel;
  p.z_step = 8;
  const LocalShearDeformation f = local_shear_1d(a, b, p);
  for (std::size_t s = 0; s < f.z.size(); ++s) {
    const double z = f.z[s] / kVoxel;
    if (z < 6 || z > 56) continue;
    EXPECT_NEAR(f.angle[s], turn, 0.1 * kDegree) << "z " << z;
    EXPECT_EQ(f.shift[s], 0.0);
  }
  // The piston method correlates a slab at 0.01 deg resolution.
  p.resolution = 0.01 * kDegree;
  EXPECT_NEAR(piston_rotation(a, b, 20, 30, p), turn, 0.01 * kDegree);
}

}  // namespace
}  // namespace vmst::analysis
