// Segmentation pipeline. Memory plan (bytes per voxel beyond the input): the binary/distance
// map 2 (uint16) and one scratch block of 4 that holds in turn the smoothed image, the binned
// FFT buffer (~0.6) and the labels; the hole fill's background runs (12 bytes a run, ~0.2 for
// a packing); the watershed's voxels sorted by level, 4 per foreground voxel.
#include "vmst/analysis/segment.h"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <mutex>
#include <new>
#include <numbers>
#include <optional>
#include <span>
#include <stdexcept>
#include <vector>

#include "segment_sweep.h"
#include "vmst/analysis/filter.h"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace vmst::analysis {
namespace {

constexpr std::uint16_t kInside = 65535;  // foreground before the distance transform
constexpr std::uint16_t kMaxDistance2 = 65534;
using sweep::kContested;

// Marks the end of each stage with the process's CPU time since the last mark.
class StageClock {
 public:
  explicit StageClock(std::vector<Segmentation::Stage>& stages) : stages_(stages), last_(now()) {}
  void mark(const char* name) {
    const double t = now();
    stages_.push_back({name, t - last_});
    last_ = t;
  }

 private:
  static double now() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
  }
  std::vector<Segmentation::Stage>& stages_;
  double last_;
};

std::string join(const std::vector<std::string>& problems) {
  std::string text;
  for (const auto& p : problems) text += (text.empty() ? "" : "; ") + p;
  return text;
}

// The sample part of the image: voxels i in [begin[j], end[j]) of row j in the slices
// [k_begin, k_end) lie inside the container and between the pistons; all of them when there
// are none. In the slices of a vane band, the vanes' runs of each row are set aside too.
struct SampleRows {
  using Run = std::pair<std::size_t, std::size_t>;  // voxels [first, second) of a row
  struct VaneBand {
    std::size_t k_begin = 0, k_end = 0;
    std::vector<std::vector<Run>> runs;  // per row j: sorted, disjoint, inside [begin[j], end[j])
  };
  std::vector<std::size_t> begin, end;
  std::size_t k_begin = 0, k_end = 0;
  std::vector<VaneBand> vanes;  // one per piston face with vanes in view
  bool is_whole = true;

  // The vane runs of row j in slice k (none outside the bands).
  const std::vector<Run>* vane_runs(std::size_t k, std::size_t j) const {
    for (const auto& b : vanes)
      if (k >= b.k_begin && k < b.k_end) return &b.runs[j];
    return nullptr;
  }
  // Calls f(first, last) for the sample runs of row j in slice k (k in [k_begin, k_end)).
  template <typename F>
  void for_each_run(std::size_t k, std::size_t j, F f) const {
    std::size_t from = begin[j];
    if (const auto* cut = vane_runs(k, j))
      for (const Run& r : *cut) {
        if (r.first > from) f(from, r.first);
        from = std::max(from, r.second);
      }
    if (end[j] > from) f(from, end[j]);
  }
};

// Voxel centres x (row y, in the band of slices of one face) on the vanes (SegmentParams: the
// outline about the axis (cx, cy), clipped to the container), the first at `angle` from +x.
std::vector<std::vector<SampleRows::Run>> vane_runs(const Volume& volume, const SegmentParams& params,
                                                    const SampleRows& rows, double angle) {
  const std::size_t ny = volume.dims[1];
  const double v = volume.voxel_size;
  const double tip = params.container_radius > 0 ? std::min(params.vane_tip_radius, params.container_radius)
                                                 : params.vane_tip_radius;
  const double half = 0.5 * params.vane_thickness, point = params.vane_point_length;
  // {x : lo <= a x + b <= hi}, an interval (maybe empty or unbounded).
  auto solve = [](double a, double b, double lo, double hi) -> std::pair<double, double> {
    constexpr double kInf = std::numeric_limits<double>::infinity();
    if (std::abs(a) < 1e-12) return (lo <= b && b <= hi) ? std::pair{-kInf, kInf} : std::pair{kInf, -kInf};
    const double x0 = (lo - b) / a, x1 = (hi - b) / a;
    return {std::min(x0, x1), std::max(x0, x1)};
  };
  std::vector<std::vector<SampleRows::Run>> runs(ny);
  for (std::size_t j = 0; j < ny; ++j) {
    const double w = volume.position(1, double(j)) - params.container_y;
    std::vector<SampleRows::Run>& row = runs[j];
    for (int k = 0; k < params.vane_count; ++k) {
      const double phi = angle + 2 * std::numbers::pi * k / params.vane_count;
      const double c = std::cos(phi), s = std::sin(phi);
      // Across the vane t = -s u + c w in [-h, h], along it r = c u + s w in [inner, tip],
      // u = x - cx; a pointed tip adds h r +- L t <= h tip (half thickness h, point length L).
      const auto across = solve(-s, c * w, -half, half);
      const auto along = solve(c, s * w, params.vane_inner_radius, tip);
      double u0 = std::max(across.first, along.first), u1 = std::min(across.second, along.second);
      if (point > 0)
        for (const double side : {-1.0, 1.0}) {
          const auto edge = solve(half * c - side * point * s, (half * s + side * point * c) * w,
                                  -std::numeric_limits<double>::infinity(), half * tip);
          u0 = std::max(u0, edge.first), u1 = std::min(u1, edge.second);
        }
      if (!(u0 <= u1)) continue;
      const double x0 = params.container_x + u0 - volume.origin[0], x1 = params.container_x + u1 - volume.origin[0];
      const double first = std::clamp(std::ceil(x0 / v), double(rows.begin[j]), double(rows.end[j]));
      const double last = std::clamp(std::floor(x1 / v) + 1, double(rows.begin[j]), double(rows.end[j]));
      if (first < last) row.push_back({std::size_t(first), std::size_t(last)});
    }
    // The plates meet at the axis: merge overlapping runs.
    std::sort(row.begin(), row.end());
    std::vector<SampleRows::Run> merged;
    for (const auto& r : row) {
      if (!merged.empty() && r.first <= merged.back().second)
        merged.back().second = std::max(merged.back().second, r.second);
      else
        merged.push_back(r);
    }
    row = std::move(merged);
  }
  return runs;
}

SampleRows sample_rows(const Volume& volume, const SegmentParams& params) {
  const auto [nx, ny, nz] = volume.dims;
  SampleRows rows;
  rows.begin.assign(ny, 0);
  rows.end.assign(ny, nx);
  const double v = volume.voxel_size;
  const double k0 = std::ceil((params.sample_z_min - volume.origin[2]) / v),
               k1 = std::floor((params.sample_z_max - volume.origin[2]) / v) + 1;
  rows.k_begin = std::size_t(std::clamp(k0, 0.0, double(nz)));
  rows.k_end = std::max(rows.k_begin, std::size_t(std::clamp(k1, 0.0, double(nz))));
  rows.is_whole = rows.k_begin == 0 && rows.k_end == nz;
  if (params.container_radius > 0) {
    rows.is_whole = false;
    const double r2 = params.container_radius * params.container_radius;
    for (std::size_t j = 0; j < ny; ++j) {
      const double dy = volume.position(1, double(j)) - params.container_y;
      rows.begin[j] = rows.end[j] = 0;
      if (dy * dy > r2) continue;
      const double half = std::sqrt(r2 - dy * dy);
      const double first = std::ceil((params.container_x - half - volume.origin[0]) / v);
      const double last = std::floor((params.container_x + half - volume.origin[0]) / v);
      const double b = std::clamp(first, 0.0, double(nx)), e = std::clamp(last + 1, 0.0, double(nx));
      if (b < e) rows.begin[j] = std::size_t(b), rows.end[j] = std::size_t(e);
    }
  }
  // Vane bands: the sample slices whose centres lie within vane_height of a finite face.
  if (params.vane_count > 0) {
    auto band = [&](double z_lo, double z_hi, double angle) {
      const double b0 = std::ceil((z_lo - volume.origin[2]) / v), b1 = std::floor((z_hi - volume.origin[2]) / v) + 1;
      SampleRows::VaneBand b;
      b.k_begin = std::max(rows.k_begin, std::size_t(std::clamp(b0, 0.0, double(nz))));
      b.k_end = std::min(rows.k_end, std::size_t(std::clamp(b1, 0.0, double(nz))));
      if (b.k_begin >= b.k_end) return;
      b.runs = vane_runs(volume, params, rows, angle);
      rows.vanes.push_back(std::move(b));
      rows.is_whole = false;
    };
    if (std::isfinite(params.sample_z_min))
      band(params.sample_z_min, params.sample_z_min + params.vane_height, params.lower_vane_angle);
    if (std::isfinite(params.sample_z_max))
      band(params.sample_z_max - params.vane_height, params.sample_z_max, params.upper_vane_angle);
  }
  return rows;
}

