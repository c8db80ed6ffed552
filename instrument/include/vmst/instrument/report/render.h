// Offscreen 3D views of a packing (OSMesa, legacy OpenGL, no display and no GPU): shaded spheres
// with one colour each, line segments (the capillary outline) and translucent cylindrical bands
// (the shear band on the wall), seen through a pinhole camera. Plain data in, an RGB image out.
//
// It lives in instrument/ rather than core/ because OSMesa is the instrument's dependency and
// the report is its only user; nothing in it knows about sessions, so it can move to core/ as is
// if another module needs views.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace vmst::instrument::report {

using Vec3 = std::array<double, 3>;
using Rgb = std::array<float, 3>;  // each in [0, 1]

// A pinhole camera: looks from `eye` at `target`, `up` tilts it; vertical field of view `fov_y`.
struct Camera {
  Vec3 eye{0, -1, 0}, target{0, 0, 0}, up{0, 0, 1};
  double fov_y = 0.5;            // [rad]
  double near = 0.01, far = 10;  // clipping distances along the view direction [scene units]
  int width = 640, height = 640;  // [pixels]
  std::vector<std::string> validate() const;
};

// Where a point lands in the image: column and row (row 0 at the top, pixel centres at +0.5) and
// the distance along the view direction. `visible` is false behind the camera or outside the image.
struct ImagePoint {
  double column = 0, row = 0, depth = 0;
  bool visible = false;
};
ImagePoint project(const Camera& camera, const Vec3& point);

// Spheres as structure of arrays, one colour each.
struct Spheres {
  std::vector<double> x, y, z, radius;
  std::vector<Rgb> colour;
  std::size_t size() const { return x.size(); }
  void add(const Vec3& centre, double r, const Rgb& c) {
    x.push_back(centre[0]), y.push_back(centre[1]), z.push_back(centre[2]), radius.push_back(r), colour.push_back(c);
  }
};

struct Segment {
  Vec3 a, b;
  Rgb colour;
};

// A coaxial cylinder wall about the z axis between z0 and z1, drawn translucent over everything.
struct Band {
  double radius = 0, z0 = 0, z1 = 0;
  Rgb colour{1, 0, 0};
  float opacity = 0.35f;
};

struct Scene3d {
  Spheres spheres;
  std::vector<Segment> lines;
  std::vector<Band> bands;
  Rgb background{1, 1, 1};
};

struct RenderParams {
  int subdivisions = 2;  // icosphere levels: 2 gives 320 triangles a sphere
  int supersample = 2;   // rendered at this multiple and averaged down (OSMesa has no multisampling)
  float line_width = 1.5f;  // [output pixels]
  std::vector<std::string> validate() const;
};

// RGB, 8 bits a channel, row 0 at the top.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
  std::array<std::uint8_t, 3> at(int column, int row) const {
    const std::size_t p = 3 * (static_cast<std::size_t>(row) * static_cast<std::size_t>(width) + column);
    return {rgb[p], rgb[p + 1], rgb[p + 2]};
  }
};

// Throws std::invalid_argument listing every problem of the camera or the parameters, and
// std::runtime_error when OSMesa cannot give a context.
Image render(const Scene3d& scene, const Camera& camera, const RenderParams& params = {});

// A camera that frames the cylinder r <= radius, z0 <= z <= z1 (the sample in the cell) from the
// azimuth and elevation given [rad], the whole cylinder in view with a margin.
Camera frame_cylinder(double radius, double z0, double z1, double azimuth, double elevation, int width, int height);

// The capillary outline as the camera sees it: circles at z0 and z1 and the two vertical lines
// where the wall's silhouette lies.
std::vector<Segment> cylinder_outline(double radius, double z0, double z1, const Camera& camera, const Rgb& colour,
                                      int segments = 96);

void write_png(const std::string& path, const Image& image);

}  // namespace vmst::instrument::report
