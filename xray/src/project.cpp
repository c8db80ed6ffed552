#include "vmst/xray/project.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace vmst::xray {

namespace {

constexpr int kBandRows = 16;  // detector rows per work item of the sphere splat
constexpr double kInfinity = std::numeric_limits<double>::infinity();

struct Interval {
  double lo = kInfinity, hi = -kInfinity;
  bool is_empty() const { return !(hi > lo); }
  double length() const { return is_empty() ? 0.0 : hi - lo; }
};

Interval intersect(Interval a, Interval b) { return {std::max(a.lo, b.lo), std::min(a.hi, b.hi)}; }

// Parameters t of the line a + t d inside the infinite cylinder of radius r about the z axis
// through (cx, cy).
Interval in_cylinder(const Vec3& a, const Vec3& d, double cx, double cy, double r) {
  const double px = a.x() - cx, py = a.y() - cy;
  const double qa = d.x() * d.x() + d.y() * d.y();
  const double qb = px * d.x() + py * d.y();  // half of the linear coefficient
  const double qc = px * px + py * py - r * r;
  if (qa == 0) return qc < 0 ? Interval{-kInfinity, kInfinity} : Interval{};
  const double disc = qb * qb - qa * qc;
  if (disc <= 0) return {};
  const double root = std::sqrt(disc);
  return {(-qb - root) / qa, (-qb + root) / qa};
}

// Parameters t with lo <= (a + t d).n <= hi for a slab of normal n (any length).
Interval in_slab(const Vec3& a, const Vec3& d, const Vec3& n, double lo, double hi) {
  const double an = a.dot(n), dn = d.dot(n);
  if (dn == 0) return an >= lo && an <= hi ? Interval{-kInfinity, kInfinity} : Interval{};
  const double t1 = (lo - an) / dn, t2 = (hi - an) / dn;
  return {std::min(t1, t2), std::max(t1, t2)};
}

// Path parameter length of the line through a tube (cylindrical shell of finite height).
double tube_chord(const Tube& tube, const Vec3& a, const Vec3& d) {
  const Interval height = in_slab(a, d, Vec3::UnitZ(), tube.z_min, tube.z_max);
  const double outer = intersect(height, in_cylinder(a, d, tube.x, tube.y, tube.outer_radius)).length();
  const double inner = tube.inner_radius > 0
                           ? intersect(height, in_cylinder(a, d, tube.x, tube.y, tube.inner_radius)).length()
                           : 0.0;
  return outer - inner;
}

// Path parameter length through a piston: its body, plus the union of its vanes (radial
// prisms on the face towards the sample, clipped to the piston radius; from the axis they may
// meet). Each vane is convex: the intersection of its height, radial, across and (pointed tip)
// two tip slabs, h r + L |t| <= h tip for half thickness h and point length L.
double piston_chord(const Piston& piston, const Vec3& a, const Vec3& d) {
  const Interval radial = in_cylinder(a, d, piston.x, piston.y, piston.radius);
  if (radial.is_empty()) return 0.0;
  double length = intersect(radial, in_slab(a, d, Vec3::UnitZ(), piston.z_min, piston.z_max)).length();
  if (piston.vane_count <= 0 || piston.vane_height <= 0) return length;
  const double face = piston.faces_up ? piston.z_max : piston.z_min;
  const double z_lo = piston.faces_up ? face : face - piston.vane_height;
  const Interval vane_height = intersect(radial, in_slab(a, d, Vec3::UnitZ(), z_lo, z_lo + piston.vane_height));
  if (vane_height.is_empty()) return length;
  const Vec3 centre(piston.x, piston.y, 0);
  const Vec3 a_local = a - centre;
  std::array<Interval, 64> vanes;
  const int count = std::min(piston.vane_count, 64);
  const double tip = std::min(piston.vane_tip_radius, piston.radius), half = 0.5 * piston.vane_thickness;
  const double point = piston.vane_point_length;
  for (int k = 0; k < count; ++k) {
    const double phi = piston.angle + 2 * M_PI * k / piston.vane_count;
    const Vec3 radial_dir(std::cos(phi), std::sin(phi), 0), tangent(-std::sin(phi), std::cos(phi), 0);
    Interval vane = intersect(vane_height,
                              intersect(in_slab(a_local, d, radial_dir, piston.vane_inner_radius, tip),
                                        in_slab(a_local, d, tangent, -half, half)));
    if (point > 0)
      for (const double side : {-1.0, 1.0})
        vane = intersect(vane, in_slab(a_local, d, half * radial_dir + side * point * tangent, -kInfinity, half * tip));
    vanes[k] = vane;
  }
  // Union of the vane intervals: sort by start, merge overlaps.
  std::sort(vanes.begin(), vanes.begin() + count, [](const Interval& x, const Interval& y) { return x.lo < y.lo; });
  Interval current;
  for (int k = 0; k < count; ++k) {
    if (vanes[k].is_empty()) continue;
    if (current.is_empty()) {
      current = vanes[k];
    } else if (vanes[k].lo <= current.hi) {
      current.hi = std::max(current.hi, vanes[k].hi);
    } else {
      length += current.length();
      current = vanes[k];
    }
  }
  return length + current.length();
}

// Detector box (inclusive pixel ranges) that holds the projection of an axis-aligned box;
// the projection of a convex body is the hull of its projected corners.
struct PixelBox {
  int i_lo = 0, i_hi = -1, j_lo = 0, j_hi = -1;
};

PixelBox project_box(const Projection& projection, const Vec3& lo, const Vec3& hi, int columns, int rows) {
  double i_min = kInfinity, i_max = -kInfinity, j_min = kInfinity, j_max = -kInfinity;
  for (int corner = 0; corner < 8; ++corner) {
    const Vec3 x(corner & 1 ? hi.x() : lo.x(), corner & 2 ? hi.y() : lo.y(), corner & 4 ? hi.z() : lo.z());
    const Eigen::Vector2d ij = projection(x);
    i_min = std::min(i_min, ij.x());
    i_max = std::max(i_max, ij.x());
    j_min = std::min(j_min, ij.y());
    j_max = std::max(j_max, ij.y());
  }
  // Sub-pixel samples lie within half a pixel of the centre.
  PixelBox box;
  box.i_lo = static_cast<int>(std::max(0.0, std::ceil(i_min - 0.5)));
  box.i_hi = static_cast<int>(std::min(columns - 1.0, std::floor(i_max + 0.5)));
  box.j_lo = static_cast<int>(std::max(0.0, std::ceil(j_min - 0.5)));
  box.j_hi = static_cast<int>(std::min(rows - 1.0, std::floor(j_max + 0.5)));
  return box;
}

double subsample_offset(int k, int n) { return (k + 0.5) / n - 0.5; }

#if defined(__AVX512F__)
// sqrt(max(a, 0)); masked forms, as GCC 12 warns on the unmasked ones' undefined source.
inline __m512 sqrt_positive(__m512 a) {
  const __m512 clamped = _mm512_mask_max_ps(a, 0xffff, a, _mm512_setzero_ps());
  return _mm512_mask_sqrt_ps(clamped, 0xffff, clamped);
}
#endif

}  // namespace