// Calls f(first, count) for each run of voxels outside the sample (linear indices): outside the
// container, beyond the pistons' faces, on the vanes.
template <typename F>
void for_each_outside_run(const SampleRows& rows, std::array<std::size_t, 3> dims, F f) {
  if (rows.is_whole) return;
  const auto [nx, ny, nz] = dims;
  for (std::size_t k = 0; k < nz; ++k) {
    if (k < rows.k_begin || k >= rows.k_end) {
      f(k * ny * nx, ny * nx);
      continue;
    }
    for (std::size_t j = 0; j < ny; ++j) {
      const std::size_t row = (k * ny + j) * nx;
      if (rows.begin[j] > 0) f(row, rows.begin[j]);
      if (rows.end[j] < nx) f(row + rows.end[j], nx - rows.end[j]);
      if (const auto* cut = rows.vane_runs(k, j))
        for (const auto& r : *cut) f(row + r.first, r.second - r.first);
    }
  }
}

// Calls f(value) for every sample voxel.
template <typename F>
void for_each_sample_voxel(const float* image, std::array<std::size_t, 3> dims, const SampleRows& rows, F f) {
  const auto [nx, ny, nz] = dims;
  for (std::size_t k = rows.k_begin; k < rows.k_end; ++k)
    for (std::size_t j = 0; j < ny; ++j) {
      const float* row = image + (k * ny + j) * nx;
      rows.for_each_run(k, j, [&](std::size_t first, std::size_t last) {
        for (std::size_t i = first; i < last; ++i) f(row[i]);
      });
    }
}

// Indices p = 0, step, 2 step, ... below n with keep(p), in increasing order, found on all
// threads (each scans one block; the blocks are joined in order).
template <typename Keep>
std::vector<std::uint32_t> indices_where(std::size_t n, std::size_t step, Keep keep) {
  const std::size_t count = (n + step - 1) / step;
  std::vector<std::vector<std::uint32_t>> parts(static_cast<std::size_t>(omp_get_max_threads()));
#pragma omp parallel num_threads(int(parts.size()))
  {
    auto& part = parts[std::size_t(omp_get_thread_num())];
#pragma omp for schedule(static)
    for (std::size_t c = 0; c < count; ++c)
      if (keep(c * step)) part.push_back(std::uint32_t(c * step));
  }
  std::vector<std::uint32_t> all;
  for (auto& part : parts) all.insert(all.end(), part.begin(), part.end());
  return all;
}

// A first background level for the voxels outside the container, before the levels are
// estimated: the mean of the sample voxels below the sample's mean (pores and particle rims).
double provisional_background(const float* image, std::array<std::size_t, 3> dims, const SampleRows& rows) {
  double sum = 0, count = 0;
  for_each_sample_voxel(image, dims, rows, [&](float v) { sum += v, count += 1; });
  const double mean = count > 0 ? sum / count : 0.0;
  double low = 0, low_count = 0;
  for_each_sample_voxel(image, dims, rows, [&](float v) {
    if (v < mean) low += v, low_count += 1;
  });
  return low_count > 0 ? low / low_count : mean;
}

// Two-class histogram of the smoothed sample voxels: Otsu split, then the mode of each class.
std::pair<double, double> estimate_levels(const float* image, std::array<std::size_t, 3> dims,
                                          const SampleRows& rows) {
  float lo = std::numeric_limits<float>::max(), hi = std::numeric_limits<float>::lowest();
  const auto [nx, ny, nz] = dims;
  // Sixteen running extremes, one per lane: a single one chained each voxel on the last (GCC
  // does not vectorize a float min reduction without -ffast-math).
  constexpr std::size_t kLanes = 16;
#pragma omp parallel for schedule(static) reduction(min : lo) reduction(max : hi)
  for (std::size_t k = rows.k_begin; k < rows.k_end; ++k)
    for (std::size_t j = 0; j < ny; ++j) {
      const float* row = image + (k * ny + j) * nx;
      rows.for_each_run(k, j, [&](std::size_t first, std::size_t last) {
        std::array<float, kLanes> low, high;
        low.fill(lo), high.fill(hi);
        std::size_t i = first;
        for (; i + kLanes <= last; i += kLanes)
          for (std::size_t a = 0; a < kLanes; ++a) low[a] = std::min(low[a], row[i + a]), high[a] = std::max(high[a], row[i + a]);
        for (; i < last; ++i) lo = std::min(lo, row[i]), hi = std::max(hi, row[i]);
        for (std::size_t a = 0; a < kLanes; ++a) lo = std::min(lo, low[a]), hi = std::max(hi, high[a]);
      });
    }
  if (!(lo < hi)) throw std::invalid_argument("segment: the sample region holds no contrast");
  constexpr int kBins = 1024;
  std::vector<double> hist(kBins, 0.0);
  const double scale = (kBins - 1) / std::max(1e-30, double(hi - lo));
  // Counts, so the sum over threads is exact in any order. Neighbouring voxels of the smooth
  // image fall in the same bin, so the voxels count in four tallies in turn: with one, each
  // increment waited on the last.
#pragma omp parallel
  {
    std::vector<std::uint32_t> own(4 * kBins, 0);
#pragma omp for schedule(static) nowait
    for (std::size_t k = rows.k_begin; k < rows.k_end; ++k)
      for (std::size_t j = 0; j < ny; ++j) {
        const float* row = image + (k * ny + j) * nx;
        rows.for_each_run(k, j, [&](std::size_t first, std::size_t last) {
          for (std::size_t i = first; i < last; ++i)
            ++own[(i & 3) * kBins + std::size_t(static_cast<int>((row[i] - lo) * scale))];
        });
      }
#pragma omp critical
    for (int b = 0; b < kBins; ++b)
      for (int tally = 0; tally < 4; ++tally) hist[b] += own[std::size_t(tally * kBins + b)];
  }
  double total = 0, sum_all = 0;
  for (int b = 0; b < kBins; ++b) total += hist[b], sum_all += b * hist[b];
  double w0 = 0, sum0 = 0, best = -1;
  int split = kBins / 2;
  for (int b = 0; b < kBins - 1; ++b) {
    w0 += hist[b];
    sum0 += b * hist[b];
    const double w1 = total - w0;
    if (w0 == 0 || w1 == 0) continue;
    const double m0 = sum0 / w0, m1 = (sum_all - sum0) / w1;
    const double between = w0 * w1 * (m0 - m1) * (m0 - m1);
    if (between > best) best = between, split = b;
  }
  auto mode = [&](int from, int to) {
    int arg = from;
    double top = -1;
    for (int b = from; b <= to; ++b) {
      const double s = hist[b] + 0.5 * ((b > 0 ? hist[b - 1] : 0) + (b + 1 < kBins ? hist[b + 1] : 0));
      if (s > top) top = s, arg = b;
    }
    return lo + arg / scale;
  };
  return {mode(0, split), mode(split + 1, kBins - 1)};
}

// Whether no voxel within Chebyshev distance `window` of (i, j, k) in a grid of `size` beats
// it (beats(a, b, c) for a voxel inside the grid). Shells of growing radius, so most voxels
// are rejected by their first neighbours, and only each shell's surface is visited.
template <typename Beats>
bool is_window_max(long i, long j, long k, int window, std::array<std::size_t, 3> size, Beats beats) {
  const long nx = long(size[0]), ny = long(size[1]), nz = long(size[2]);
  for (long r = 1; r <= window; ++r) {
    const long i0 = std::max(0L, i - r), i1 = std::min(nx - 1, i + r);
    const long j0 = std::max(0L, j - r), j1 = std::min(ny - 1, j + r);
    for (long c = std::max(0L, k - r); c <= std::min(nz - 1, k + r); ++c)
      for (long b = j0; b <= j1; ++b) {
        if (std::labs(c - k) == r || std::labs(b - j) == r) {
          for (long a = i0; a <= i1; ++a)
            if (beats(a, b, c)) return false;
        } else {
          if (i - r >= 0 && beats(i - r, b, c)) return false;
          if (i + r < nx && beats(i + r, b, c)) return false;
        }
      }
  }
  return true;
}

