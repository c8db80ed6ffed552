#include "vmst/instrument/report/render.h"

#include <GL/gl.h>
#include <GL/osmesa.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace vmst::instrument::report {
namespace {

using Mat4 = std::array<double, 16>;  // column-major, as OpenGL loads it

Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec3 normalized(const Vec3& a) {
  const double n = std::sqrt(dot(a, a));
  return {a[0] / n, a[1] / n, a[2] / n};
}

// The same matrices as gluLookAt and gluPerspective, computed here so that project() and the
// rendered image agree by construction.
Mat4 view_matrix(const Camera& c) {
  const Vec3 f = normalized(sub(c.target, c.eye));
  const Vec3 s = normalized(cross(f, c.up));
  const Vec3 u = cross(s, f);
  return {s[0], u[0], -f[0], 0, s[1], u[1], -f[1], 0, s[2], u[2], -f[2], 0,
          -dot(s, c.eye), -dot(u, c.eye), dot(f, c.eye), 1};
}

Mat4 projection_matrix(const Camera& c) {
  const double fy = 1 / std::tan(0.5 * c.fov_y), aspect = double(c.width) / double(c.height);
  const double a = (c.far + c.near) / (c.near - c.far), b = 2 * c.far * c.near / (c.near - c.far);
  return {fy / aspect, 0, 0, 0, 0, fy, 0, 0, 0, 0, a, -1, 0, 0, b, 0};
}

std::array<double, 4> multiply(const Mat4& m, const std::array<double, 4>& v) {
  std::array<double, 4> out{};
  for (int r = 0; r < 4; ++r)
    for (int k = 0; k < 4; ++k) out[r] += m[k * 4 + r] * v[k];
  return out;
}

// Unit icosphere as a triangle list; the normal of a vertex is its position.
std::vector<float> icosphere(int subdivisions) {
  const double t = (1 + std::sqrt(5.0)) / 2;
  std::vector<Vec3> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p = normalized(p);
  std::vector<std::array<int, 3>> faces = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                           {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                           {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                           {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int level = 0; level < subdivisions; ++level) {
    std::map<std::pair<int, int>, int> midpoint;
    auto middle = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      const auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      v.push_back(normalized({v[a][0] + v[b][0], v[a][1] + v[b][1], v[a][2] + v[b][2]}));
      return midpoint[key] = int(v.size()) - 1;
    };
    std::vector<std::array<int, 3>> finer;
    for (const auto& f : faces) {
      const int a = middle(f[0], f[1]), b = middle(f[1], f[2]), c = middle(f[2], f[0]);
      finer.insert(finer.end(), {{f[0], a, c}, {f[1], b, a}, {f[2], c, b}, {a, b, c}});
    }
    faces = std::move(finer);
  }
  std::vector<float> out;
  out.reserve(faces.size() * 9);
  for (const auto& f : faces)
    for (int k : f)
      for (int a = 0; a < 3; ++a) out.push_back(float(v[k][a]));
  return out;
}

// Unbinds before destroying, so that no destroyed context stays current on this thread.
struct ContextDeleter {
  void operator()(osmesa_context* c) const {
    OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
    OSMesaDestroyContext(c);
  }
};

void throw_problems(const std::string& what, const std::vector<std::string>& problems) {
  if (problems.empty()) return;
  std::string message = what + ":";
  for (const auto& p : problems) message += " " + p + ";";
  message.pop_back();
  throw std::invalid_argument(message);
}

}  // namespace

std::vector<std::string> Camera::validate() const {
  std::vector<std::string> problems;
  if (!(width > 0 && height > 0 && width <= 8192 && height <= 8192))
    problems.push_back("width and height must be 1 to 8192 pixels");
  if (!(fov_y > 0 && fov_y < std::numbers::pi)) problems.push_back("fov_y must be in (0, pi)");
  if (!(near > 0 && far > near)) problems.push_back("need 0 < near < far");
  const Vec3 f = sub(target, eye);
  if (!(dot(f, f) > 0)) problems.push_back("eye and target coincide");
  else if (!(dot(cross(f, up), cross(f, up)) > 1e-12 * dot(f, f) * dot(up, up)))
    problems.push_back("up is parallel to the view direction");
  return problems;
}

std::vector<std::string> RenderParams::validate() const {
  std::vector<std::string> problems;
  if (subdivisions < 0 || subdivisions > 5) problems.push_back("subdivisions must be 0 to 5");
  if (supersample < 1 || supersample > 4) problems.push_back("supersample must be 1 to 4");
  if (!(line_width > 0)) problems.push_back("line_width must be > 0");
  return problems;
}

ImagePoint project(const Camera& camera, const Vec3& point) {
  const auto e = multiply(view_matrix(camera), {point[0], point[1], point[2], 1});
  const auto c = multiply(projection_matrix(camera), e);
  ImagePoint p;
  p.depth = -e[2];
  if (!(p.depth > 0)) return p;
  p.column = 0.5 * (c[0] / c[3] + 1) * camera.width;
  p.row = 0.5 * (1 - c[1] / c[3]) * camera.height;
  p.visible = p.depth >= camera.near && p.depth <= camera.far && p.column >= 0 && p.column < camera.width &&
              p.row >= 0 && p.row < camera.height;
  return p;
}

Image render(const Scene3d& scene, const Camera& camera, const RenderParams& params) {
  throw_problems("render: camera", camera.validate());
  throw_problems("render: parameters", params.validate());
  const std::size_t n = scene.spheres.size();
  if (scene.spheres.y.size() != n || scene.spheres.z.size() != n || scene.spheres.radius.size() != n ||
      scene.spheres.colour.size() != n)
    throw std::invalid_argument("render: spheres: x, y, z, radius and colour differ in length");

  const int s = params.supersample, w = camera.width * s, h = camera.height * s;
  std::unique_ptr<osmesa_context, ContextDeleter> context(OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr));
  if (!context) throw std::runtime_error("render: OSMesa could not create a context");
  std::vector<std::uint8_t> buffer(std::size_t(w) * std::size_t(h) * 4);
  if (!OSMesaMakeCurrent(context.get(), buffer.data(), GL_UNSIGNED_BYTE, w, h))
    throw std::runtime_error("render: OSMesa could not bind a " + std::to_string(w) + " x " + std::to_string(h) +
                             " buffer");

