#include "vmst/analysis/shear.h"

#include <algorithm>
#include <numeric>
#include <span>
#include <stdexcept>

#include "vmst/analysis/filter.h"

namespace vmst::analysis {
namespace {

// The pixels of one ring (or disc) and the correlation of a rotated slab of `a` with a slab
// of `b` over them.
struct Ring {
  std::vector<float> dx, dy;       // pixel centre relative to the axis [voxels]
  std::vector<std::size_t> pixel;  // i + j * nx
};

double bilinear(const float* slice, std::size_t nx, std::size_t ny, double x, double y, bool& inside) {
  const double fx = std::floor(x), fy = std::floor(y);
  const long i = long(fx), j = long(fy);
  if (i < 0 || j < 0 || i + 1 >= long(nx) || j + 1 >= long(ny)) {
    inside = false;
    return 0.0;
  }
  const double tx = x - fx, ty = y - fy;
  const float* p = slice + std::size_t(j) * nx + std::size_t(i);
  return (1 - ty) * ((1 - tx) * p[0] + tx * p[1]) + ty * ((1 - tx) * p[nx] + tx * p[nx + 1]);
}

// Normalized cross-correlation of rot_alpha(a) with b over the ring pixels of the slice pairs
// (ka[s], kb[s]). Both tomograms are smoothed first (see ShearDeformationParams): on raw noise,
// bilinear interpolation lowers the variance of rot_alpha(a) by an alpha-dependent factor, and
// on a correlation peak as broad as a particle that moved the maximum by 0.2 deg at CNR 8.
double correlation(const Volume& a, const Volume& b, const Ring& ring, std::span<const std::size_t> ka,
                   std::span<const std::size_t> kb, double cx, double cy, double alpha) {
  const std::size_t nx = a.dims[0], ny = a.dims[1], plane = nx * ny;
  const double c = std::cos(alpha), s = std::sin(alpha);
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  std::size_t count = 0;
  for (std::size_t q = 0; q < ka.size(); ++q) {
    const float* sa_slice = a.data.data() + ka[q] * plane;
    const float* sb_slice = b.data.data() + kb[q] * plane;
    for (std::size_t p = 0; p < ring.pixel.size(); ++p) {
      // rot_alpha(a) at pixel p is a at the pixel rotated back by alpha.
      const double x = cx + c * ring.dx[p] + s * ring.dy[p];
      const double y = cy - s * ring.dx[p] + c * ring.dy[p];
      bool inside = true;
      const double va = bilinear(sa_slice, nx, ny, x, y, inside);
      if (!inside) continue;
      const double vb = sb_slice[ring.pixel[p]];
      sa += va, sb += vb, saa += va * va, sbb += vb * vb, sab += va * vb;
      ++count;
    }
  }
  if (count < 2) return -1.0;
  const double m = double(count);
  const double cov = sab - sa * sb / m, va = saa - sa * sa / m, vb = sbb - sb * sb / m;
  return va > 0 && vb > 0 ? cov / std::sqrt(va * vb) : -1.0;
}

// Coarse-to-fine maximization over [lo, hi]: a grid at `coarse`, then steps ten times finer
// around the best value until `resolution` is reached; the vertex of the parabola through the
// best point of the finest grid and its two neighbours refines within one step.
template <typename F>
std::pair<double, double> maximize(F&& f, double lo, double hi, double coarse, double resolution) {
  double best = lo, top = -2.0;
  auto scan = [&](double from, double to, double step) {
    const long steps = long(std::ceil((to - from) / step - 1e-9));
    for (long t = 0; t <= steps; ++t) {
      const double x = std::min(to, from + double(t) * step);
      const double value = f(x);
      if (value > top) top = value, best = x;
    }
  };
  scan(lo, hi, coarse);
  double step = coarse;
  while (step > resolution * (1 + 1e-9)) {
    const double next = std::max(resolution, step / 10.0);
    scan(std::max(lo, best - step), std::min(hi, best + step), next);
    step = next;
  }
  if (best - step >= lo && best + step <= hi) {
    const double fm = f(best - step), fp = f(best + step);
    const double curvature = fm - 2 * top + fp;
    if (curvature < 0) {
      const double offset = 0.5 * (fm - fp) / curvature * step;
      if (std::abs(offset) <= step) best += offset;
    }
  }
  return {best, top};
}

struct Geometry {
  double cx, cy, outer;  // axis and outer radius [voxels]
};

Geometry geometry(const Volume& a, const ShearDeformationParams& p) {
  const double v = a.voxel_size;
  Geometry g;
  g.cx = std::isnan(p.axis_x) ? 0.5 * double(a.dims[0] - 1) : (p.axis_x - a.origin[0]) / v;
  g.cy = std::isnan(p.axis_y) ? 0.5 * double(a.dims[1] - 1) : (p.axis_y - a.origin[1]) / v;
  const double inscribed =
      std::min({g.cx, g.cy, double(a.dims[0] - 1) - g.cx, double(a.dims[1] - 1) - g.cy}) - 1.0;
  g.outer = std::isnan(p.radius) ? inscribed : std::min(inscribed, p.radius / v);
  if (!(g.outer > 2.0)) throw std::invalid_argument("local shear: the rings do not fit in the slice");
  return g;
}

std::vector<Ring> make_rings(const Volume& a, const Geometry& g, int k, std::vector<double>& edges) {
  edges.resize(std::size_t(k) + 1);
  for (int i = 0; i <= k; ++i) edges[std::size_t(i)] = g.outer * std::sqrt(double(i) / k);  // equal areas
  std::vector<Ring> rings(static_cast<std::size_t>(k));
  for (std::size_t j = 0; j < a.dims[1]; ++j)
    for (std::size_t i = 0; i < a.dims[0]; ++i) {
      const double dx = double(i) - g.cx, dy = double(j) - g.cy;
      const double r = std::hypot(dx, dy);
      if (r >= g.outer) continue;
      const int ring = std::min(k - 1, int(double(k) * r * r / (g.outer * g.outer)));
      rings[std::size_t(ring)].dx.push_back(float(dx));
      rings[std::size_t(ring)].dy.push_back(float(dy));
      rings[std::size_t(ring)].pixel.push_back(i + j * a.dims[0]);
    }
  return rings;
}

void check(const Volume& a, const Volume& b, const ShearDeformationParams& p) {
  auto problems = p.validate();
  for (auto& s : a.validate()) problems.push_back(s);
  if (a.dims[0] != b.dims[0] || a.dims[1] != b.dims[1] || a.voxel_size != b.voxel_size)
    problems.push_back("local shear: tomograms differ in slice shape or voxel size");
  if (!problems.empty()) throw std::invalid_argument(problems.front());
}

LocalShearDeformation run(const Volume& a0, const Volume& b0, const ShearDeformationParams& p, int k,
                          long h_min, long h_max) {
  check(a0, b0, p);
  Volume a = a0, b = b0;
  gaussian_blur(a, p.smoothing_sigma_voxels);
  gaussian_blur(b, p.smoothing_sigma_voxels);
  const Geometry g = geometry(a, p);
  const double v = a.voxel_size;
  LocalShearDeformation out;
  out.axis_x = a.origin[0] + g.cx * v;
  out.axis_y = a.origin[1] + g.cy * v;
  std::vector<double> edges;
  const std::vector<Ring> rings = make_rings(a, g, k, edges);
  for (double e : edges) out.ring_edges.push_back(e * v);
  for (int i = 0; i < k; ++i)
    out.ring_radius.push_back(v * std::sqrt(0.5 * (edges[std::size_t(i)] * edges[std::size_t(i)] +
                                                   edges[std::size_t(i) + 1] * edges[std::size_t(i) + 1])));
  std::vector<std::size_t> slices;
  for (std::size_t z = 0; z < a.dims[2]; z += std::size_t(p.z_step)) slices.push_back(z);
  for (auto z : slices) out.z.push_back(a.position(2, double(z)));
  const std::size_t ns = slices.size(), nk = std::size_t(k);
  out.angle.assign(ns * nk, 0.0), out.shift.assign(ns * nk, 0.0), out.correlation.assign(ns * nk, -1.0);
  const double lo = -p.margin, hi = p.applied_angle + p.margin;
  // Coarse step: at most 1 deg and at most 3 voxels of arc at the outer radius, so the
  // correlation peak (about a particle radius wide) cannot fall between two samples.
  const double coarse = std::max(p.resolution, std::min(1.0 * kDegree, 3.0 / g.outer));
#pragma omp parallel for schedule(dynamic, 1) collapse(2)
  for (std::size_t s = 0; s < ns; ++s)
    for (std::size_t i = 0; i < nk; ++i) {
      const std::size_t ka = slices[s];
      double best_alpha = 0, best_h = 0, top = -2;
      for (long h = h_min; h <= h_max; ++h) {
        const long kb = long(ka) + h;
        if (kb < 0 || kb >= long(b.dims[2])) continue;
        // Slab of 2 * slab_half_thickness + 1 slices around ka, shifted by h in b.
        std::vector<std::size_t> za, zb;
        for (long t = -long(p.slab_half_thickness); t <= long(p.slab_half_thickness); ++t) {
          const long z1 = long(ka) + t, z2 = kb + t;
          if (z1 >= 0 && z2 >= 0 && z1 < long(a.dims[2]) && z2 < long(b.dims[2]))
            za.push_back(std::size_t(z1)), zb.push_back(std::size_t(z2));
        }
        auto f = [&](double alpha) { return correlation(a, b, rings[i], za, zb, g.cx, g.cy, alpha); };
        const auto [alpha, value] = maximize(f, lo, hi, coarse, p.resolution);
        if (value > top) top = value, best_alpha = alpha, best_h = double(h);
      }
      out.angle[s * nk + i] = best_alpha;
      out.shift[s * nk + i] = best_h * v;
      out.correlation[s * nk + i] = top;
    }
  return out;
}

}  // namespace

std::vector<std::string> ShearDeformationParams::validate() const {
  std::vector<std::string> p;
  if (rings < 1) p.push_back("local shear: rings must be >= 1");
  if (!(resolution > 0)) p.push_back("local shear: resolution must be > 0 [rad]");
  if (!(margin >= 0)) p.push_back("local shear: margin must be >= 0 [rad]");
  if (z_step < 1) p.push_back("local shear: z_step must be >= 1");
  if (slab_half_thickness < 0) p.push_back("local shear: slab_half_thickness must be >= 0");
  if (!(smoothing_sigma_voxels >= 0)) p.push_back("local shear: smoothing_sigma_voxels must be >= 0");
  return p;
}

std::array<double, 2> LocalShearDeformation::at(double r, double height) const {
  const std::size_t nk = rings(), ns = z.size();
  if (nk == 0 || ns == 0) return {0.0, 0.0};
  auto locate = [](const std::vector<double>& grid, double x, std::size_t& i0, double& t) {
    if (grid.size() == 1 || x <= grid.front()) return void(i0 = 0), void(t = 0);
    if (x >= grid.back()) return void(i0 = grid.size() - 2), void(t = 1);
    i0 = std::size_t(std::upper_bound(grid.begin(), grid.end(), x) - grid.begin()) - 1;
    t = (x - grid[i0]) / (grid[i0 + 1] - grid[i0]);
  };
  std::size_t zi, ri;
  double tz, tr;
  locate(z, height, zi, tz);
  locate(ring_radius, r, ri, tr);
  const std::size_t z1 = std::min(zi + 1, ns - 1), r1 = std::min(ri + 1, nk - 1);
  auto blend = [&](const std::vector<double>& f) {
    const double lo = (1 - tr) * f[zi * nk + ri] + tr * f[zi * nk + r1];
    const double hi = (1 - tr) * f[z1 * nk + ri] + tr * f[z1 * nk + r1];
    return (1 - tz) * lo + tz * hi;
  };
  return {blend(angle), blend(shift)};
}

std::array<double, 3> LocalShearDeformation::predict(double x, double y, double height) const {
  const double dx = x - axis_x, dy = y - axis_y;
  const auto [alpha, h] = at(std::hypot(dx, dy), height);
  const double c = std::cos(alpha), s = std::sin(alpha);
  return {axis_x + c * dx - s * dy, axis_y + s * dx + c * dy, height + h};
}

LocalShearDeformation local_shear_2d(const Volume& a, const Volume& b, const ShearDeformationParams& params,
                                     double stack_height_change) {
  const double dz = stack_height_change / a.voxel_size;
  const long h_min = long(std::floor(std::min(dz, 0.0))), h_max = long(std::ceil(std::max(dz, 0.0)));
  return run(a, b, params, params.rings, h_min, h_max);
}

LocalShearDeformation local_shear_1d(const Volume& a, const Volume& b, const ShearDeformationParams& params) {
  return run(a, b, params, 1, 0, 0);
}

double piston_rotation(const Volume& a0, const Volume& b0, std::size_t k0, std::size_t k1,
                       const ShearDeformationParams& params) {
  check(a0, b0, params);
  Volume a = a0, b = b0;
  gaussian_blur(a, params.smoothing_sigma_voxels);
  gaussian_blur(b, params.smoothing_sigma_voxels);
  if (k1 < k0 || k1 >= a.dims[2] || k1 >= b.dims[2])
    throw std::invalid_argument("piston_rotation: bad slice range");
  const Geometry g = geometry(a, params);
  std::vector<double> edges;
  const std::vector<Ring> disc = make_rings(a, g, 1, edges);
  std::vector<std::size_t> slices;
  for (std::size_t k = k0; k <= k1; ++k) slices.push_back(k);
  auto f = [&](double alpha) { return correlation(a, b, disc[0], slices, slices, g.cx, g.cy, alpha); };
  const double coarse = std::max(params.resolution, std::min(1.0 * kDegree, 3.0 / g.outer));
  return maximize(f, -params.margin, params.applied_angle + params.margin, coarse, params.resolution).first;
}

ParticleTable predict(const ParticleTable& table, const LocalShearDeformation& field) {
  ParticleTable out = table;
  for (std::size_t i = 0; i < table.size(); ++i) {
    const auto q = field.predict(table.x[i], table.y[i], table.z[i]);
    out.x[i] = q[0], out.y[i] = q[1], out.z[i] = q[2];
  }
  return out;
}

}  // namespace vmst::analysis