// The maxima of a grid (values at (k * plane + j * row + i) of `data`, the logical size
// `dims`) over windows of Chebyshev radius `window`: f(i, j, k, value) for each voxel with
// is_deep(value) that no voxel of its window beats, in increasing i, then j, for each k (slices
// on all threads). A voxel beats one of the same value too if `ties_to_lower_index` and it
// comes first in the grid, so one voxel of a plateau wins; otherwise every voxel of a top
// plateau is a maximum. Only a voxel its six face neighbours do not beat can be one: those are
// found a row at a time by compares that vectorize (a few per particle, at its top), and only
// they are tested shell by shell. Testing every voxel's first shell had cost 32 ms of the
// distance map of 200^3 and 12 of the binned correlation.
template <class T, class Deep, class F>
void for_each_window_max(const T* data, std::array<std::size_t, 3> dims, std::size_t row, std::size_t plane,
                         int window, bool ties_to_lower_index, Deep is_deep, F f) {
  const std::size_t nx = dims[0], ny = dims[1], nz = dims[2];
  const std::vector<T> outside(nx, std::numeric_limits<T>::lowest());  // beyond the grid: beats nothing deep
#pragma omp parallel
  {
    std::vector<std::uint8_t> is_face_max(nx + 8, 0);  // (8 more: the scan reads 8 at a time)
#pragma omp for schedule(static)
    for (std::size_t k = 0; k < nz; ++k)
      for (std::size_t j = 0; j < ny; ++j) {
        const T* line = data + k * plane + j * row;
        const T* up = j > 0 ? line - row : outside.data();
        const T* down = j + 1 < ny ? line + row : outside.data();
        const T* below = k > 0 ? line - plane : outside.data();
        const T* above = k + 1 < nz ? line + plane : outside.data();
        const T none = std::numeric_limits<T>::lowest();
        // Neighbours before the voxel in the grid (left, up, below) beat it at equal value too
        // with the tie rule; the ones after it only when greater.
        auto test = [&](std::size_t i, T left, T right) __attribute__((always_inline)) {
          const T v = line[i];
          const bool before_ok = ties_to_lower_index ? (v > left) & (v > up[i]) & (v > below[i])
                                                     : (v >= left) & (v >= up[i]) & (v >= below[i]);
          is_face_max[i] = is_deep(v) & before_ok & (v >= right) & (v >= down[i]) & (v >= above[i]);
        };
        if (nx == 1) {
          test(0, none, none);
        } else {
          test(0, none, line[1]);
          for (std::size_t i = 1; i + 1 < nx; ++i) test(i, line[i - 1], line[i + 1]);
          test(nx - 1, line[nx - 2], none);
        }
        for (std::size_t i = 0; i < nx;) {
          std::uint64_t eight;
          std::memcpy(&eight, is_face_max.data() + i, 8);
          if (!eight) {
            i += 8;
            continue;
          }
          for (const std::size_t stop = std::min(nx, i + 8); i < stop; ++i) {
            if (!is_face_max[i]) continue;
            const T value = line[i];
            const std::size_t own = (k * ny + j) * nx + i;
            auto beats = [&](long a, long b, long c) {
              const T w = data[std::size_t(c) * plane + std::size_t(b) * row + std::size_t(a)];
              return w > value ||
                     (ties_to_lower_index && w == value && (std::size_t(c) * ny + std::size_t(b)) * nx + std::size_t(a) < own);
            };
            if (is_window_max(long(i), long(j), long(k), window, dims, beats)) f(i, j, k, value);
          }
        }
      }
  }
}

// Mean of the ideal blurred ball over the ball itself: the noiseless correlation peak.
double ideal_peak(double radius, double sigma) {
  constexpr int kSteps = 400;
  double acc = 0;
  for (int s = 0; s < kSteps; ++s) {
    const double r = (s + 0.5) * radius / kSteps;
    acc += blurred_ball_profile(r, radius, sigma) * r * r;
  }
  return 3.0 * acc * (radius / kSteps) / (radius * radius * radius);
}

std::size_t good_fft_size(std::size_t n) {
  for (;; ++n) {
    std::size_t m = n;
    for (std::size_t f : {2, 3, 5, 7})
      while (m % f == 0) m /= f;
    if (m == 1 && n % 2 == 0) return n;
  }
}

// FFTW's planner is process-wide state; planning is serialized once per process.
void make_planner_thread_safe() {
  static std::once_flag once;
  std::call_once(once, [] {
    fftwf_make_planner_thread_safe();
    fftwf_init_threads();
  });
}

// The correlation is taken on the image binned by `factor` per axis: a ball of the mask's
// size is smooth on that scale (beads ~14 voxels across; the correlation of a blurred ball
// with a ball falls off over a radius), and the FFTs and the maxima search cost 1/8 of the full
// grid's. Masks below kBinnedMinRadius voxels are correlated on the full grid.
constexpr double kBinnedMinRadius = 4.0;

// The padded, in-place real-to-complex layout of the correlation on the binned grid (bx, by,
// bz voxels): padding >= the binned ball radius, x rows of `row` floats.
struct CorrelationLayout {
  std::size_t factor = 1;
  std::size_t bx = 0, by = 0, bz = 0;
  std::size_t nxp = 0, nyp = 0, nzp = 0, row = 0;
  std::size_t floats() const { return row * nyp * nzp; }
};

CorrelationLayout correlation_layout(std::array<std::size_t, 3> dims, double radius) {
  CorrelationLayout l;
  l.factor = radius >= kBinnedMinRadius ? 2 : 1;
  l.bx = (dims[0] + l.factor - 1) / l.factor, l.by = (dims[1] + l.factor - 1) / l.factor,
  l.bz = (dims[2] + l.factor - 1) / l.factor;
  const std::size_t pad = static_cast<std::size_t>(std::ceil(radius / double(l.factor))) + 2;
  l.nxp = good_fft_size(l.bx + pad), l.nyp = good_fft_size(l.by + pad), l.nzp = good_fft_size(l.bz + pad);
  l.row = 2 * (l.nxp / 2 + 1);
  return l;
}

// Correlation of `image` with a ball of radius `radius` voxels normalized to unit mean, on the
// binned grid, by real-to-complex FFT in `buf` (layout.floats() of them). The ball's transform
// is analytic (a band-limited ball), so no kernel array is stored.
struct Correlation {
  const float* data = nullptr;
  std::size_t row = 0, nyp = 0, factor = 1;
  // On the binned grid (binned voxel I holds full voxels factor I .. factor I + factor - 1).
  float binned(std::size_t i, std::size_t j, std::size_t k) const { return data[(k * nyp + j) * row + i]; }
  // At a full-grid voxel: trilinear between the binned voxels' centres.
  float at(std::size_t i, std::size_t j, std::size_t k) const {
    if (factor == 1) return binned(i, j, k);
    const double shift = 0.5 * double(factor - 1), scale = 1.0 / double(factor);
    std::size_t b[3];
    double w[3];
    const std::size_t c[3] = {i, j, k};
    for (int a = 0; a < 3; ++a) {
      const double u = std::max(0.0, (double(c[a]) - shift) * scale);
      b[a] = static_cast<std::size_t>(u), w[a] = u - double(b[a]);
    }
    double sum = 0;
    for (int dk = 0; dk < 2; ++dk)
      for (int dj = 0; dj < 2; ++dj)
        for (int di = 0; di < 2; ++di)
          sum += (di ? w[0] : 1 - w[0]) * (dj ? w[1] : 1 - w[1]) * (dk ? w[2] : 1 - w[2]) *
                 binned(b[0] + std::size_t(di), b[1] + std::size_t(dj), b[2] + std::size_t(dk));
    return static_cast<float>(sum);
  }
};