  glViewport(0, 0, w, h);
  glClearColor(scene.background[0], scene.background[1], scene.background[2], 1);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glMatrixMode(GL_PROJECTION);
  const Mat4 projection = projection_matrix(camera);
  glLoadMatrixd(projection.data());
  glMatrixMode(GL_MODELVIEW);
  glLoadIdentity();

  // A headlight above and to the left of the camera (set in eye coordinates), plus ambient.
  const GLfloat light_position[] = {-0.4f, 0.6f, 1.0f, 0.0f};
  const GLfloat ambient[] = {0.3f, 0.3f, 0.3f, 1}, diffuse[] = {0.75f, 0.75f, 0.75f, 1},
                specular[] = {0.25f, 0.25f, 0.25f, 1};
  glLightfv(GL_LIGHT0, GL_POSITION, light_position);
  glLightfv(GL_LIGHT0, GL_AMBIENT, ambient);
  glLightfv(GL_LIGHT0, GL_DIFFUSE, diffuse);
  glLightfv(GL_LIGHT0, GL_SPECULAR, specular);
  glMaterialfv(GL_FRONT, GL_SPECULAR, specular);
  glMaterialf(GL_FRONT, GL_SHININESS, 24);
  const Mat4 view = view_matrix(camera);
  glLoadMatrixd(view.data());

  // Opaque spheres: one shared unit mesh, translated and scaled per sphere.
  const std::vector<float> mesh = icosphere(params.subdivisions);
  glEnable(GL_LIGHTING);
  glEnable(GL_LIGHT0);
  glEnable(GL_COLOR_MATERIAL);
  glColorMaterial(GL_FRONT, GL_AMBIENT_AND_DIFFUSE);
  glEnable(GL_NORMALIZE);
  glEnable(GL_CULL_FACE);
  glEnableClientState(GL_VERTEX_ARRAY);
  glEnableClientState(GL_NORMAL_ARRAY);
  glVertexPointer(3, GL_FLOAT, 0, mesh.data());
  glNormalPointer(GL_FLOAT, 0, mesh.data());
  const auto vertices = static_cast<GLsizei>(mesh.size() / 3);
  const Spheres& sp = scene.spheres;
  for (std::size_t i = 0; i < n; ++i) {
    glColor3f(sp.colour[i][0], sp.colour[i][1], sp.colour[i][2]);
    glPushMatrix();
    glTranslated(sp.x[i], sp.y[i], sp.z[i]);
    glScaled(sp.radius[i], sp.radius[i], sp.radius[i]);
    glDrawArrays(GL_TRIANGLES, 0, vertices);
    glPopMatrix();
  }
  glDisableClientState(GL_NORMAL_ARRAY);
  glDisableClientState(GL_VERTEX_ARRAY);
  glDisable(GL_CULL_FACE);
  glDisable(GL_LIGHTING);

  // Lines, depth-tested so that the far side of the outline hides behind the packing.
  glLineWidth(params.line_width * float(s));
  glBegin(GL_LINES);
  for (const Segment& l : scene.lines) {
    glColor3f(l.colour[0], l.colour[1], l.colour[2]);
    glVertex3d(l.a[0], l.a[1], l.a[2]);
    glVertex3d(l.b[0], l.b[1], l.b[2]);
  }
  glEnd();

