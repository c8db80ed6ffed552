// The analytic projector against closed forms: chords through a sphere, conservation of the
// projected volume, shells, tubes and pistons.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "vmst/xray/project.h"

namespace vmst::xray {
namespace {

ScanParams small_scan(Beam beam) {
  ScanParams p;
  p.beam = beam;
  p.detector_columns = 96;
  p.detector_rows = 80;
  p.binning = 1;
  p.detector_pixel_pitch = 2.64e-6;
  p.view_count = 8;
  return p;
}

Scene one_sphere(double x, double y, double z, double r, double inner = 0) {
  Scene scene;
  scene.materials.push_back({"glass", "Glass, Pyrex", 2230, 220});
  scene.spheres.push_back({x, y, z, r, inner, 0});
  return scene;
}

// Distance between the ray through pixel (i, j) and the point c.
double ray_distance(const ScanGeometry& g, int view, double i, double j, const Vec3& c) {
  const View& v = g.views[view];
  const Vec3 p = v.origin + i * v.u + j * v.v;
  const Vec3 d = g.beam == Beam::cone ? Vec3((p - v.source).normalized()) : v.direction;
  const Vec3 a = g.beam == Beam::cone ? v.source : p;
  return (c - a).cross(d).norm();
}

class SphereChord : public testing::TestWithParam<Beam> {};

TEST_P(SphereChord, EqualsTwoSqrtRSquaredMinusSSquared) {
  const ScanGeometry g = make_geometry(small_scan(GetParam()));
  const double r = 40e-6;
  const Vec3 c(13e-6, -21e-6, 9e-6);
  const Scene scene = one_sphere(c.x(), c.y(), c.z(), r);
  Projector projector(scene, g, {.supersampling = 1});
  std::vector<float> paths(g.rows * g.columns);
  int checked = 0;
  for (int view : {0, 3, 5}) {
    projector.path_lengths(view, paths);
    for (int j = 0; j < g.rows; ++j)
      for (int i = 0; i < g.columns; ++i) {
        const double s = ray_distance(g, view, i, j, c);
        const double expected = s < r ? 2 * std::sqrt(r * r - s * s) : 0.0;
        // Float round-off: the kernel works in float, so compare (chord/2)^2 = r^2 - s^2, whose
        // error is a few float epsilons of r^2 (the chord itself is ill-conditioned at the rim).
        const double half = 0.5 * paths[j * g.columns + i];
        ASSERT_NEAR(half * half, 0.25 * expected * expected, 1e-6 * r * r)
            << "view " << view << " pixel " << i << "," << j;
        checked += expected > 0;
      }
  }
  EXPECT_GT(checked, 3 * 400);  // the footprint really covered many pixels
}

TEST_P(SphereChord, SupersampledSumIsTheVolume) {
  const ScanParams params = small_scan(GetParam());
  const ScanGeometry g = make_geometry(params);
  const double r = 23.3e-6;
  const Vec3 c(4.1e-6, 7.7e-6, -3.3e-6);
  const Scene scene = one_sphere(c.x(), c.y(), c.z(), r);
  Projector projector(scene, g, {.supersampling = 8});
  std::vector<float> paths(g.rows * g.columns);
  projector.path_lengths(2, paths);
  const double sum = std::accumulate(paths.begin(), paths.end(), 0.0);
  // Detector-plane pixel area; in cone beam the sphere's shadow is magnified by SDD / depth.
  const View& v = g.views[2];
  double magnification = 1;
  if (GetParam() == Beam::cone) {
    const double depth = (c - v.source).dot((v.origin - v.source).normalized());
    magnification = g.source_detector_distance(2) / depth;
  }
  const double pixel_area = v.u.norm() * v.v.norm();
  const double volume = 4.0 / 3.0 * M_PI * r * r * r;
  // Cone beam: the path is longer by the ray obliquity, ~ 1 + (angle^2)/2 < 1e-4 here.
  EXPECT_NEAR(sum * pixel_area / (magnification * magnification), volume, 1e-3 * volume);
}

TEST_P(SphereChord, HollowSphereIsTheDifferenceOfTwoSpheres) {
  const ScanGeometry g = make_geometry(small_scan(GetParam()));
  const Scene hollow = one_sphere(0, 0, 0, 30e-6, 20e-6), outer = one_sphere(0, 0, 0, 30e-6),
              inner = one_sphere(0, 0, 0, 20e-6);
  std::vector<float> a(g.rows * g.columns), b(a.size()), c(a.size());
  Projector(hollow, g, {.supersampling = 2}).path_lengths(1, a);
  Projector(outer, g, {.supersampling = 2}).path_lengths(1, b);
  Projector(inner, g, {.supersampling = 2}).path_lengths(1, c);
  for (std::size_t k = 0; k < a.size(); ++k) ASSERT_NEAR(a[k], b[k] - c[k], 1e-10);
  EXPECT_GT(*std::max_element(b.begin(), b.end()) - *std::max_element(a.begin(), a.end()), 10e-6);
}

INSTANTIATE_TEST_SUITE_P(Beams, SphereChord, testing::Values(Beam::parallel, Beam::cone));

TEST(TubeChord, ParallelBeamMatchesTheShellChord) {
  ScanParams params = small_scan(Beam::parallel);
  const ScanGeometry g = make_geometry(params);
  Scene scene;
  scene.materials.push_back({"glass", "Glass, Pyrex", 2230, 220});
  const double r_in = 80e-6, r_out = 100e-6;
  scene.tubes.push_back({0, 0, r_in, r_out, -50e-6, 60e-6, 0});
  std::vector<float> paths(g.rows * g.columns);
  Projector(scene, g, {.supersampling = 1}).path_lengths(3, paths);
  auto chord = [](double r, double s) { return s < r ? 2 * std::sqrt(r * r - s * s) : 0.0; };
  const double pixel = params.pixel_size();
  for (int j = 0; j < g.rows; ++j) {
    const double z = -(j - 0.5 * (g.rows - 1)) * pixel;
    for (int i = 0; i < g.columns; ++i) {
      const double s = std::abs((i - 0.5 * (g.columns - 1)) * pixel);
      const double expected = z > -50e-6 && z < 60e-6 ? chord(r_out, s) - chord(r_in, s) : 0.0;
      ASSERT_NEAR(paths[j * g.columns + i], expected, 2e-7 * expected + 1e-12) << i << "," << j;
    }
  }
}

// A PEEK piston of 100 um radius, its face at z = -20 um, vanes 30 um high.
Piston vane_piston(int vane_count, double vane_thickness) {
  Piston piston;
  piston.radius = 100e-6;
  piston.z_min = -100e-6;
  piston.z_max = -20e-6;
  piston.vane_count = vane_count;
  piston.vane_height = 30e-6;
  piston.vane_thickness = vane_thickness;
  return piston;
}

// Path lengths of view 0 through the scene of one piston.
std::vector<float> piston_paths(const ScanGeometry& g, const Piston& piston) {
  Scene scene;
  scene.materials.push_back({"PEEK", "C19H12O3", 1320, 41});
  scene.pistons.push_back(piston);
  std::vector<float> paths(g.rows * g.columns);
  Projector(scene, g, {.supersampling = 1}).path_lengths(0, paths);
  return paths;
}

TEST(PistonChord, VanesAddTheirPlateThickness) {
  ScanParams params = small_scan(Beam::parallel);
  const ScanGeometry g = make_geometry(params);
  // Two vanes (a plate through the axis) along x at view 0: a ray along +y through a pixel
  // above the face crosses the plate's thickness if it is within the radius.
  const Piston piston = vane_piston(2, 10e-6);
  const std::vector<float> paths = piston_paths(g, piston);
  const double pixel = params.pixel_size();
  for (int j = 0; j < g.rows; ++j) {
    const double z = -(j - 0.5 * (g.rows - 1)) * pixel;
    for (int i = 0; i < g.columns; ++i) {
      const double x = (i - 0.5 * (g.columns - 1)) * pixel;
      const double body = std::abs(x) < piston.radius ? 2 * std::sqrt(piston.radius * piston.radius - x * x) : 0.0;
      double expected = 0;
      if (z > piston.z_min && z < piston.z_max) expected = body;
      if (z > piston.z_max && z < piston.z_max + piston.vane_height && std::abs(x) < piston.radius)
        expected = std::min(piston.vane_thickness, body);
      ASSERT_NEAR(paths[j * g.columns + i], expected, 2e-7 * expected + 1e-12) << i << "," << j;
    }
  }
}

TEST(PistonChord, APointedVaneIsDrawnToItsOutline) {
  ScanParams params = small_scan(Beam::parallel);
  const ScanGeometry g = make_geometry(params);
  // One vane from r = 20 um to its tip at 90 um (the piston reaches 100 um), 20 um thick, its
  // point 10 um long (a 90-degree edge). At view 0 rays run along +y through x: along x the
  // chord is the vane's local width, 2 h min(1, (tip - x) / L) on [inner, tip]; turned to +y
  // it is the vane's length at |t| = |x|, tip - L |x| / h - inner for |x| <= h.
  Piston piston = vane_piston(1, 20e-6);
  piston.vane_inner_radius = 20e-6, piston.vane_tip_radius = 90e-6, piston.vane_point_length = 10e-6;
  const double h = 0.5 * piston.vane_thickness, tip = piston.vane_tip_radius, point = piston.vane_point_length;
  const double inner = piston.vane_inner_radius;
  const double pixel = params.pixel_size();
  for (const bool is_along_x : {true, false}) {
    piston.angle = is_along_x ? 0 : M_PI / 2;
    const std::vector<float> paths = piston_paths(g, piston);
    int on_vane = 0;
    for (int j = 0; j < g.rows; ++j) {
      const double z = -(j - 0.5 * (g.rows - 1)) * pixel;
      if (!(z > piston.z_max && z < piston.z_max + piston.vane_height)) continue;
      for (int i = 0; i < g.columns; ++i) {
        const double x = (i - 0.5 * (g.columns - 1)) * pixel;
        double expected = 0;
        if (is_along_x && x >= inner && x <= tip) expected = 2 * h * std::min(1.0, (tip - x) / point);
        if (!is_along_x && std::abs(x) <= h) expected = tip - point * std::abs(x) / h - inner;
        on_vane += expected > 0;
        ASSERT_NEAR(paths[j * g.columns + i], expected, 2e-7 * expected + 1e-12) << is_along_x << " " << i << "," << j;
      }
    }
    EXPECT_GT(on_vane, 20);  // the vane is in view
  }
}

}  // namespace
}  // namespace vmst::xray
