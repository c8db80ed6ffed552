// The offscreen renderer on its own: a sphere appears where the camera's projection puts it, with
// the projected size, background everywhere else; the nearer of two spheres hides the farther;
// a framed cylinder fits the image; bad cameras are refused with every problem named.
#include "vmst/instrument/report/render.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

// Mesa's OSMesa keeps every framebuffer it made in its own list, for reuse, and never frees it:
// LeakSanitizer (debug builds) reports those few kB at exit. They are the library's, not ours.
extern "C" const char* __lsan_default_suppressions() { return "leak:libOSMesa.so\n"; }

namespace vmst::instrument::report {
namespace {

bool is_background(const Image& image, int column, int row) {
  const auto p = image.at(column, row);
  return p[0] == 255 && p[1] == 255 && p[2] == 255;
}

// Red-dominated: the sphere's colour, shaded.
bool is_red(const Image& image, int column, int row) {
  const auto p = image.at(column, row);
  return p[0] > 60 && p[0] > p[1] + 40 && p[0] > p[2] + 40;
}

Camera oblique_camera() {
  Camera camera;
  camera.eye = {0.8, -2.5, 1.2};
  camera.target = {0, 0, 0};
  camera.fov_y = 40 * std::numbers::pi / 180;
  camera.near = 0.5, camera.far = 6;
  camera.width = 240, camera.height = 180;
  return camera;
}

TEST(ReportRender, SphereAppearsWhereTheProjectionSaysAndNowhereElse) {
  const Camera camera = oblique_camera();
  const Vec3 centre{0.35, 0.2, -0.15};
  const double r = 0.12;
  Scene3d scene;
  scene.spheres.add(centre, r, {0.9f, 0.1f, 0.1f});
  const Image image = render(scene, camera);
  ASSERT_EQ(image.width, 240);
  ASSERT_EQ(image.height, 180);

  const ImagePoint c = project(camera, centre);
  ASSERT_TRUE(c.visible);
  // The sphere's apparent radius: its silhouette subtends asin(r / distance) from the eye.
  const Vec3 d{centre[0] - camera.eye[0], centre[1] - camera.eye[1], centre[2] - camera.eye[2]};
  const double distance = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  const double focal = 0.5 * camera.height / std::tan(0.5 * camera.fov_y);
  const double r_px = focal * std::tan(std::asin(r / distance));
  ASSERT_GT(r_px, 8) << "the test needs a sphere of several pixels";

  EXPECT_TRUE(is_red(image, int(c.column), int(c.row)));
  int inside = 0, outside = 0, total = 0;
  for (int k = 0; k < 16; ++k) {
    const double a = 2 * std::numbers::pi * k / 16;
    inside += is_red(image, int(c.column + 0.75 * r_px * std::cos(a)), int(c.row + 0.75 * r_px * std::sin(a)));
    outside += is_background(image, int(c.column + 1.35 * r_px * std::cos(a)), int(c.row + 1.35 * r_px * std::sin(a)));
    ++total;
  }
  EXPECT_EQ(inside, total);
  EXPECT_EQ(outside, total);

  // Every pixel is either near the projected disc or background.
  int stray = 0;
  for (int row = 0; row < image.height; ++row)
    for (int col = 0; col < image.width; ++col)
      if (!is_background(image, col, row) && std::hypot(col + 0.5 - c.column, row + 0.5 - c.row) > 1.25 * r_px)
        ++stray;
  EXPECT_EQ(stray, 0);
}

TEST(ReportRender, TheNearerSphereHidesTheFartherAndLinesAndBandsDraw) {
  Camera camera;
  camera.eye = {0, -3, 0}, camera.target = {0, 0, 0};
  camera.near = 0.5, camera.far = 6, camera.width = camera.height = 120;
  Scene3d scene;
  // Seen from the eye, the far blue sphere subtends 0.15 rad and the near red one 0.075 rad.
  scene.spheres.add({0, 1, 0}, 0.6, {0.1f, 0.1f, 0.9f});
  scene.spheres.add({0, -1, 0}, 0.15, {0.9f, 0.1f, 0.1f});
  const Image image = render(scene, camera);
  EXPECT_TRUE(is_red(image, 60, 60));
  const ImagePoint far_edge = project(camera, {0.45, 1, 0});  // 0.11 rad: beyond the red disc, on the blue one
  const auto p = image.at(int(far_edge.column), 60);
  EXPECT_GT(p[2], p[0] + 40) << "blue sphere visible beside the nearer red one";

  // A green line across the empty top of the image, a translucent band tinting the background.
  Scene3d marks;
  marks.lines.push_back({{-1, 0, 0.6}, {1, 0, 0.6}, {0, 0.8f, 0}});
  marks.bands.push_back({0.5, -0.1, 0.1, {0, 0, 1}, 0.5f});
  const Image m = render(marks, camera);
  const ImagePoint on_line = project(camera, {0, 0, 0.6});
  ASSERT_TRUE(on_line.visible);
  int greenest = -255;  // the line is 1.5 pixels wide: the best of the three rows about it
  for (int dr = -1; dr <= 1; ++dr) {
    const auto g = m.at(int(on_line.column), int(on_line.row) + dr);
    greenest = std::max(greenest, int(g[1]) - int(g[0]));
  }
  EXPECT_GT(greenest, 60);
  // The centre of the view sees the band's front and back walls, each blending half blue over
  // what lies behind: white becomes 255 (1 - 0.5)^2 = 64 in red and green.
  const auto b = m.at(60, 60);
  EXPECT_NEAR(b[0], 64, 3);
  EXPECT_NEAR(b[1], 64, 3);
  EXPECT_NEAR(b[2], 255, 2);
  EXPECT_TRUE(is_background(m, 5, 5));
}

TEST(ReportRender, FramedCylinderFillsTheViewWithItsMargins) {
  const double radius = 2e-4, z0 = -4e-4, z1 = 5e-4;
  const Camera camera = frame_cylinder(radius, z0, z1, -1.9, 0.35, 300, 420);
  EXPECT_TRUE(camera.validate().empty());
  double lo_c = 1e9, hi_c = -1e9, lo_r = 1e9, hi_r = -1e9;
  for (int k = 0; k < 256; ++k) {
    const double phi = 2 * std::numbers::pi * k / 256;
    for (double z : {z0, z1}) {
      const ImagePoint p = project(camera, {radius * std::cos(phi), radius * std::sin(phi), z});
      ASSERT_TRUE(p.visible);
      lo_c = std::min(lo_c, p.column), hi_c = std::max(hi_c, p.column);
      lo_r = std::min(lo_r, p.row), hi_r = std::max(hi_r, p.row);
    }
  }
  // Inside the 5 % margins, and touching one pair of them (the fit is tight in one direction).
  EXPECT_GE(lo_c, 0.05 * 300 - 0.5);
  EXPECT_LE(hi_c, 0.95 * 300 + 0.5);
  EXPECT_GE(lo_r, 0.05 * 420 - 0.5);
  EXPECT_LE(hi_r, 0.95 * 420 + 0.5);
  EXPECT_TRUE(lo_c < 0.05 * 300 + 2 || hi_c > 0.95 * 300 - 2 || lo_r < 0.05 * 420 + 2 || hi_r > 0.95 * 420 - 2);

  // The outline's silhouette lines graze the wall: the whole wall projects onto one side of each.
  const auto outline = cylinder_outline(radius, z0, z1, camera, {0, 0, 0});
  ASSERT_EQ(outline.size(), 2u * 96 + 2);
  for (std::size_t k = outline.size() - 2; k < outline.size(); ++k) {
    const ImagePoint a = project(camera, outline[k].a), b = project(camera, outline[k].b);
    const double nx = b.row - a.row, ny = a.column - b.column, norm = std::hypot(nx, ny);
    double lo = 1e9, hi = -1e9;
    for (int j = 0; j < 512; ++j)
      for (int h = 0; h <= 8; ++h) {
        const double phi = 2 * std::numbers::pi * j / 512, z = z0 + (z1 - z0) * h / 8;
        const ImagePoint p = project(camera, {radius * std::cos(phi), radius * std::sin(phi), z});
        const double side = ((p.column - a.column) * nx + (p.row - a.row) * ny) / norm;
        lo = std::min(lo, side), hi = std::max(hi, side);
      }
    EXPECT_LT(std::min(-lo, hi), 0.05) << "wall points on both sides of silhouette line " << k;
    EXPECT_GT(std::max(-lo, hi), 50) << "the wall lies beside the line";
  }
}

TEST(ReportRender, BadCamerasAreRefusedWithEveryProblem) {
  Camera camera;
  camera.width = 0;
  camera.near = 2, camera.far = 1;
  camera.eye = camera.target;
  const auto problems = camera.validate();
  EXPECT_EQ(problems.size(), 3u);
  EXPECT_THROW(render({}, camera), std::invalid_argument);
  Camera fine;
  RenderParams params;
  params.supersample = 0;
  EXPECT_THROW(render({}, fine, params), std::invalid_argument);
  Scene3d ragged;
  ragged.spheres.x = {0};
  EXPECT_THROW(render(ragged, fine), std::invalid_argument);
}

}  // namespace
}  // namespace vmst::instrument::report
