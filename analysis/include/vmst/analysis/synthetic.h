// Synthetic data with known truth, for the tests, the benchmarks and round-trip checks:
// spheres relaxed to no overlap in a walled box or a cylinder, voxelized with supersampled partial volume,
// blurred by a Gaussian PSF and given Gaussian noise at a chosen contrast-to-noise ratio; torsional
// displacement fields with an erf profile about an axis that may be offset or tilted.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include "vmst/analysis/filter.h"
#include "vmst/analysis/particles.h"
#include "vmst/analysis/volume.h"

namespace vmst::analysis::synthetic {

struct Sphere {
  double x, y, z;       // centre [voxels]
  double r;             // radius [voxels]
  double hollow = 0.0;  // inner radius of an empty core [voxels]; 0: solid
};

// Pushes overlapping spheres apart until the largest overlap is below tol * d. `inside`
// clamps a centre back into the allowed region after each move.
template <typename Clamp>
void relax(std::vector<Sphere>& s, double d, double tol, Clamp inside, int max_iterations = 2000) {
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (const auto& p : s) {
    const double c[3] = {p.x, p.y, p.z};
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], c[a] - d), hi[a] = std::max(hi[a], c[a] + d);
  }
  long n[3];
  for (int a = 0; a < 3; ++a) n[a] = std::max(1L, long((hi[a] - lo[a]) / d) + 1);
  std::vector<std::vector<int>> cells(std::size_t(n[0] * n[1] * n[2]));
  auto cell = [&](int a, double x) { return std::clamp(long((x - lo[a]) / d), 0L, n[a] - 1); };
  for (int it = 0; it < max_iterations; ++it) {
    for (auto& c : cells) c.clear();
    for (std::size_t i = 0; i < s.size(); ++i)
      cells[std::size_t((cell(2, s[i].z) * n[1] + cell(1, s[i].y)) * n[0] + cell(0, s[i].x))].push_back(
          int(i));
    double worst = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      const long cx = cell(0, s[i].x), cy = cell(1, s[i].y), cz = cell(2, s[i].z);
      for (long z = std::max(0L, cz - 1); z <= std::min(n[2] - 1, cz + 1); ++z)
        for (long y = std::max(0L, cy - 1); y <= std::min(n[1] - 1, cy + 1); ++y)
          for (long x = std::max(0L, cx - 1); x <= std::min(n[0] - 1, cx + 1); ++x)
            for (int j : cells[std::size_t((z * n[1] + y) * n[0] + x)]) {
              if (j <= int(i)) continue;
              double dx = s[j].x - s[i].x, dy = s[j].y - s[i].y, dz = s[j].z - s[i].z;
              const double dist = std::sqrt(dx * dx + dy * dy + dz * dz);
              const double overlap = s[i].r + s[j].r - dist;
              if (overlap <= 0) continue;
              worst = std::max(worst, overlap);
              if (dist < 1e-9) dx = 1, dy = 0, dz = 0;
              const double push = 0.5 * (overlap + 0.02 * d) / std::max(dist, 1e-9);
              s[i].x -= dx * push, s[i].y -= dy * push, s[i].z -= dz * push;
              s[j].x += dx * push, s[j].y += dy * push, s[j].z += dz * push;
            }
    }
    for (auto& p : s) inside(p);
    if (worst < tol * d) return;
  }
}

// `count` spheres of diameter d in a walled box: centres at least r + margin from each face.
inline std::vector<Sphere> pack_box(std::array<double, 3> box, double d, int count, double margin,
                                    std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const double r = 0.5 * d;
  std::vector<Sphere> s;
  for (int i = 0; i < count; ++i) {
    double c[3];
    for (int a = 0; a < 3; ++a)
      c[a] = std::uniform_real_distribution<double>(r + margin, box[a] - 1 - r - margin)(rng);
    s.push_back({c[0], c[1], c[2], r});
  }
  relax(s, d, 0.002, [&](Sphere& p) {
    p.x = std::clamp(p.x, r + margin, box[0] - 1 - r - margin);
    p.y = std::clamp(p.y, r + margin, box[1] - 1 - r - margin);
    p.z = std::clamp(p.z, r + margin, box[2] - 1 - r - margin);
  });
  return s;
}

// Spheres filling a cylinder (axis along z through (0, 0)) at packing fraction phi.
inline std::vector<Sphere> pack_cylinder(double radius, double height, double d, double phi,
                                         std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const double r = 0.5 * d, rc = radius - r;
  const int count =
      int(phi * std::numbers::pi * radius * radius * height / (std::numbers::pi / 6 * d * d * d));
  std::vector<Sphere> s;
  std::uniform_real_distribution<double> u(-1, 1);
  while (int(s.size()) < count) {
    const double x = rc * u(rng), y = rc * u(rng);
    if (x * x + y * y > rc * rc) continue;
    s.push_back({x, y, std::uniform_real_distribution<double>(r, height - r)(rng), r});
  }
  relax(s, d, 0.005, [&](Sphere& p) {
    const double q = std::hypot(p.x, p.y);
    if (q > rc) p.x *= rc / q, p.y *= rc / q;
    p.z = std::clamp(p.z, r, height - r);
  });
  return s;
}