Correlation correlate_with_ball(const Volume& volume, const SampleRows& rows, const CorrelationLayout& layout,
                                float* buf, double radius, float pad_value, int threads,
                                std::span<const std::uint32_t> overwrite = {}, float overwrite_value = 0.0f) {
  const auto [nx, ny, nz] = volume.dims;
  const std::size_t nxp = layout.nxp, nyp = layout.nyp, nzp = layout.nzp, row = layout.row, f = layout.factor;
  radius /= double(f);
  Correlation c;
  c.data = buf, c.row = row, c.nyp = nyp, c.factor = f;
  make_planner_thread_safe();
  fftwf_plan_with_nthreads(threads);
  auto* spectrum = reinterpret_cast<fftwf_complex*>(buf);
  fftwf_plan forward = fftwf_plan_dft_r2c_3d(int(nzp), int(nyp), int(nxp), buf, spectrum, FFTW_ESTIMATE);
  fftwf_plan backward = fftwf_plan_dft_c2r_3d(int(nzp), int(nyp), int(nxp), spectrum, buf, FFTW_ESTIMATE);
  if (!forward || !backward) throw std::runtime_error("segment: FFTW could not plan the correlation");

  // The binned image at the origin; padding (>= the ball radius) and voxels outside the sample
  // filled with background, so the circular correlation never mixes opposite faces, and the
  // `overwrite` voxels (sorted) with overwrite_value.
  const float mean = 1.0f / float(f * f * f);
#pragma omp parallel
  {
    std::vector<float> line(layout.bx * f);
#pragma omp for schedule(static)
    for (std::size_t kb = 0; kb < nzp; ++kb)
      for (std::size_t jb = 0; jb < nyp; ++jb) {
        float* dst = buf + (kb * nyp + jb) * row;
        if (kb >= layout.bz || jb >= layout.by) {
          std::fill(dst, dst + row, pad_value);
          continue;
        }
        std::fill(dst, dst + layout.bx, 0.0f);
        for (std::size_t dk = 0; dk < f; ++dk)
          for (std::size_t dj = 0; dj < f; ++dj) {
            const std::size_t k = f * kb + dk, j = f * jb + dj;
            std::fill(line.begin(), line.end(), pad_value);
            if (k >= rows.k_begin && k < rows.k_end && j < ny) {
              const float* src = volume.data.data() + volume.index(0, j, k);
              std::copy(src + rows.begin[j], src + rows.end[j], line.begin() + std::ptrdiff_t(rows.begin[j]));
              if (const auto* cut = rows.vane_runs(k, j))
                for (const auto& r : *cut) std::fill(line.begin() + std::ptrdiff_t(r.first), line.begin() + std::ptrdiff_t(r.second), pad_value);
            }
            if (k < nz && j < ny) {
              const std::uint32_t first = std::uint32_t(volume.index(0, j, k));
              for (auto it = std::lower_bound(overwrite.begin(), overwrite.end(), first);
                   it != overwrite.end() && *it < first + nx; ++it)
                line[*it - first] = overwrite_value;
            }
            if (f == 1) {
              std::copy(line.begin(), line.end(), dst);
            } else {
              for (std::size_t i = 0; i < layout.bx; ++i) dst[i] += line[2 * i] + line[2 * i + 1];
            }
          }
        if (f > 1)
          for (std::size_t i = 0; i < layout.bx; ++i) dst[i] *= mean;
        std::fill(dst + layout.bx, dst + row, pad_value);
      }
  }
  fftwf_execute(forward);
  const std::size_t nxh = nxp / 2 + 1;
  const double norm = 1.0 / (double(nxp) * nyp * nzp);
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  // Fourier transform of the unit-mean ball, 3 (sin x - x cos x) / x^3 with x = |k| R, is
  // radial: tabulated once (linear interpolation error < 1e-5) instead of a sin and a cos per
  // frequency.
  constexpr std::size_t kTable = 16384;
  const double x_max = std::numbers::pi * std::sqrt(3.0) * radius * 1.0001, dx = x_max / (kTable - 1);
  std::vector<float> ball_table(kTable + 1);
  for (std::size_t t = 0; t <= kTable; ++t) {
    const double x = double(t) * dx;
    const double ball = x < 1e-3 ? 1.0 - x * x / 10.0 : 3.0 * (std::sin(x) - x * std::cos(x)) / (x * x * x);
    ball_table[t] = static_cast<float>(ball * norm);
  }
#pragma omp parallel for schedule(static)
  for (std::size_t k = 0; k < nzp; ++k) {
    const double kz = kTwoPi * (k <= nzp / 2 ? double(k) : double(k) - double(nzp)) / nzp;
    for (std::size_t j = 0; j < nyp; ++j) {
      const double ky = kTwoPi * (j <= nyp / 2 ? double(j) : double(j) - double(nyp)) / nyp;
      fftwf_complex* line = spectrum + (k * nyp + j) * nxh;
      for (std::size_t i = 0; i < nxh; ++i) {
        const double kx = kTwoPi * double(i) / nxp;
        const double u = std::sqrt(kx * kx + ky * ky + kz * kz) * radius / dx;
        const std::size_t t = std::min(kTable - 1, static_cast<std::size_t>(u));
        const float w = static_cast<float>(u - double(t));
        const float ball = ball_table[t] + w * (ball_table[t + 1] - ball_table[t]);
        line[i][0] *= ball;
        line[i][1] *= ball;
      }
    }
  }
  fftwf_execute(backward);
  fftwf_destroy_plan(forward);
  fftwf_destroy_plan(backward);
  return c;
}

// One pass of the separable squared distance across rows: in is a block of n rows of nx
// values (the rows one step apart along the pass's axis), row r of out (at r * out_stride)
// = min over rows r' of
// in[r'] + (r - r')^2, with background beyond both ends. Only rows with (r - r')^2 below
// out's upper bound in[r] can win, and the squared distances are capped at kMaxDistance2 <
// 256^2, so row r needs only its neighbours within R_r = ceil(sqrt(max_i in[r][i])) <= 256
// (about the largest bead radius): a few whole-row minima, vectorized along the rows. (The
// lower-envelope transform it replaced is O(n) per line but spent ~15 ns a voxel in branches
// and divisions.)
void distance_pass(const std::uint16_t* in, std::uint16_t* out, std::size_t out_stride, std::size_t n,
                   std::size_t nx, std::uint32_t* acc) {
  for (std::size_t r = 0; r < n; ++r) {
    const std::uint16_t* own = in + r * nx;
    std::uint16_t top = 0;
    for (std::size_t i = 0; i < nx; ++i) top = std::max(top, own[i]);
    std::size_t reach = 0;
    while (reach * reach < top) ++reach;
    // Beyond the ends: the nearest outside row, at r + 1 and n - r.
    const std::uint32_t edge = std::uint32_t(std::min((r + 1) * (r + 1), (n - r) * (n - r)));
    for (std::size_t i = 0; i < nx; ++i) acc[i] = std::min<std::uint32_t>(own[i], edge);
    for (std::size_t d = 1; d < reach; ++d) {
      const auto d2 = std::uint32_t(d * d);
      if (r >= d) {
        const std::uint16_t* row = in + (r - d) * nx;
        for (std::size_t i = 0; i < nx; ++i) acc[i] = std::min(acc[i], row[i] + d2);
      }
      if (r + d < n) {
        const std::uint16_t* row = in + (r + d) * nx;
        for (std::size_t i = 0; i < nx; ++i) acc[i] = std::min(acc[i], row[i] + d2);
      }
    }
    std::uint16_t* dst = out + r * out_stride;
    for (std::size_t i = 0; i < nx; ++i) dst[i] = std::uint16_t(std::min<std::uint32_t>(acc[i], kMaxDistance2));
  }
}

// Squared Euclidean distance to the nearest background voxel, in place on a map where the
// foreground holds kInside and background 0. Outside the volume counts as background.
// Separable and exact: 1D distances along x, then distance_pass along y (per slice) and z
// (per xz block of one row index j), each on a contiguous copy.
void distance_transform(std::span<std::uint16_t> map, std::array<std::size_t, 3> dims) {
  const auto [nx, ny, nz] = dims;
  // x: 1D distance run by run, to the nearer end of the voxel's foreground run (a voxel at the
  // row's end is one from the outside); the runs lie between the background's. Two scans, each
  // counting on from the last voxel, had chained every voxel on the one before.
#pragma omp parallel for schedule(static)
  for (std::size_t line = 0; line < ny * nz; ++line) {
    std::uint16_t* row = map.data() + line * nx;
    auto fill_run = [&](std::size_t first, std::size_t last) {
      const std::uint32_t begin = std::uint32_t(first), end = std::uint32_t(last);
      for (std::uint32_t q = begin; q < end; ++q) {
        const std::uint32_t d = std::min<std::uint32_t>(std::min(q - begin + 1, end - q), 255);
        row[q] = static_cast<std::uint16_t>(std::min<std::uint32_t>(d * d, kMaxDistance2));
      }
    };
    std::size_t foreground_from = 0;
    sweep::for_each_zero_run(row, nx, [&](std::size_t first, std::size_t last) {
      fill_run(foreground_from, first);
      foreground_from = last;
    });
    fill_run(foreground_from, nx);
  }
#pragma omp parallel
  {
    std::vector<std::uint16_t> block(std::max(ny, nz) * nx);
    std::vector<std::uint32_t> acc(nx);
    // y: each slice's rows are already contiguous.
#pragma omp for schedule(static)
    for (std::size_t k = 0; k < nz; ++k) {
      std::uint16_t* slice = map.data() + k * nx * ny;
      std::copy_n(slice, nx * ny, block.data());
      distance_pass(block.data(), slice, nx, ny, nx, acc.data());
    }
    // z: the rows of index j of every slice, gathered.
#pragma omp for schedule(static)
    for (std::size_t j = 0; j < ny; ++j) {
      for (std::size_t k = 0; k < nz; ++k) std::copy_n(map.data() + (k * ny + j) * nx, nx, block.data() + k * nx);
      distance_pass(block.data(), map.data() + j * nx, nx * ny, nz, nx, acc.data());
    }
  }
}

}  // namespace