  // Translucent bands last, without writing depth, so that what lies behind them still shows.
  glEnable(GL_BLEND);
  glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
  glDepthMask(GL_FALSE);
  constexpr int kBandSegments = 96;
  for (const Band& b : scene.bands) {
    glColor4f(b.colour[0], b.colour[1], b.colour[2], b.opacity);
    glBegin(GL_QUAD_STRIP);
    for (int k = 0; k <= kBandSegments; ++k) {
      const double phi = 2 * std::numbers::pi * k / kBandSegments;
      glVertex3d(b.radius * std::cos(phi), b.radius * std::sin(phi), b.z0);
      glVertex3d(b.radius * std::cos(phi), b.radius * std::sin(phi), b.z1);
    }
    glEnd();
  }
  glDepthMask(GL_TRUE);
  glDisable(GL_BLEND);
  glFinish();

  // OSMesa's rows run bottom up; average each s x s block into one output pixel.
  Image image;
  image.width = camera.width, image.height = camera.height;
  image.rgb.resize(std::size_t(camera.width) * std::size_t(camera.height) * 3);
  for (int row = 0; row < camera.height; ++row)
    for (int col = 0; col < camera.width; ++col)
      for (int c = 0; c < 3; ++c) {
        int sum = 0;
        for (int dy = 0; dy < s; ++dy)
          for (int dx = 0; dx < s; ++dx) {
            const int y = h - 1 - (row * s + dy), x = col * s + dx;
            sum += buffer[(std::size_t(y) * std::size_t(w) + std::size_t(x)) * 4 + std::size_t(c)];
          }
        image.rgb[(std::size_t(row) * std::size_t(camera.width) + std::size_t(col)) * 3 + std::size_t(c)] =
            std::uint8_t((sum + s * s / 2) / (s * s));
      }
  return image;
}

Camera frame_cylinder(double radius, double z0, double z1, double azimuth, double elevation, int width, int height) {
  Camera camera;
  camera.width = width, camera.height = height;
  camera.fov_y = 30 * std::numbers::pi / 180;
  camera.target = {0, 0, 0.5 * (z0 + z1)};
  const Vec3 direction = {std::cos(elevation) * std::cos(azimuth), std::cos(elevation) * std::sin(azimuth),
                          std::sin(elevation)};
  const double bound = std::hypot(radius, 0.5 * (z1 - z0));
  // The nearest distance at which both rims, sampled, lie within 5 % of the image's edges.
  auto fits = [&](double distance) {
    Camera c = camera;
    for (int a = 0; a < 3; ++a) c.eye[a] = c.target[a] + distance * direction[a];
    c.near = 0.01 * distance, c.far = distance + 2 * bound;
    for (int k = 0; k < 64; ++k) {
      const double phi = 2 * std::numbers::pi * k / 64;
      for (double z : {z0, z1}) {
        const ImagePoint p = project(c, {radius * std::cos(phi), radius * std::sin(phi), z});
        if (!p.visible || p.column < 0.05 * width || p.column > 0.95 * width || p.row < 0.05 * height ||
            p.row > 0.95 * height)
          return false;
      }
    }
    return true;
  };
  double lo = bound, hi = 2 * bound;
  while (!fits(hi)) hi *= 2;
  for (int it = 0; it < 40; ++it) {
    const double mid = 0.5 * (lo + hi);
    (fits(mid) ? hi : lo) = mid;
  }
  for (int a = 0; a < 3; ++a) camera.eye[a] = camera.target[a] + hi * direction[a];
  camera.near = std::max(0.01 * hi, hi - 1.5 * bound);
  camera.far = hi + 1.5 * bound;
  return camera;
}

std::vector<Segment> cylinder_outline(double radius, double z0, double z1, const Camera& camera, const Rgb& colour,
                                      int segments) {
  std::vector<Segment> lines;
  for (double z : {z0, z1})
    for (int k = 0; k < segments; ++k) {
      const double a = 2 * std::numbers::pi * k / segments, b = 2 * std::numbers::pi * (k + 1) / segments;
      lines.push_back({{radius * std::cos(a), radius * std::sin(a), z}, {radius * std::cos(b), radius * std::sin(b), z},
                       colour});
    }
  // The silhouette: where the line of sight from the eye grazes the wall.
  const double d = std::hypot(camera.eye[0], camera.eye[1]);
  if (d > radius) {
    const double toward = std::atan2(camera.eye[1], camera.eye[0]), spread = std::acos(radius / d);
    for (double phi : {toward - spread, toward + spread})
      lines.push_back({{radius * std::cos(phi), radius * std::sin(phi), z0},
                       {radius * std::cos(phi), radius * std::sin(phi), z1}, colour});
  }
  return lines;
}

void write_png(const std::string& path, const Image& image) {
  cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  if (!cv::imwrite(path, bgr)) throw std::runtime_error(path + ": cannot write PNG");
}

}  // namespace vmst::instrument::report