// Occupancy of voxel (i, j, k) by a ball: exact 0/1 away from the surface, 6^3 supersampling
// in the shell where the surface crosses the voxel.
inline double ball_occupancy(double dx, double dy, double dz, double r) {
  const double dist = std::sqrt(dx * dx + dy * dy + dz * dz);
  if (dist <= r - 0.87) return 1.0;
  if (dist >= r + 0.87) return 0.0;
  constexpr int kSub = 6;
  int inside = 0;
  for (int a = 0; a < kSub; ++a)
    for (int b = 0; b < kSub; ++b)
      for (int c = 0; c < kSub; ++c) {
        const double x = dx + (a + 0.5) / kSub - 0.5, y = dy + (b + 0.5) / kSub - 0.5,
                     z = dz + (c + 0.5) / kSub - 0.5;
        inside += x * x + y * y + z * z < r * r;
      }
  return double(inside) / (kSub * kSub * kSub);
}

struct Imaging {
  double background = 0.2, foreground = 1.0;
  double psf_sigma = 1.0;  // [voxels]
  double cnr = 8.0;        // (foreground - background) / noise sigma; <= 0: no noise
  std::uint64_t seed = 1;
};

inline Volume render(const std::vector<Sphere>& spheres, std::array<std::size_t, 3> dims, double voxel,
                     const Imaging& im, std::array<double, 3> origin = {}) {
  Volume v = make_volume(dims, voxel, origin, 0.0f);
  for (const auto& s : spheres) {
    const long i0 = std::max(0L, long(std::floor(s.x - s.r - 1))),
               i1 = std::min(long(dims[0]) - 1, long(std::ceil(s.x + s.r + 1)));
    const long j0 = std::max(0L, long(std::floor(s.y - s.r - 1))),
               j1 = std::min(long(dims[1]) - 1, long(std::ceil(s.y + s.r + 1)));
    const long k0 = std::max(0L, long(std::floor(s.z - s.r - 1))),
               k1 = std::min(long(dims[2]) - 1, long(std::ceil(s.z + s.r + 1)));
    for (long k = k0; k <= k1; ++k)
      for (long j = j0; j <= j1; ++j)
        for (long i = i0; i <= i1; ++i) {
          double occ = ball_occupancy(i - s.x, j - s.y, k - s.z, s.r);
          if (s.hollow > 0) occ -= ball_occupancy(i - s.x, j - s.y, k - s.z, s.hollow);
          float& cell = v.data[v.index(std::size_t(i), std::size_t(j), std::size_t(k))];
          cell = std::min(1.0f, cell + float(occ));
        }
  }
  for (auto& x : v.data) x = float(im.background + (im.foreground - im.background) * x);
  gaussian_blur(v, im.psf_sigma);
  if (im.cnr > 0) {
    std::mt19937_64 rng(im.seed);
    std::normal_distribution<float> noise(0.0f, float((im.foreground - im.background) / im.cnr));
    for (auto& x : v.data) x += noise(rng);
  }
  return v;
}

// Ground-truth table in metres (voxel centres at origin + index * voxel).
inline ParticleTable to_table(const std::vector<Sphere>& s, double voxel, std::array<double, 3> origin = {}) {
  ParticleTable t;
  for (std::size_t i = 0; i < s.size(); ++i) {
    t.id.push_back(std::int64_t(i));
    t.x.push_back(origin[0] + s[i].x * voxel);
    t.y.push_back(origin[1] + s[i].y * voxel);
    t.z.push_back(origin[2] + s[i].z * voxel);
    t.radius.push_back(s[i].r * voxel);
    t.material.push_back(0);
  }
  return t;
}

// Torsion: rotation by dtheta * v(z') about an axis through (x0, y0, 0) with direction
// (tx, ty, 1) (unnormalized slopes), v = 1/2 + 1/2 erf((z' - z_sb) / w_sb), z' along the axis.
struct Torsion {
  double dtheta = 0.0;  // [rad]
  double z_sb = 0.0, w_sb = 1.0;
  double x0 = 0.0, y0 = 0.0, tx = 0.0, ty = 0.0;
  double v(double z) const { return 0.5 + 0.5 * std::erf((z - z_sb) / w_sb); }
  std::array<double, 3> apply(double x, double y, double z) const {
    // Axis frame: a = unit direction; p relative to the axis point.
    const double n = std::sqrt(tx * tx + ty * ty + 1.0);
    const double a[3] = {tx / n, ty / n, 1.0 / n};
    const double p[3] = {x - x0, y - y0, z};
    const double along = p[0] * a[0] + p[1] * a[1] + p[2] * a[2];
    const double theta = dtheta * v(along);
    const double c = std::cos(theta), s = std::sin(theta);
    // Rodrigues: p' = p c + (a x p) s + a (a.p)(1 - c)
    const double cross[3] = {a[1] * p[2] - a[2] * p[1], a[2] * p[0] - a[0] * p[2], a[0] * p[1] - a[1] * p[0]};
    std::array<double, 3> q;
    for (int i = 0; i < 3; ++i) q[i] = p[i] * c + cross[i] * s + a[i] * along * (1 - c);
    return {q[0] + x0, q[1] + y0, q[2]};
  }
};

}  // namespace vmst::analysis::synthetic