std::vector<std::string> SegmentParams::validate() const {
  std::vector<std::string> p;
  if (!(particle_diameter > 0)) p.push_back("segment: particle_diameter must be > 0 [m]");
  if (!(std::isnan(mask_diameter) || mask_diameter > 0))
    p.push_back("segment: mask_diameter must be > 0 [m] (or NaN for the nominal diameter)");
  if (!(container_radius >= 0 && std::isfinite(container_radius)))
    p.push_back("segment: container_radius must be >= 0 [m] (0: no container)");
  if (!(sample_z_min < sample_z_max))
    p.push_back("segment: need sample_z_min < sample_z_max [m] (the lower and upper piston faces)");
  if (vane_count < 0 || vane_count > 64) p.push_back("segment: vane_count must be in [0, 64]");
  if (vane_count > 0 && !(vane_height > 0 && vane_thickness > 0))
    p.push_back("segment: vanes need vane_height > 0 and vane_thickness > 0 [m]");
  if (vane_count > 0 && !(vane_inner_radius >= 0 && vane_tip_radius > vane_inner_radius && vane_point_length >= 0 &&
                          vane_point_length <= vane_tip_radius - vane_inner_radius))
    p.push_back("segment: vanes need 0 <= vane_inner_radius < vane_tip_radius and a vane_point_length in "
                "[0, vane_tip_radius - vane_inner_radius] [m]");
  if (!(std::isfinite(lower_vane_angle) && std::isfinite(upper_vane_angle)))
    p.push_back("segment: the vane angles must be finite [rad]");
  if (!(psf_sigma >= 0)) p.push_back("segment: psf_sigma must be >= 0 [m]");
  if (!(smoothing_sigma_voxels >= 0)) p.push_back("segment: smoothing_sigma_voxels must be >= 0");
  if (!(marker_min_distance > 0 && marker_min_distance < 1))
    p.push_back("segment: marker_min_distance must be in (0, 1) x d");
  if (!(marker_fraction > 0 && marker_fraction < 1))
    p.push_back("segment: marker_fraction must be in (0, 1)");
  if (!(min_diameter >= 0 && max_diameter > min_diameter))
    p.push_back("segment: need 0 <= min_diameter < max_diameter");
  if (band_voxels < 0 || band_voxels > 20) p.push_back("segment: band_voxels must be in [0, 20]");
  if (std::isnan(background) && !std::isnan(foreground))
    p.push_back("segment: a given foreground needs the background too");
  if (!std::isnan(background) && !std::isnan(foreground) && !(foreground > background))
    p.push_back("segment: foreground must be brighter than background");
  return p;
}

double blurred_ball_profile(double r, double radius, double sigma) {
  if (sigma <= 0) return r < radius ? 1.0 : (r == radius ? 0.5 : 0.0);
  r = std::max(r, 1e-9 * std::max(radius, sigma));
  const double s2 = std::sqrt(2.0) * sigma;
  const double a = 0.5 * (std::erf((radius - r) / s2) + std::erf((radius + r) / s2));
  const double b = sigma / (r * std::sqrt(2.0 * std::numbers::pi)) *
                   (std::exp(-(r - radius) * (r - radius) / (2 * sigma * sigma)) -
                    std::exp(-(r + radius) * (r + radius) / (2 * sigma * sigma)));
  return a - b;
}

