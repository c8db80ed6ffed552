// Handedness and pixel-centre conventions (documented in geometry.h), checked with an
// asymmetric phantom: one sphere on each positive axis, each of its own size.
#include <gtest/gtest.h>

#include <cmath>

#include "vmst/xray/project.h"
#include "vmst/xray/reconstruct.h"

namespace vmst::xray {
namespace {

constexpr int kSize = 96;

ScanParams scan(Beam beam) {
  ScanParams p;
  p.beam = beam;
  p.detector_columns = p.detector_rows = kSize;
  p.binning = 1;
  p.detector_pixel_pitch = 2.64e-6;
  p.view_count = beam == Beam::cone ? 240 : 120;
  p.angle_range = beam == Beam::cone ? 2 * M_PI : M_PI;
  return p;
}

// Spheres at +x (big), +y (middle), +z (small); distances in object pixels.
Scene asymmetric(double pixel) {
  Scene scene;
  scene.materials.push_back({"glass", "Glass, Pyrex", 2230, 220});
  scene.spheres.push_back({20 * pixel, 0, 0, 7 * pixel, 0, 0});
  scene.spheres.push_back({0, 12 * pixel, 0, 5 * pixel, 0, 0});
  scene.spheres.push_back({0, 0, 22 * pixel, 4 * pixel, 0, 0});
  return scene;
}

class Conventions : public testing::TestWithParam<Beam> {};

TEST_P(Conventions, ProjectionsShowTheSampleAsTheCameraSeesIt) {
  const ScanParams params = scan(GetParam());
  ScanParams two_views = params;
  two_views.view_count = 4;  // angles 0, pi/2, pi, 3 pi/2 (cone) or 0, pi/4, ... (parallel)
  two_views.angle_range = 2 * M_PI;
  const ScanGeometry g = make_geometry(two_views);
  // Object pixels at the axis map onto detector pixels (object_pixel_size = pixel / M).
  const double pixel = params.object_pixel_size();
  const Scene scene = asymmetric(pixel);
  Projector projector(scene, g, {.supersampling = 1});
  std::vector<float> p(kSize * kSize);
  const double centre = 0.5 * (kSize - 1);
  auto at = [&](double i, double j) { return p[int(std::lround(j)) * kSize + int(std::lround(i))]; };
  // Angle 0: +x to the right of the centre column, +z above the centre row (row 0 at the top).
  projector.path_lengths(0, p);
  EXPECT_GT(at(centre + 20, centre), 13 * pixel);
  EXPECT_EQ(at(centre - 20, centre), 0.0f);
  EXPECT_GT(at(centre, centre - 22), 6 * pixel);
  EXPECT_EQ(at(centre, centre + 22), 0.0f);
  // Angle pi/2: the stage turned +x towards +y (counter-clockwise from above): the +y sphere
  // now sits at -x of the lab, left of the centre; the +x sphere lies on the central ray.
  projector.path_lengths(1, p);
  EXPECT_GT(at(centre - 12, centre), 9 * pixel);
  EXPECT_EQ(at(centre + 12, centre), 0.0f);
  EXPECT_GT(at(centre, centre), 13 * pixel);  // through the +x sphere's diameter
}

TEST_P(Conventions, ReconstructionIsNeitherMirroredNorRotated) {
  const ScanParams params = scan(GetParam());
  const ScanGeometry g = make_geometry(params);
  const double pixel = params.object_pixel_size();
  const Scene scene = asymmetric(pixel);
  Projector projector(scene, g, {.supersampling = 2});
  const std::size_t frame = std::size_t(kSize) * kSize;
  std::vector<float> p(frame * g.view_count());
  for (int k = 0; k < g.view_count(); ++k)
    projector.path_lengths(k, std::span<float>(p.data() + k * frame, frame));
  for (float& value : p) value *= 220.0f;
  ReconParams recon;
  recon.volume = {64, 64, 64, pixel, Vec3::Zero()};
  const std::vector<float> f = reconstruct_volume(g, recon, p);
  // Voxel centres fall on sphere centres: index = 31.5 + offset in pixels.
  auto at = [&](double x, double y, double z) {
    auto index = [](double v) { return int(std::lround(31.5 + v)); };
    return f[(std::size_t(index(z)) * 64 + index(y)) * 64 + index(x)];
  };
  EXPECT_NEAR(at(20, 0, 0), 220, 15);
  EXPECT_NEAR(at(0, 12, 0), 220, 15);
  EXPECT_NEAR(at(0, 0, 22), 220, 25);
  for (auto [x, y, z] : {std::array{-20., 0., 0.}, {0., -12., 0.}, {0., 0., -22.}, {0., 20., 0.}, {0., -20., 0.},
                          {-12., 0., 0.}, {0., 0., 12.}, {0., 22., 0.}, {20., 0., 22.}})
    EXPECT_NEAR(at(x, y, z), 0, 10) << x << "," << y << "," << z;
}

INSTANTIATE_TEST_SUITE_P(Beams, Conventions, testing::Values(Beam::parallel, Beam::cone));

TEST(Geometry, ProjectionMatrixPutsTheAxisAtItsOffsetColumn) {
  ScanParams params = scan(Beam::cone);
  params.axis_offset = 3.5 * params.object_pixel_size();
  const ScanGeometry g = make_geometry(params);
  for (int k : {0, 17, 100}) {
    const Eigen::Vector2d ij = g.projection(k)(Vec3(0, 0, 0));
    EXPECT_NEAR(ij.x(), 0.5 * (kSize - 1) + 3.5, 1e-9);
    EXPECT_NEAR(ij.y(), 0.5 * (kSize - 1), 1e-9);
  }
  ScanParams bad;
  bad.binning = 3;  // 2048 is no multiple of 3
  const auto problems = bad.validate();
  EXPECT_FALSE(problems.empty());
}

}  // namespace
}  // namespace vmst::xray