std::vector<std::string> ProjectParams::validate() const {
  std::vector<std::string> problems;
  if (supersampling < 1 || supersampling > 16) problems.push_back("project: supersampling must lie in [1, 16]");
  return problems;
}

// A sphere's footprint: the ray through pixel offset (di, dj) from the projected centre passes
// at distance |di A + dj B| / |d| from the sphere centre, where |d| is the ray's length from
// source to pixel (cone) or 1 (parallel). Offsets from the centre keep float exact enough.
struct Projector::Footprint {
  int i_lo = 0, i_hi = -1, j_lo = 0, j_hi = -1;  // pixel box, inclusive, clamped to the detector
  int ic_int = 0;
  float ic_frac = 0;
  double jc = 0;
  float ax = 0, ay = 0, az = 0, bx = 0, by = 0, bz = 0;
  float r2 = 0, r2_inner = 0;
  double g00 = 0, g01 = 0, g11 = 0, rho2 = 0;  // ellipse di,dj^T G di,dj < rho2 covers the footprint
  double dc_u = 0, dc_v = 0, dc2 = 0;          // cone: d_c.u, d_c.v, |d_c|^2 (d_c: source to centre image)
  int material = 0;
};

Projector::Projector(const Scene& scene, const ScanGeometry& geometry, const ProjectParams& params)
    : scene_(scene), geometry_(geometry), params_(params), footprints_(scene.spheres.size()),
      order_(scene.spheres.size()) {
  if (auto problems = params.validate(); !problems.empty()) throw std::invalid_argument(problems.front());
  for (const Sphere& s : scene.spheres)
    if (s.material < 0 || s.material >= material_count())
      throw std::invalid_argument("scene: sphere material index out of range");
  // Spheres in order of height: a band of detector rows then reads a contiguous run of
  // footprints (rows follow z closely for any view), instead of missing the cache per sphere.
  std::iota(order_.begin(), order_.end(), 0);
  std::sort(order_.begin(), order_.end(), [&](int a, int b) { return scene.spheres[a].z < scene.spheres[b].z; });
  for (const Tube& t : scene.tubes)
    if (t.material < 0 || t.material >= material_count())
      throw std::invalid_argument("scene: tube material index out of range");
  for (const Piston& p : scene.pistons)
    if (p.material < 0 || p.material >= material_count())
      throw std::invalid_argument("scene: piston material index out of range");
}