Segmentation segment(const Volume& volume, const SegmentParams& params) {
  auto problems = params.validate();
  for (auto& p : volume.validate()) problems.push_back(p);
  if (volume.size() >= (std::size_t(1) << 32)) problems.push_back("segment: volume exceeds 2^32 voxels");
  if (!problems.empty()) throw std::invalid_argument(join(problems));

  const auto [nx, ny, nz] = volume.dims;
  const std::size_t n = volume.size();
  const double v = volume.voxel_size;
  const double radius = 0.5 * params.particle_diameter / v;  // [voxels]
  const double mask_radius =
      0.5 * (std::isnan(params.mask_diameter) ? params.particle_diameter : params.mask_diameter) / v;
  const SampleRows rows = sample_rows(volume, params);
  const sweep::Grid grid{std::uint32_t(nx), std::uint32_t(ny), std::uint32_t(nz)};
  const double psf = params.psf_sigma / v;
  // Voxel integration adds the variance of a unit box (1/12) to the optical blur.
  const double sigma_raw = std::sqrt(psf * psf + 1.0 / 12.0);
  const double sigma_smooth =
      std::sqrt(sigma_raw * sigma_raw + params.smoothing_sigma_voxels * params.smoothing_sigma_voxels);
  int threads = 1;
#ifdef _OPENMP
  threads = omp_get_max_threads();
#endif

  Segmentation out;
  StageClock clock(out.stages);
  // 1. Smooth, estimate grey levels, binarize at the level the blurred ideal ball has on its
  //    true surface (so an isolated particle's iso-surface sits at its radius).
  // One scratch block serves, in turn, as the smoothed image, the FFT buffer and the label
  // volume: each is dead before the next begins, and on this machine's
  // VM the first touch of fresh pages cost as much CPU as the work done in them.
  const CorrelationLayout layout = correlation_layout(volume.dims, mask_radius);
  const std::size_t scratch_bytes = std::max(layout.floats(), n) * sizeof(float);
  const auto scratch = sweep::huge_block(scratch_bytes);
  const auto map_block = sweep::huge_block(n * sizeof(std::uint16_t));
  const std::span<std::uint16_t> map(::new (map_block.get()) std::uint16_t[n], n);
  double bg = params.background, fg = params.foreground;
  {
    const std::span<float> smooth(::new (scratch.get()) float[n], n);
#pragma omp parallel for schedule(static)
    for (std::size_t k = 0; k < nz; ++k)
      std::memcpy(smooth.data() + k * nx * ny, volume.data.data() + k * nx * ny, nx * ny * sizeof(float));
    if (!rows.is_whole) {
      const float outside =
          static_cast<float>(std::isnan(bg) ? provisional_background(volume.data.data(), volume.dims, rows) : bg);
      for_each_outside_run(rows, volume.dims, [&](std::size_t first, std::size_t count) {
        std::fill_n(smooth.begin() + std::ptrdiff_t(first), count, outside);
      });
    }
    gaussian_blur(smooth, volume.dims, params.smoothing_sigma_voxels);
    clock.mark("smooth");
    if (std::isnan(bg))
      std::tie(bg, fg) = estimate_levels(smooth.data(), volume.dims, rows);
    else if (std::isnan(fg))
      fg = estimate_levels(smooth.data(), volume.dims, rows).second;
    clock.mark("levels");
    const double threshold = bg + (fg - bg) * blurred_ball_profile(radius, radius, sigma_smooth);
    out.threshold = threshold;
    const float t = static_cast<float>(threshold);
#pragma omp parallel for schedule(static)
    for (std::size_t p = 0; p < n; ++p) map[p] = smooth[p] > t ? kInside : 0;
    for_each_outside_run(rows, volume.dims, [&](std::size_t first, std::size_t count) {
      std::fill_n(map.begin() + std::ptrdiff_t(first), count, std::uint16_t(0));
    });
    clock.mark("binarize");
  }

  // 2. Holes (background not connected to the volume border) become foreground, so a hollow
  //    particle is one solid label. The hole voxels are remembered: they count as solid.
  std::vector<std::uint32_t> hole_voxels;
  if (params.fill_holes) {
    hole_voxels = sweep::holes(map, grid);
    for (auto p : hole_voxels) map[p] = kInside;
    clock.mark("hole fill");
  }

  // 3. Markers: local maxima of the correlation with the ideal ball (the mask) above half its
  //    ideal peak, inside the foreground, at least marker_min_distance apart, searched on the
  //    binned grid. Ties on plateaus go to the lower linear index, so exactly one voxel of a
  //    plateau wins.
  struct Candidate {
    float value;
    std::uint32_t p;
    sweep::Centre centre;  // sub-voxel, for the watershed's tie rule
  };
  std::vector<Candidate> candidates;
  {
    const double peak = ideal_peak(mask_radius, sigma_raw);
    out.marker_threshold = bg + params.marker_fraction * peak * (fg - bg);
    // Filled holes count as solid: the correlation is taken with them at the foreground level,
    // so a hollow particle's peak is a full particle's peak (otherwise the flank of a solid
    // neighbour outshines it and the shell loses its marker to that neighbour). One FFT pair:
    // a dense packing encloses pores, so there are holes in most volumes.
    float* const buffer = ::new (scratch.get()) float[layout.floats()];
    const Correlation c = correlate_with_ball(volume, rows, layout, buffer, mask_radius, static_cast<float>(bg),
                                              threads, hole_voxels, static_cast<float>(fg));
    clock.mark("correlation");
    const float mt = static_cast<float>(out.marker_threshold);
    // Relative to the mask, i.e. the smallest particles: two small ones in contact keep a
    // marker each. The search runs on the binned grid.
    const std::size_t f = layout.factor, bx = layout.bx, by = layout.by, bz = layout.bz;
    const int window = std::max(1, static_cast<int>(std::lround(params.marker_min_distance * 2 * mask_radius)));
    const int binned_window = std::max(1, static_cast<int>(std::lround(double(window) / double(f))));

    // A binned maximum's full-grid voxel: the vertex of the parabola through it and its two
    // neighbours along each axis (the correlation is smooth over a bin), rounded.
    auto refine = [&](std::size_t i, std::size_t j, std::size_t k, sweep::Centre& centre) {
      const std::size_t b[3] = {i, j, k}, size[3] = {bx, by, bz}, full[3] = {nx, ny, nz};
      std::size_t at[3];
      for (int a = 0; a < 3; ++a) {
        double offset = 0;
        if (f > 1 && b[a] > 0 && b[a] + 1 < size[a]) {
          std::size_t lo[3] = {i, j, k}, hi[3] = {i, j, k};
          --lo[a], ++hi[a];
          const double m = c.binned(lo[0], lo[1], lo[2]), z = c.binned(i, j, k), p = c.binned(hi[0], hi[1], hi[2]);
          const double curvature = m - 2 * z + p;
          if (curvature < 0) offset = std::clamp(0.5 * (m - p) / curvature, -0.5, 0.5);
        }
        const double x = std::clamp(double(f) * (double(b[a]) + offset) + 0.5 * double(f - 1), 0.0, double(full[a] - 1));
        at[a] = static_cast<std::size_t>(std::lround(x));
        centre[std::size_t(a)] = static_cast<std::int32_t>(std::lround(x * sweep::kSubvoxel));
      }
      return volume.index(at[0], at[1], at[2]);
    };
    std::vector<std::vector<Candidate>> per_slice(std::max(nz, bz));
    for_each_window_max(
        c.data, {bx, by, bz}, c.row, c.row * c.nyp, binned_window, true, [&](float value) { return value > mt; },
        [&](std::size_t i, std::size_t j, std::size_t k, float value) {
          sweep::Centre centre;
          const std::size_t p = refine(i, j, k, centre);
          if (map[p] != 0) per_slice[k].push_back({value, static_cast<std::uint32_t>(p), centre});
        });
    for (auto& s : per_slice) candidates.insert(candidates.end(), s.begin(), s.end());
    clock.mark("correlation maxima");

    // 4. Distance map, and its local maxima as candidates too. A bead much smaller than its
    //    neighbour has no correlation maximum of its own: the mask centred on it takes in the
    //    neighbour's flank, which rises towards the neighbour, so the small bead is a bump on
    //    the large one's slope (polydisperse test: 8 voxels against 18.8). Its distance map
    //    still peaks at its centre, above the neck. Maxima shallower than half the mask radius
    //    are surface roughness, not particles.
    distance_transform(map, volume.dims);
    clock.mark("distance map");
    const auto min_depth2 = static_cast<std::uint16_t>(std::ceil(0.25 * mask_radius * mask_radius));
    // The integer map has plateaus, and another particle's slope passes through the same value
    // within the window, so an index tie rule could leave a plateau without a winner: every
    // voxel of a plateau is a candidate, and the rule below keeps one per particle.
    for (auto& slice : per_slice) slice.clear();
    for_each_window_max(
        map.data(), volume.dims, nx, nx * ny, window, false, [&](std::uint16_t value) { return value >= min_depth2; },
        [&](std::size_t i, std::size_t j, std::size_t k, std::uint16_t) {
          const float correlation = c.at(i, j, k);  // (interpolated: only for the few maxima)
          if (correlation > mt)
            per_slice[k].push_back({correlation, static_cast<std::uint32_t>(volume.index(i, j, k)),
                                    {std::int32_t(i) * sweep::kSubvoxel, std::int32_t(j) * sweep::kSubvoxel,
                                     std::int32_t(k) * sweep::kSubvoxel}});
        });
    for (auto& s : per_slice) candidates.insert(candidates.end(), s.begin(), s.end());
    clock.mark("distance maxima");
  }

  // 5. Marker-based watershed on -distance (priority flood, 6-connected, front by front within
  //    a level, so the result depends on nothing but the data).
  // One marker per particle whatever its size: a particle much wider than the mask has a flat
  // correlation that peaks wherever the noise puts it. A candidate lies in a stronger marker's
  // particle when it is within the larger of their distances to the background (two particles
  // in contact have their centres r1 + r2 apart, beyond either radius), or when the straight
  // line between them never comes closer to the background than the nearer of the two ends,
  // less kChordSlack voxels: inside a convex particle the distance to the surface is concave
  // along any chord, while between two particles it falls to the neck between them. (The
  // first rule alone left markers on both sides of the centre of the largest beads, a third
  // of a radius off: split beads were most of the false positives of the widest size range.)
  std::vector<Candidate> markers;
  {
    constexpr double kChordSlack = 0.5, kChordMinimum = 2.0;  // [voxels]: the integer map's rounding
    std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
      return a.value > b.value || (a.value == b.value && a.p < b.p);
    });
    std::uint16_t reach2 = 1;
    for (const Candidate& m : candidates) reach2 = std::max(reach2, map[m.p]);
    // Candidates further apart than the sum of their distances to the background are in
    // different particles; the cells cover that range.
    const std::size_t cell = static_cast<std::size_t>(std::ceil(2.0 * std::sqrt(double(reach2)) + 1.0));
    const std::size_t cx = nx / cell + 1, cy = ny / cell + 1, cz = nz / cell + 1;
    auto at = [&](long i, long j, long k) { return map[(std::size_t(k) * ny + std::size_t(j)) * nx + std::size_t(i)]; };
    auto same_particle = [&](long i, long j, long k, std::uint32_t q) {
      const long qi = long(q % nx), qj = long((q / nx) % ny), qk = long(q / (nx * ny));
      const long di = qi - i, dj = qj - j, dk = qk - k;
      const long dist2 = di * di + dj * dj + dk * dk;
      const long own2 = long(at(i, j, k)), other2 = long(map[q]);
      if (dist2 < std::max(own2, other2)) return true;
      const double own = std::sqrt(double(own2)), other = std::sqrt(double(other2));
      const double dist = std::sqrt(double(dist2));
      if (dist > own + other + 1.0) return false;
      // Ends this close to the background (specks, slivers) have no interior to test a chord in.
      const double low = std::min(own, other);
      if (low < kChordMinimum) return false;
      const double floor2 = std::pow(low - kChordSlack, 2);
      const int steps = static_cast<int>(std::ceil(2.0 * dist));  // half-voxel steps
      for (int s = 1; s < steps; ++s) {
        const double t = double(s) / steps;
        const long a = std::lround(double(i) + t * double(di)), b = std::lround(double(j) + t * double(dj)),
                   c = std::lround(double(k) + t * double(dk));
        if (double(at(a, b, c)) < floor2) return false;
      }
      return true;
    };
    std::vector<std::vector<std::uint32_t>> cells(cx * cy * cz);
    for (const Candidate& m : candidates) {
      const long i = long(m.p % nx), j = long((m.p / nx) % ny), k = long(m.p / (nx * ny));
      const long ci = i / long(cell), cj = j / long(cell), ck = k / long(cell);
      bool is_inside_another = false;
      for (long c3 = std::max(0L, ck - 1); c3 <= std::min(long(cz) - 1, ck + 1) && !is_inside_another; ++c3)
        for (long c2 = std::max(0L, cj - 1); c2 <= std::min(long(cy) - 1, cj + 1) && !is_inside_another; ++c2)
          for (long c1 = std::max(0L, ci - 1); c1 <= std::min(long(cx) - 1, ci + 1) && !is_inside_another; ++c1)
            for (std::uint32_t q : cells[(std::size_t(c3) * cy + std::size_t(c2)) * cx + std::size_t(c1)])
              if (same_particle(i, j, k, q)) {
                is_inside_another = true;
                break;
              }
      if (is_inside_another) continue;
      cells[(std::size_t(ck) * cy + std::size_t(cj)) * cx + std::size_t(ci)].push_back(m.p);
      markers.push_back(m);
    }
  }
  // Labels in scan order, as before.
  std::sort(markers.begin(), markers.end(), [](const Candidate& a, const Candidate& b) { return a.p < b.p; });
  std::vector<std::uint32_t> seeds(markers.size());
  std::vector<sweep::Centre> seed_centres(markers.size());
  for (std::size_t m = 0; m < markers.size(); ++m) seeds[m] = markers[m].p, seed_centres[m] = markers[m].centre;
  clock.mark("markers");
  // While flooding, a voxel's label word holds what the flood asks of it, so each neighbour
  // costs one random read (sweep::flood_markers).
  const std::span<std::int32_t> labels(::new (scratch.get()) std::int32_t[n], n);
  auto is_unreached = [](std::int32_t l) { return l < 0; };
  if (markers.size() >= std::size_t(sweep::kMaxLabel)) throw std::runtime_error("segment: too many markers");
  sweep::flood_markers(labels, map, grid, seeds, seed_centres, 1);
  clock.mark("flood");
  std::int32_t next_label = std::int32_t(markers.size());
  {
    // Foreground components no marker reached (hollow shells with a weak correlation, small
    // fragments) get one label each; the size filter decides on them.
    std::vector<std::uint32_t> component;
    for (std::size_t p : indices_where(n, 1, [&](std::size_t q) { return is_unreached(labels[q]); })) {
      if (!is_unreached(labels[p])) continue;
      labels[p] = ++next_label;
      component.assign(1, static_cast<std::uint32_t>(p));
      for (std::size_t head = 0; head < component.size(); ++head) {
        const std::size_t q = component[head];
        const std::size_t i = q % nx, j = (q / nx) % ny, k = q / (nx * ny);
        auto visit = [&](std::size_t r) {
          if (is_unreached(labels[r]))
            labels[r] = next_label, component.push_back(static_cast<std::uint32_t>(r));
        };
        if (i > 0) visit(q - 1);
        if (i + 1 < nx) visit(q + 1);
        if (j > 0) visit(q - nx);
        if (j + 1 < ny) visit(q + nx);
        if (k > 0) visit(q - nx * ny);
        if (k + 1 < nz) visit(q + nx * ny);
      }
    }
  }
  out.markers = static_cast<std::size_t>(next_label);
  // Voxels outside the container are set aside like contested ones: no band grows into them
  // and neither the grey centres nor the background level see them.
  for_each_outside_run(rows, volume.dims, [&](std::size_t first, std::size_t count) {
    std::fill_n(labels.begin() + std::ptrdiff_t(first), count, kContested);
  });

  // 6. Grey tail: each label grows band_voxels into the background, one layer at a time from
  //    the label surfaces. A voxel reached by two labels in the same layer is contested and
  //    given to neither: any tie rule would shift both centres the same way.
  clock.mark("unmarked components");
  sweep::grow_band(labels, grid, params.band_voxels);
  clock.mark("grey band");
  for (auto p : hole_voxels) labels[p] = -labels[p];  // negative: a filled hole of |label|

  // 7. Grey levels refined on the segmentation: background from voxels beyond every band,
  //    foreground from voxels deep inside the binary (3 sigma from its surface). Medians:
  //    robust against hollow interiors and stray structures. Taken from fine histograms (bins
  //    of 1/8192 of the first estimate's contrast, interpolated within the median's bin) of
  //    every voxel in one pass, where selecting the middle of a subsample cost more than all
  //    the counting.
  {
    const double depth = std::ceil(3.0 * sigma_smooth) + 1.0;
    const std::uint16_t deep = static_cast<std::uint16_t>(std::min(65534.0, depth * depth));
    constexpr int kPerContrast = 8192, kBins = 9 * kPerContrast;  // from bg - 4 (fg - bg) to fg + 4 (fg - bg)
    const double lo = bg - 4 * (fg - bg), bin = (fg - bg) / kPerContrast;
    std::vector<std::uint64_t> far(kBins, 0), inner(kBins, 0);
#pragma omp parallel
    {
      std::vector<std::uint32_t> own_far(kBins, 0), own_inner(kBins, 0);
      auto bin_of = [&](float value) { return std::clamp(static_cast<int>((value - lo) / bin), 0, kBins - 1); };
#pragma omp for schedule(static) nowait
      for (std::size_t p = 0; p < n; ++p) {
        if (!labels[p]) ++own_far[std::size_t(bin_of(volume.data[p]))];
        else if (labels[p] > 0 && map[p] >= deep) ++own_inner[std::size_t(bin_of(volume.data[p]))];
      }
#pragma omp critical
      for (int b = 0; b < kBins; ++b) far[std::size_t(b)] += own_far[std::size_t(b)], inner[std::size_t(b)] += own_inner[std::size_t(b)];
    }
    auto median = [&](const std::vector<std::uint64_t>& hist) -> std::optional<double> {
      std::uint64_t total = 0;
      for (auto c : hist) total += c;
      if (total < 1000) return std::nullopt;
      const double half = 0.5 * double(total);
      double below = 0;
      for (int b = 0; b < kBins; ++b) {
        const double c = double(hist[std::size_t(b)]);
        if (below + c >= half) return lo + (b + (half - below) / c) * bin;
        below += c;
      }
      return lo + kBins * bin;
    };
    const auto far_median = median(far), inner_median = median(inner);
    if (std::isnan(params.background) && far_median) bg = *far_median;
    if (std::isnan(params.foreground) && inner_median) fg = *inner_median;
  }
  out.background = bg, out.foreground = fg;
  clock.mark("refined levels");
  const double contrast = fg - bg;
  // The background near a piston face is not the pores' alone: the face, blurred by the
  // imaging, adds (piston - bg) * erfc(distance / (sqrt 2 sigma)) / 2 to the first voxels of
  // the sample. Per slice, subtracted from the grey weights. The piston's grey is the median of
  // its body (sample rows of the slices beyond the face).
  std::vector<double> face_background(nz, 0.0);
  // The vanes' blur likewise, per voxel near a vane (same piston grey): the blurred plate
  // (across and along it) times the blurred band of its height. Without it a bead beside a
  // vane brighter than PEEK was pulled 0.16 voxel towards it (test: segment_vane_test).
  struct VaneFace {
    double z_lo = 0, z_hi = 0, angle = 0, excess = 0;  // [voxels], [rad], [grey]
  };
  std::vector<VaneFace> vane_faces;
  const double reach = std::ceil(4.0 * sigma_raw);
  {
    auto add_face = [&](std::size_t k_first, std::size_t k_last, double face, double vane_top,
                        double vane_angle) {  // body slices; face, vane top [voxels]
      std::vector<float> body;
      for (std::size_t k = k_first; k < k_last; ++k)
        for (std::size_t j = 0; j < ny; j += 2)
          for (std::size_t i = rows.begin[j]; i < rows.end[j]; i += 2) body.push_back(volume.data[volume.index(i, j, k)]);
      if (body.size() < 100) return;
      std::nth_element(body.begin(), body.begin() + std::ptrdiff_t(body.size() / 2), body.end());
      const double excess = double(body[body.size() / 2]) - bg;
      if (params.vane_count > 0)
        vane_faces.push_back({std::min(face, vane_top), std::max(face, vane_top), vane_angle, excess});
      for (std::size_t k = rows.k_begin; k < rows.k_end; ++k) {
        const double distance = std::abs(double(k) - face);
        if (distance <= reach)
          face_background[k] += excess * 0.5 * std::erfc(distance / (std::sqrt(2.0) * sigma_raw));
      }
    };
    const double z0 = volume.origin[2], height = params.vane_height / v;
    if (rows.k_begin > 0 && std::isfinite(params.sample_z_min))
      add_face(0, rows.k_begin, (params.sample_z_min - z0) / v, (params.sample_z_min - z0) / v + height,
               params.lower_vane_angle);
    if (rows.k_end < nz && std::isfinite(params.sample_z_max))
      add_face(rows.k_end, nz, (params.sample_z_max - z0) / v, (params.sample_z_max - z0) / v - height,
               params.upper_vane_angle);
  }
  std::vector<char> is_near_vanes(nz, 0);
  for (const VaneFace& f : vane_faces)
    for (std::size_t k = 0; k < nz; ++k) is_near_vanes[k] |= double(k) > f.z_lo - reach && double(k) < f.z_hi + reach;
  const double axis_i = (params.container_x - volume.origin[0]) / v, axis_j = (params.container_y - volume.origin[1]) / v;
  const double half_thickness = 0.5 * params.vane_thickness / v, spread = std::sqrt(2.0) * sigma_raw;
  const double vane_inner = params.vane_inner_radius / v, vane_point = params.vane_point_length / v;
  const double vane_tip = (params.container_radius > 0 ? std::min(params.vane_tip_radius, params.container_radius)
                                                       : params.vane_tip_radius) / v;
  auto vane_background = [&](double i, double j, double k) {
    double sum = 0;
    for (const VaneFace& f : vane_faces) {
      const double in_height = 0.5 * (std::erf((f.z_hi - k) / spread) - std::erf((f.z_lo - k) / spread));
      if (in_height < 1e-6) continue;
      double on_plate = 0;  // the vanes may meet at the axis: the nearest one counts
      for (int q = 0; q < params.vane_count; ++q) {
        const double phi = f.angle + 2 * std::numbers::pi * q / params.vane_count;
        const double c = std::cos(phi), s = std::sin(phi), u = i - axis_i, w = j - axis_j;
        const double along = c * u + s * w, across = -s * u + c * w;
        if (std::abs(across) > half_thickness + reach || along < vane_inner - reach || along > vane_tip + reach)
          continue;
        // Blurred across the local half width (narrowing over a pointed tip: a separable
        // approximation of the blurred wedge, exact away from the point) and along the vane.
        const double width = vane_point > 0 ? half_thickness * std::clamp((vane_tip - along) / vane_point, 0.0, 1.0)
                                            : half_thickness;
        const double a = 0.5 * (std::erf((width - across) / spread) + std::erf((width + across) / spread));
        const double b = 0.5 * (std::erf((along - vane_inner) / spread) + std::erf((vane_tip - along) / spread));
        on_plate = std::max(on_plate, a * b);
      }
      sum += f.excess * in_height * on_plate;
    }
    return sum;
  };

  // 8. Per-label sums: grey-weighted centre with weight (I - bg) (filled holes weigh a full
  //    contrast), envelope volume, voxel count, exposed faces, bounding box.
  const std::size_t nl = static_cast<std::size_t>(next_label) + 1;
  struct Sums {
    double w = 0, wx = 0, wy = 0, wz = 0;
    std::int64_t count = 0, faces = 0;
    std::array<std::int32_t, 6> box{INT32_MAX, INT32_MAX, INT32_MAX, INT32_MIN, INT32_MIN, INT32_MIN};
  };
  std::vector<Sums> sums(nl);
#pragma omp parallel
  {
    std::vector<Sums> local(nl);
    // Exposed faces = 6 count - 2 pairs, each pair of binary face neighbours of one label
    // counted once, from its lower voxel. The pairs of each voxel of a row first, from the
    // binary's labels (0 off it) of the row, the next row and the next slice: compares that
    // vectorize, where testing each neighbour in the runs below branched on every one.
    std::vector<std::uint32_t> key_here(nx), key_down(nx), key_above(nx);
    std::vector<std::uint8_t> pairs_of(nx);
    auto binary_labels = [&](std::size_t row, std::vector<std::uint32_t>& key) {
      for (std::size_t i = 0; i < nx; ++i) {
        const std::int32_t l = labels[row + i];  // (never kContested on the binary)
        const std::uint32_t magnitude = l < 0 ? 0u - std::uint32_t(l) : std::uint32_t(l);
        key[i] = map[row + i] ? magnitude : 0u;
      }
    };
    // Row by row, in runs of one label word: the sums of a run are added to its label once.
#pragma omp for schedule(static) nowait
    for (std::size_t k = 0; k < nz; ++k)
      for (std::size_t j = 0; j < ny; ++j) {
        const std::size_t row = volume.index(0, j, k);
        const std::int32_t* lab = labels.data() + row;
        const float* grey = volume.data.data() + row;
        const std::uint16_t* fore = map.data() + row;
        const double base = bg + face_background[k];
        if (j == 0) binary_labels(row, key_here);
        else std::swap(key_here, key_down);  // the last row's next row
        if (j + 1 < ny) binary_labels(row + nx, key_down);
        else std::fill(key_down.begin(), key_down.end(), 0u);
        if (k + 1 < nz) binary_labels(row + nx * ny, key_above);
        else std::fill(key_above.begin(), key_above.end(), 0u);
        for (std::size_t i = 0; i + 1 < nx; ++i)
          pairs_of[i] = std::uint8_t((key_here[i] == key_here[i + 1]) + (key_here[i] == key_down[i]) +
                                     (key_here[i] == key_above[i]));
        pairs_of[nx - 1] = std::uint8_t((key_here[nx - 1] == key_down[nx - 1]) + (key_here[nx - 1] == key_above[nx - 1]));
        for (std::size_t i = 0; i < nx;) {
          const std::int32_t raw = lab[i];
          if (!raw || raw == kContested) {
            ++i;
            continue;
          }
          const std::int32_t l = std::abs(raw);
          double w_sum = 0, wi_sum = 0;
          std::int64_t count = 0, pairs = 0;  // binary voxels, and their pairs
          std::size_t first_fore = nx, last_fore = 0;
          std::size_t e = i;
          for (; e < nx && lab[e] == raw; ++e) {
            const double w = raw < 0 ? contrast
                                     : grey[e] - base -
                                           (is_near_vanes[k] ? vane_background(double(e), double(j), double(k)) : 0.0);
            w_sum += w, wi_sum += w * double(e);
            if (!fore[e]) continue;  // band voxels: grey only
            ++count;
            first_fore = std::min(first_fore, e), last_fore = e;
            pairs += pairs_of[e];
          }
          const std::int64_t faces = 6 * count - 2 * pairs;
          Sums& s = local[std::size_t(l)];
          s.w += w_sum, s.wx += wi_sum, s.wy += w_sum * double(j), s.wz += w_sum * double(k);
          if (count > 0) {
            s.count += count, s.faces += faces;
            const std::int32_t lo[3] = {std::int32_t(first_fore), std::int32_t(j), std::int32_t(k)};
            const std::int32_t hi[3] = {std::int32_t(last_fore), std::int32_t(j), std::int32_t(k)};
            for (int a = 0; a < 3; ++a) s.box[a] = std::min(s.box[a], lo[a]), s.box[a + 3] = std::max(s.box[a + 3], hi[a]);
          }
          i = e;
        }
      }
#pragma omp critical
    for (std::size_t l = 0; l < nl; ++l) {
      Sums& s = sums[l];
      const Sums& t = local[l];
      s.w += t.w, s.wx += t.wx, s.wy += t.wy, s.wz += t.wz, s.count += t.count, s.faces += t.faces;
      for (int a = 0; a < 3; ++a)
        s.box[a] = std::min(s.box[a], t.box[a]), s.box[a + 3] = std::max(s.box[a + 3], t.box[a + 3]);
    }
  }

  clock.mark("label sums");
  // 9. Particles, size filter (d_eq outside [min, max] x d is an artefact).
  const double voxel_volume = v * v * v;
  const double d_min = params.min_diameter * params.particle_diameter,
               d_max = params.max_diameter * params.particle_diameter;
  std::vector<char> keep(nl, 0);
  double total_volume = 0, removed_volume = 0;
  for (std::size_t l = 1; l < nl; ++l) {
    const Sums& s = sums[l];
    if (s.count == 0) continue;
    const double vol = std::max(0.0, s.w / contrast) * voxel_volume;
    const double d_eq = std::cbrt(6.0 * vol / std::numbers::pi);
    total_volume += vol;
    if (!(s.w > 0) || d_eq < d_min) {
      ++out.removed_small, removed_volume += vol;
      continue;
    }
    if (d_eq > d_max) {
      ++out.removed_large, removed_volume += vol;
      continue;
    }
    keep[l] = 1;
    out.particles.id.push_back(std::int64_t(l));
    out.particles.x.push_back(volume.position(0, s.wx / s.w));
    out.particles.y.push_back(volume.position(1, s.wy / s.w));
    out.particles.z.push_back(volume.position(2, s.wz / s.w));
    out.particles.radius.push_back(0.5 * d_eq);
    out.particles.material.push_back(-1);
    out.volume.push_back(vol);
    out.voxel_count.push_back(s.count);
    const double area = 2.0 / 3.0 * double(s.faces);
    out.sphericity.push_back(std::cbrt(std::numbers::pi) * std::pow(6.0 * double(s.count), 2.0 / 3.0) / area);
    out.bounding_box.push_back(s.box);
  }
  out.removed_volume_fraction = total_volume > 0 ? removed_volume / total_volume : 0.0;
  if (params.keep_labels) {
#pragma omp parallel for schedule(static)
    for (std::size_t p = 0; p < n; ++p) {
      const std::int32_t l = map[p] ? std::abs(labels[p]) : 0;
      labels[p] = (l && keep[l]) ? l : 0;
    }
    out.labels.assign(labels.begin(), labels.end());
  }
  clock.mark("particles");
  return out;
}

}  // namespace vmst::analysis