Projector::~Projector() = default;
Projector::Projector(Projector&&) noexcept = default;

void Projector::path_lengths(int view, int row_begin, int row_end, std::span<float> out) {
  const std::size_t needed = std::size_t(material_count()) * (row_end - row_begin) * geometry_.columns;
  if (row_begin < 0 || row_end > geometry_.rows || row_begin > row_end || out.size() < needed)
    throw std::invalid_argument("Projector::path_lengths: bad row range or output size");
  std::fill(out.begin(), out.begin() + needed, 0.0f);
  if (geometry_.beam == Beam::cone)
    splat_spheres<Beam::cone>(view, row_begin, row_end, out);
  else
    splat_spheres<Beam::parallel>(view, row_begin, row_end, out);
  add_solids(view, row_begin, row_end, out);
}

template <Beam kBeam>
void Projector::splat_spheres(int view_index, int row_begin, int row_end, std::span<float> out) {
  const View& view = geometry_.views[view_index];
  const Projection projection = geometry_.projection(view_index);
  const int columns = geometry_.columns;
  const int sphere_count = static_cast<int>(scene_.spheres.size());
  const int band_count = (row_end - row_begin + kBandRows - 1) / kBandRows;

  // 1. Footprint of every sphere on this view's detector.
#pragma omp parallel for schedule(static)
  for (int s = 0; s < sphere_count; ++s) {
    const Sphere& sphere = scene_.spheres[order_[s]];
    Footprint& f = footprints_[s];
    const Vec3 c(sphere.x, sphere.y, sphere.z);
    const Eigen::Vector3d h = projection.m.leftCols<3>() * c + projection.m.col(3);
    const double ic = h.x() / h.z(), jc = h.y() / h.z();
    Vec3 a, b;
    double rho = sphere.radius;
    if constexpr (kBeam == Beam::cone) {
      const Vec3 w = c - view.source;
      a = w.cross(view.u);
      b = w.cross(view.v);
      const Vec3 dc = w / h.z();  // source to the centre's image on the detector
      f.dc_u = dc.dot(view.u);
      f.dc_v = dc.dot(view.v);
      f.dc2 = dc.squaredNorm();
      // |d| grows by at most ~ r/|w| relative across the footprint: widen the bound by that.
      rho = sphere.radius * dc.norm() * (1 + 2 * sphere.radius / w.norm());
    } else {
      a = view.u.cross(view.direction);
      b = view.v.cross(view.direction);
    }
    f.g00 = a.dot(a);
    f.g01 = a.dot(b);
    f.g11 = b.dot(b);
    f.rho2 = rho * rho;
    const double det = f.g00 * f.g11 - f.g01 * f.g01;
    const double half_i = rho * std::sqrt(f.g11 / det), half_j = rho * std::sqrt(f.g00 / det);
    f.i_lo = static_cast<int>(std::max(0.0, std::ceil(ic - half_i - 0.5)));
    f.i_hi = static_cast<int>(std::min(columns - 1.0, std::floor(ic + half_i + 0.5)));
    f.j_lo = static_cast<int>(std::max<double>(row_begin, std::ceil(jc - half_j - 0.5)));
    f.j_hi = static_cast<int>(std::min<double>(row_end - 1, std::floor(jc + half_j + 0.5)));
    if (!(h.z() > 0) || f.i_lo > f.i_hi) f.j_hi = f.j_lo - 1;  // behind the source, or off the detector
    f.ic_int = static_cast<int>(std::floor(ic));
    f.ic_frac = static_cast<float>(ic - f.ic_int);
    f.jc = jc;
    f.ax = float(a.x()), f.ay = float(a.y()), f.az = float(a.z());
    f.bx = float(b.x()), f.by = float(b.y()), f.bz = float(b.z());
    f.r2 = float(sphere.radius * sphere.radius);
    f.r2_inner = float(sphere.inner_radius * sphere.inner_radius);
    f.material = sphere.material;
  }

  // 2. Bin spheres into bands of rows (counting sort; a sphere may fall into two bands).
  band_start_.assign(band_count + 1, 0);
  for (const Footprint& f : footprints_)
    if (f.j_lo <= f.j_hi)
      for (int band = (f.j_lo - row_begin) / kBandRows; band <= (f.j_hi - row_begin) / kBandRows; ++band)
        ++band_start_[band + 1];
  for (int band = 0; band < band_count; ++band) band_start_[band + 1] += band_start_[band];
  band_spheres_.resize(band_start_[band_count]);
  {
    std::vector<int>& fill = band_start_;  // reuse: advance starts, then shift back
    for (int s = 0; s < sphere_count; ++s) {
      const Footprint& f = footprints_[s];
      if (f.j_lo <= f.j_hi)
        for (int band = (f.j_lo - row_begin) / kBandRows; band <= (f.j_hi - row_begin) / kBandRows; ++band)
          band_spheres_[fill[band]++] = s;
    }
    for (int band = band_count; band > 0; --band) fill[band] = fill[band - 1];
    fill[0] = 0;
  }

  // 3. Each band: every sphere's exact chord on the rows and sub-rows it covers.
  const int n = params_.supersampling;
  const float weight = 2.0f / float(n * n);  // chord = 2 sqrt(r^2 - dist^2), mean over n x n rays
  const std::size_t map_size = std::size_t(row_end - row_begin) * columns;
  const float u2 = float(view.u.squaredNorm());
  const double v2 = view.v.squaredNorm(), uv = view.u.dot(view.v);
#pragma omp parallel for schedule(dynamic, 1)
  for (int band = 0; band < band_count; ++band) {
    const int band_lo = row_begin + band * kBandRows, band_hi = std::min(row_end, band_lo + kBandRows) - 1;
    for (int k = band_start_[band]; k < band_start_[band + 1]; ++k) {
      const Footprint& f = footprints_[band_spheres_[k]];
      float* map = out.data() + f.material * map_size;
      const bool is_wide = f.i_hi - f.i_lo >= 16;
      for (int j = std::max(f.j_lo, band_lo); j <= std::min(f.j_hi, band_hi); ++j) {
        float* row = map + std::size_t(j - row_begin) * columns;
        for (int sb = 0; sb < n; ++sb) {
          const double dj = j + subsample_offset(sb, n) - f.jc;
          // Columns of this sub-row inside the footprint's ellipse: only worth solving for when
          // the box is wider than one 16-lane pass; outside the ellipse the chord clamps to 0.
          double span_lo = -1e9, span_hi = 1e9;
          if (is_wide) {
            const double disc = f.g01 * f.g01 * dj * dj - f.g00 * (f.g11 * dj * dj - f.rho2);
            if (disc <= 0) continue;
            const double root = std::sqrt(disc);
            span_lo = (-f.g01 * dj - root) / f.g00, span_hi = (-f.g01 * dj + root) / f.g00;
          }
          const float cx = float(dj) * f.bx, cy = float(dj) * f.by, cz = float(dj) * f.bz;
          // Cone: |d|^2 = |d_c + x u + dj v|^2 = d0 + x d1 + x^2 u2, x the column offset.
          const float d0 = float(f.dc2 + 2 * dj * f.dc_v + dj * dj * v2);
          const float d1 = float(2 * (f.dc_u + dj * uv));
          for (int sa = 0; sa < n; ++sa) {
            const double offset = subsample_offset(sa, n);
            const double ic = f.ic_int + f.ic_frac;
            const int i_begin = is_wide ? std::max(f.i_lo, static_cast<int>(std::ceil(ic + span_lo - offset))) : f.i_lo;
            const int i_end = is_wide ? std::min(f.i_hi, static_cast<int>(std::floor(ic + span_hi - offset))) : f.i_hi;
            const float x0 = float(offset) - f.ic_frac;  // x = (i - ic_int) + x0
            const bool is_hollow = f.r2_inner > 0;
            int i = i_begin;
#if defined(__AVX512F__)
            // Rows of a footprint are short (~15 pixels): one masked 16-lane pass each, rather
            // than a vector loop whose scalar remainder would do most of the work.
            const __m512 lane = _mm512_setr_ps(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
            for (; i <= i_end; i += 16) {
              const __mmask16 mask = i_end - i >= 15 ? __mmask16(0xffff) : __mmask16((1u << (i_end - i + 1)) - 1);
              const __m512 x = _mm512_add_ps(lane, _mm512_set1_ps(float(i - f.ic_int) + x0));
              const __m512 ex = _mm512_fmadd_ps(x, _mm512_set1_ps(f.ax), _mm512_set1_ps(cx));
              const __m512 ey = _mm512_fmadd_ps(x, _mm512_set1_ps(f.ay), _mm512_set1_ps(cy));
              const __m512 ez = _mm512_fmadd_ps(x, _mm512_set1_ps(f.az), _mm512_set1_ps(cz));
              __m512 dist2 = _mm512_fmadd_ps(ex, ex, _mm512_fmadd_ps(ey, ey, _mm512_mul_ps(ez, ez)));
              if constexpr (kBeam == Beam::cone) {
                // dist^2 = |e|^2 / |d|^2, the reciprocal by rcp14 and one Newton step (~1e-7).
                const __m512 d2 = _mm512_fmadd_ps(x, _mm512_fmadd_ps(x, _mm512_set1_ps(u2), _mm512_set1_ps(d1)),
                                                  _mm512_set1_ps(d0));
                const __m512 estimate = _mm512_mask_rcp14_ps(d2, 0xffff, d2);
                dist2 = _mm512_mul_ps(dist2, _mm512_mul_ps(estimate, _mm512_fnmadd_ps(d2, estimate, _mm512_set1_ps(2.0f))));
              }
              __m512 chord = sqrt_positive(_mm512_sub_ps(_mm512_set1_ps(f.r2), dist2));
              if (is_hollow)
                chord = _mm512_sub_ps(chord, sqrt_positive(_mm512_sub_ps(_mm512_set1_ps(f.r2_inner), dist2)));
              const __m512 old = _mm512_maskz_loadu_ps(mask, row + i);
              _mm512_mask_storeu_ps(row + i, mask, _mm512_fmadd_ps(_mm512_set1_ps(weight), chord, old));
            }
#endif
            for (; i <= i_end; ++i) {
              const float x = float(i - f.ic_int) + x0;
              const float ex = cx + x * f.ax, ey = cy + x * f.ay, ez = cz + x * f.az;
              float dist2 = ex * ex + ey * ey + ez * ez;
              if constexpr (kBeam == Beam::cone) dist2 /= d0 + x * (d1 + x * u2);
              float chord = std::sqrt(std::max(f.r2 - dist2, 0.0f));
              if (is_hollow) chord -= std::sqrt(std::max(f.r2_inner - dist2, 0.0f));
              row[i] += weight * chord;
            }
          }
        }
      }
    }
  }
}

void Projector::add_solids(int view_index, int row_begin, int row_end, std::span<float> out) const {
  if (scene_.tubes.empty() && scene_.pistons.empty()) return;
  const View& view = geometry_.views[view_index];
  const Projection projection = geometry_.projection(view_index);
  const int columns = geometry_.columns, rows = geometry_.rows;
  const std::size_t map_size = std::size_t(row_end - row_begin) * columns;
  std::vector<PixelBox> tube_boxes, piston_boxes;
  for (const Tube& t : scene_.tubes)
    tube_boxes.push_back(project_box(projection, Vec3(t.x - t.outer_radius, t.y - t.outer_radius, t.z_min),
                                     Vec3(t.x + t.outer_radius, t.y + t.outer_radius, t.z_max), columns, rows));
  for (const Piston& p : scene_.pistons) {
    const double vane = p.vane_count > 0 ? p.vane_height : 0.0;
    const double z_lo = p.faces_up ? p.z_min : p.z_min - vane, z_hi = p.faces_up ? p.z_max + vane : p.z_max;
    piston_boxes.push_back(project_box(projection, Vec3(p.x - p.radius, p.y - p.radius, z_lo),
                                       Vec3(p.x + p.radius, p.y + p.radius, z_hi), columns, rows));
  }
  const int n = params_.supersampling;
  const double weight = 1.0 / (n * n);
  const bool is_cone = geometry_.beam == Beam::cone;
  // The chord is |d| times the parameter length of the line a + t d.
  auto ray = [&](double ii, double jj, Vec3& a, Vec3& d) {
    const Vec3 p = view.origin + ii * view.u + jj * view.v;
    if (is_cone) {
      a = view.source;
      d = p - view.source;
    } else {
      a = p;
      d = view.direction;
    }
  };
#pragma omp parallel for schedule(dynamic, 4)
  for (int j = row_begin; j < row_end; ++j) {
    auto fill = [&](const PixelBox& box, int material, auto chord_of) {
      if (j < box.j_lo || j > box.j_hi) return;
      float* row = out.data() + material * map_size + std::size_t(j - row_begin) * columns;
      for (int i = box.i_lo; i <= box.i_hi; ++i) {
        double sum = 0;
        for (int sb = 0; sb < n; ++sb)
          for (int sa = 0; sa < n; ++sa) {
            Vec3 a, d;
            ray(i + subsample_offset(sa, n), j + subsample_offset(sb, n), a, d);
            sum += chord_of(a, d) * d.norm();
          }
        row[i] += float(weight * sum);
      }
    };
    for (std::size_t k = 0; k < scene_.tubes.size(); ++k)
      fill(tube_boxes[k], scene_.tubes[k].material,
           [&](const Vec3& a, const Vec3& d) { return tube_chord(scene_.tubes[k], a, d); });
    for (std::size_t k = 0; k < scene_.pistons.size(); ++k)
      fill(piston_boxes[k], scene_.pistons[k].material,
           [&](const Vec3& a, const Vec3& d) { return piston_chord(scene_.pistons[k], a, d); });
  }
}

void line_integrals(std::span<const float> path_lengths, std::span<const double> mu, std::size_t pixels,
                    std::span<float> out) {
  for (std::size_t p = 0; p < pixels; ++p) {
    double sum = 0;
    for (std::size_t m = 0; m < mu.size(); ++m) sum += mu[m] * path_lengths[m * pixels + p];
    out[p] = float(sum);
  }
}

}  // namespace vmst::xray
