#include "vmst/xray/backproject.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <vector>

#include <Eigen/Core>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace vmst::xray {

namespace {

constexpr int kViewBlock = 8;         // views accumulated per pass over a slice
constexpr float kMaxPermuteSlope = 1.9f;  // 16 voxels then span <= 30 detector samples

// A view's projection in voxel-index form: h(ix, iy, iz) = base + ix dx + iy dy + iz dz,
// (i, j) = (h0 / h2, h1 / h2); weight = kappa2 / h2^2 for cone beam (FDK), 1 for parallel.
struct VoxelMap {
  Eigen::Vector3d base, dx, dy, dz;
  double kappa2 = 1;
  bool is_cone = false;
};

VoxelMap voxel_map(const ScanGeometry& scan, const VolumeGeometry& volume, int view) {
  const Projection p = scan.projection(view);
  VoxelMap map;
  const Vec3 origin = volume.voxel_centre(0, 0, 0);
  map.base = p.m.leftCols<3>() * origin + p.m.col(3);
  map.dx = p.m.col(0) * volume.voxel_size;
  map.dy = p.m.col(1) * volume.voxel_size;
  map.dz = p.m.col(2) * volume.voxel_size;
  map.is_cone = scan.beam == Beam::cone;
  if (map.is_cone) {
    const double kappa = scan.source_axis_distance(view) / scan.source_detector_distance(view);
    map.kappa2 = kappa * kappa;
  }
  return map;
}

// j does not change within a slice (parallel beam, axis not tilted).
bool is_row_constant(const VoxelMap& map, const VolumeGeometry& volume) {
  return !map.is_cone && std::abs(map.dx.y()) * volume.nx + std::abs(map.dy.y()) * volume.ny < 1e-6;
}

// Bilinear sample of a view's row window; zero outside the detector.
inline float sample(const float* rows, int row_begin, int row_end, int columns, float i, float j) {
  const float fi0 = std::floor(i), fj0 = std::floor(j);
  const int i0 = int(fi0), j0 = int(fj0);
  const float fi = i - fi0, fj = j - fj0;
  float value = 0;
  for (int b = 0; b < 2; ++b) {
    const int jj = j0 + b;
    if (jj < row_begin || jj >= row_end) continue;
    const float* row = rows + std::size_t(jj - row_begin) * columns;
    const float wj = b ? fj : 1 - fj;
    if (i0 >= 0 && i0 < columns) value += wj * (1 - fi) * row[i0];
    if (i0 + 1 >= 0 && i0 + 1 < columns) value += wj * fi * row[i0 + 1];
  }
  return value;
}

// Rows of kViewBlock views copied with zero margins, so that a 32-sample window read at any
// base within the margins stays inside the buffer; one extra zero row stands for every row off
// the window.
struct PaddedBlock {
  int margin = 0, stride = 0, rows = 0, row_begin = 0;
  std::vector<float> data;  // [view in block][row (rows = the zero row)][stride]
  const float* row(int b, int j) const {
    const int r = j >= row_begin && j < row_begin + rows ? j - row_begin : rows;
    return data.data() + (std::size_t(b) * (rows + 1) + r) * stride + margin;
  }
};

// Sample at (i, j) by the scalar rule, for blocks the vector kernel cannot take.
inline float scalar_term(const VoxelMap& m, const float* rows, const RowWindow& window, int columns, float hx,
                         float hy, float hz, float scale) {
  const float inverse = 1.0f / hz;
  const float weight = m.is_cone ? float(m.kappa2) * scale * inverse * inverse : scale;
  return weight * sample(rows, window.row_begin, window.row_end, columns, hx * inverse, hy * inverse);
}

// The projective kernel (cone beam, tilted axes: j varies along an image row). Along a row,
// i and j are monotonic in x, so 16 voxels span lanes 0 and 15: when they cover <= 30 samples
// and at most two detector cells vertically, three rows' 32-sample windows and permutes replace
// the gathers; otherwise the block falls back to scalar sampling.
void backproject_projective_row(const std::vector<VoxelMap>& maps, int k0, int block, const PaddedBlock& padded,
                                const RowWindow& window, int columns, const VolumeGeometry& volume, int iy, int iz,
                                float scale, float* out) {
  const std::size_t view_size = std::size_t(window.row_end - window.row_begin) * columns;
  const int nx = volume.nx;
  float hx0[kViewBlock], hy0[kViewBlock], hz0[kViewBlock], dhx[kViewBlock], dhy[kViewBlock], dhz[kViewBlock];
  float weight_scale[kViewBlock];
  for (int b = 0; b < block; ++b) {
    const VoxelMap& m = maps[k0 + b];
    const Eigen::Vector3d h = m.base + iy * m.dy + iz * m.dz;
    hx0[b] = float(h.x()), hy0[b] = float(h.y()), hz0[b] = float(h.z());
    dhx[b] = float(m.dx.x()), dhy[b] = float(m.dx.y()), dhz[b] = float(m.dx.z());
    weight_scale[b] = m.is_cone ? float(m.kappa2) * scale : scale;
  }
  int x0 = 0;
#if defined(__AVX512F__)
  const __m512 lane = _mm512_setr_ps(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m512i one = _mm512_set1_epi32(1);
  const __m512 two = _mm512_set1_ps(2.0f);
  for (; x0 + 16 <= nx; x0 += 16) {
    // Two accumulators (even and odd views) halve the dependency chain of the sums.
    __m512 sums[2] = {_mm512_loadu_ps(out + x0), _mm512_setzero_ps()};
    const __m512 x = _mm512_add_ps(lane, _mm512_set1_ps(float(x0)));
    for (int b = 0; b < block; ++b) {
      const VoxelMap& m = maps[k0 + b];
      // 1 / w by the 14-bit reciprocal and one Newton step (relative error ~1e-7).
      const __m512 w = _mm512_fmadd_ps(x, _mm512_set1_ps(dhz[b]), _mm512_set1_ps(hz0[b]));
      const __m512 estimate = _mm512_mask_rcp14_ps(w, 0xffff, w);
      const __m512 inverse = _mm512_mul_ps(estimate, _mm512_fnmadd_ps(w, estimate, two));
      const __m512 i = _mm512_mul_ps(_mm512_fmadd_ps(x, _mm512_set1_ps(dhx[b]), _mm512_set1_ps(hx0[b])), inverse);
      const __m512 j = _mm512_mul_ps(_mm512_fmadd_ps(x, _mm512_set1_ps(dhy[b]), _mm512_set1_ps(hy0[b])), inverse);
      const __m512 i_floor = _mm512_mask_roundscale_ps(i, 0xffff, i, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
      const __m512 j_floor = _mm512_mask_roundscale_ps(j, 0xffff, j, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
      // Monotonic along the row: the extremes are lanes 0 and 15.
      const __m512i last = _mm512_set1_epi32(15);
      const float i_first = _mm512_cvtss_f32(i_floor), i_last = _mm512_cvtss_f32(_mm512_mask_permutexvar_ps(i_floor, 0xffff, last, i_floor));
      const float j_first = _mm512_cvtss_f32(j_floor), j_last = _mm512_cvtss_f32(_mm512_mask_permutexvar_ps(j_floor, 0xffff, last, j_floor));
      const int base = static_cast<int>(std::min(i_first, i_last));
      const int i_top = static_cast<int>(std::max(i_first, i_last));
      const int row_low = static_cast<int>(std::min(j_first, j_last));
      const int row_high = static_cast<int>(std::max(j_first, j_last));
      if (i_top - base > 30 || row_high - row_low > 1 || base < -padded.margin ||
          base + 32 > columns + padded.margin) {
        const float* rows = window.data.data() + (k0 + b) * view_size;
        alignas(64) float term[16];
        for (int l = 0; l < 16; ++l) {
          const float xs = float(x0 + l);
          term[l] = scalar_term(m, rows, window, columns, std::fmaf(xs, dhx[b], hx0[b]), std::fmaf(xs, dhy[b], hy0[b]),
                                std::fmaf(xs, dhz[b], hz0[b]), scale);
        }
        sums[b & 1] = _mm512_add_ps(sums[b & 1], _mm512_load_ps(term));
        continue;
      }
      const __m512i index = _mm512_sub_epi32(_mm512_mask_cvttps_epi32(one, 0xffff, i_floor), _mm512_set1_epi32(base));
      const __m512i next = _mm512_add_epi32(index, one);
      const __m512 fi = _mm512_sub_ps(i, i_floor), fj = _mm512_sub_ps(j, j_floor);
      // Linear interpolation along i on detector row r.
      auto along = [&](int r) {
        const float* row = padded.row(b, r) + base;
        const __m512 w0 = _mm512_loadu_ps(row), w1 = _mm512_loadu_ps(row + 16);
        const __m512 left = _mm512_permutex2var_ps(w0, index, w1), right = _mm512_permutex2var_ps(w0, next, w1);
        return _mm512_fmadd_ps(fi, _mm512_sub_ps(right, left), left);
      };
      __m512 lower = along(row_low), upper = along(row_low + 1);
      if (row_high > row_low) {
        // Lanes in the next cell up use rows (low + 1, low + 2).
        const __mmask16 in_next = _mm512_cmp_ps_mask(j_floor, _mm512_set1_ps(float(row_low)), _CMP_GT_OQ);
        const __m512 top = along(row_low + 2);
        lower = _mm512_mask_blend_ps(in_next, lower, upper);
        upper = _mm512_mask_blend_ps(in_next, upper, top);
      }
      const __m512 value = _mm512_fmadd_ps(fj, _mm512_sub_ps(upper, lower), lower);
      const __m512 weight =
          m.is_cone ? _mm512_mul_ps(_mm512_set1_ps(weight_scale[b]), _mm512_mul_ps(inverse, inverse))
                    : _mm512_set1_ps(weight_scale[b]);
      sums[b & 1] = _mm512_fmadd_ps(weight, value, sums[b & 1]);
    }
    _mm512_storeu_ps(out + x0, _mm512_add_ps(sums[0], sums[1]));
  }
#endif
  for (int ix = x0; ix < nx; ++ix) {
    float sum = 0;
    for (int b = 0; b < block; ++b) {
      const float xs = float(ix);
      sum += scalar_term(maps[k0 + b], window.data.data() + (k0 + b) * view_size, window, columns,
                         std::fmaf(xs, dhx[b], hx0[b]), std::fmaf(xs, dhy[b], hy0[b]), std::fmaf(xs, dhz[b], hz0[b]),
                         scale);
    }
    out[ix] += sum;
  }
}

// The parallel-beam kernel for one slice: rows blended once per view, then linear
// interpolation along image rows, kViewBlock views per sweep over the slice.
void backproject_parallel_slice(const std::vector<VoxelMap>& maps, const RowWindow& window, int columns,
                                const VolumeGeometry& volume, int iz, int margin, float scale, float* slice,
                                std::vector<float>& blended) {
  const std::size_t view_size = std::size_t(window.row_end - window.row_begin) * columns;
  const int stride = columns + 2 * margin;
  const int views = static_cast<int>(maps.size());
  const int nx = volume.nx;
  for (int k0 = 0; k0 < views; k0 += kViewBlock) {
    const int block = std::min(kViewBlock, views - k0);
    float slope[kViewBlock], start[kViewBlock], start_dy[kViewBlock];
    const float* row[kViewBlock];
    for (int b = 0; b < block; ++b) {
      const VoxelMap& m = maps[k0 + b];
      const Eigen::Vector3d h = m.base + iz * m.dz;
      const double j = h.y();
      const int j0 = static_cast<int>(std::floor(j));
      const float fj = float(j - j0);
      float* out = blended.data() + std::size_t(b) * stride + margin;
      const float* rows = window.data.data() + (k0 + b) * view_size;
      const bool has0 = j0 >= window.row_begin && j0 < window.row_end;
      const bool has1 = j0 + 1 >= window.row_begin && j0 + 1 < window.row_end;
      const float* r0 = rows + std::size_t(j0 - window.row_begin) * columns;
      const float* r1 = r0 + columns;
      for (int i = 0; i < columns; ++i)
        out[i] = scale * ((has0 ? (1 - fj) * r0[i] : 0.0f) + (has1 ? fj * r1[i] : 0.0f));
      slope[b] = float(m.dx.x());
      start[b] = float(h.x());
      start_dy[b] = float(m.dy.x());
      row[b] = out;
    }
    for (int iy = 0; iy < volume.ny; ++iy) {
      float* image = slice + std::size_t(iy) * nx;
      float s0[kViewBlock];
      for (int b = 0; b < block; ++b) s0[b] = start[b] + float(iy) * start_dy[b];
      int x0 = 0;
#if defined(__AVX512F__)
      const __m512 lane = _mm512_setr_ps(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
      const __m512i one = _mm512_set1_epi32(1);
      for (; x0 + 16 <= nx; x0 += 16) {
        __m512 acc = _mm512_loadu_ps(image + x0);
        for (int b = 0; b < block; ++b) {
          const float s = std::fmaf(float(x0), slope[b], s0[b]);
          const __m512 position = _mm512_fmadd_ps(lane, _mm512_set1_ps(slope[b]), _mm512_set1_ps(s));
          // Lowest position of the 16, computed exactly as its lane is.
          const float lowest = slope[b] >= 0 ? s : std::fmaf(15.0f, slope[b], s);
          const int base = static_cast<int>(std::floor(lowest));
          const float* window16 = row[b] + base;
          const __m512 w0 = _mm512_loadu_ps(window16), w1 = _mm512_loadu_ps(window16 + 16);
          // Masked forms with a defined source: GCC 12 warns on the unmasked ones' undefined source.
          const __m512 floor = _mm512_mask_roundscale_ps(position, 0xffff, position,
                                                         _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
          const __m512i index = _mm512_sub_epi32(_mm512_mask_cvttps_epi32(one, 0xffff, floor), _mm512_set1_epi32(base));
          const __m512 fraction = _mm512_sub_ps(position, floor);
          const __m512 left = _mm512_permutex2var_ps(w0, index, w1);
          const __m512 right = _mm512_permutex2var_ps(w0, _mm512_add_epi32(index, one), w1);
          acc = _mm512_add_ps(acc, _mm512_fmadd_ps(fraction, _mm512_sub_ps(right, left), left));
        }
        _mm512_storeu_ps(image + x0, acc);
      }
#endif
      for (int ix = x0; ix < nx; ++ix) {
        float sum = 0;
        for (int b = 0; b < block; ++b) {
          const float position = std::fmaf(float(ix), slope[b], s0[b]);
          const float floor = std::floor(position);
          const int i0 = static_cast<int>(floor);
          const float fraction = position - floor;
          sum += row[b][i0] + fraction * (row[b][i0 + 1] - row[b][i0]);
        }
        image[ix] += sum;
      }
    }
  }
}

#if defined(__AVX512F__)
constexpr int kLanes = 16;          // slices per vector in the column kernel
constexpr int kColumnViews = 8;     // views accumulated per pass over a chunk of rows
constexpr int kTopMargin = 2;       // zero rows above and below the window in the transposed
constexpr int kBottomMargin = 2;    // block; a 32-sample read may run on into the next column,
constexpr int kReadSlack = 32;      // whose samples are never selected (slack after the end)

// The depth w and the detector column i do not change along z (cone beam or parallel beam
// with an untilted axis and v along z), so j is affine in iz with slope dz_j / w.
bool is_column_constant(const VoxelMap& map) {
  return std::abs(map.dz.x()) + std::abs(map.dz.z()) <= 1e-12 * std::abs(map.dz.y());
}

// The views' row windows transposed to [view][column + 1][margin + row]: a voxel
// column (16 slices of one (ix, iy)) then reads two contiguous runs of 32 samples, the
// detector columns i0 and i0 + 1. Column -1 and columns >= columns are zero. Compact (4 zero
// rows per column): kColumnViews views of it stay in L2.
struct TransposedBlock {
  int columns = 0, row_begin = 0, rows = 0;
  int row_stride = 0;     // margin + rows + margin
  int column_count = 0;   // columns + 3: one zero column before, two after
  std::vector<float> data;
  std::size_t view_stride() const { return std::size_t(column_count) * row_stride; }
};

// Per view and voxel of a 16-voxel run along x: where its 16-slice column reads the block.
struct ColumnStart {
  alignas(64) std::int32_t offset[kColumnViews][kLanes];  // in the view's transposed rows
  alignas(64) float near[kColumnViews][kLanes];    // weight x (1 - fraction along the row): column i0
  alignas(64) float far[kColumnViews][kLanes];     // weight x fraction: column i0 + 1
  alignas(64) float j[kColumnViews][kLanes];       // row of slice 0 relative to the read base
  alignas(64) float slope[kColumnViews][kLanes];   // row step per slice
  __mmask16 is_scalar[kColumnViews];               // voxels whose read leaves the block
};

// One view's term for the 16 slices of a voxel column starting at p in the transposed block.
// The weight is folded into the column blend: lo = w (1 - fi) a + w fi c.
inline __m512 column_term(const float* p, int row_stride, float near_weight, float far_weight, float j_value,
                          float slope_value) {
  const __m512 lane = _mm512_setr_ps(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m512i one = _mm512_set1_epi32(1);
  const __m512 near = _mm512_set1_ps(near_weight), far = _mm512_set1_ps(far_weight);
  const __m512 lo = _mm512_fmadd_ps(far, _mm512_loadu_ps(p + row_stride), _mm512_mul_ps(near, _mm512_loadu_ps(p)));
  const __m512 hi =
      _mm512_fmadd_ps(far, _mm512_loadu_ps(p + row_stride + 16), _mm512_mul_ps(near, _mm512_loadu_ps(p + 16)));
  // Interpolate along the 32 rows: index floor(j) and fraction j - floor(j) (vreduceps).
  const __m512 j = _mm512_fmadd_ps(lane, _mm512_set1_ps(slope_value), _mm512_set1_ps(j_value));
  const __m512i index = _mm512_mask_cvt_roundps_epi32(one, __mmask16(-1), j, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
  const __m512 fraction = _mm512_mask_reduce_ps(j, 0xffff, j, _MM_FROUND_TO_NEG_INF);
  const __m512 row0 = _mm512_permutex2var_ps(lo, index, hi);
  const __m512 row1 = _mm512_permutex2var_ps(lo, _mm512_add_epi32(index, one), hi);
  return _mm512_fmadd_ps(fraction, _mm512_sub_ps(row1, row0), row0);
}

// The column kernel for one run of voxels (iy, x0 .. x0 + 15) and slices z0 .. z0 + count - 1:
// accumulates into acc[(ix - x0) * 16 + slice lane]. Per view and voxel the depth, column,
// fraction, weight and row slope are computed once (16 voxels at a time, exact division), then
// every slice costs two column reads, two permutes and a few multiply-adds.
void backproject_column_run(const std::vector<VoxelMap>& maps, int k0, int block, const TransposedBlock& t,
                            const RowWindow& window, int columns, int iy, int z0, int count, int x0, int run,
                            float scale, ColumnStart& s, float* acc) {
  const __m512 lane = _mm512_setr_ps(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m512i one = _mm512_set1_epi32(1);
  const __m512 last_lane = _mm512_set1_ps(float(count - 1));
  const __m512 x = _mm512_add_ps(lane, _mm512_set1_ps(float(x0)));
  const __mmask16 in_run = __mmask16((1u << run) - 1);
  __mmask16 any_scalar = 0;
  for (int b = 0; b < block; ++b) {
    const VoxelMap& m = maps[k0 + b];
    const Eigen::Vector3d h = m.base + iy * m.dy + z0 * m.dz;
    const __m512 w = _mm512_fmadd_ps(x, _mm512_set1_ps(float(m.dx.z())), _mm512_set1_ps(float(h.z())));
    const __m512 inverse = _mm512_mask_div_ps(w, 0xffff, _mm512_set1_ps(1.0f), w);
    const __m512 i = _mm512_mul_ps(_mm512_fmadd_ps(x, _mm512_set1_ps(float(m.dx.x())), _mm512_set1_ps(float(h.x()))), inverse);
    const __m512 j = _mm512_mul_ps(_mm512_fmadd_ps(x, _mm512_set1_ps(float(m.dx.y())), _mm512_set1_ps(float(h.y()))), inverse);
    const __m512 slope = _mm512_mul_ps(_mm512_set1_ps(float(m.dz.y())), inverse);
    const __m512 i_floor = _mm512_mask_roundscale_ps(i, 0xffff, i, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
    const __m512 j_floor = _mm512_mask_roundscale_ps(j, 0xffff, j, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
    // Rows relative to floor(j) of slice 0; the read base is the lowest row any slice touches.
    const __m512 j_fraction = _mm512_sub_ps(j, j_floor);
    const __m512 j_last = _mm512_fmadd_ps(last_lane, slope, j_fraction);
    const __m512 low = _mm512_mask_roundscale_ps(j_last, 0xffff, _mm512_mask_min_ps(j_fraction, 0xffff, j_fraction, j_last),
                                                  _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
    const __m512 j_relative = _mm512_sub_ps(j_fraction, low);
    // The slices' rows, exactly as column_term computes them, must index 0 .. 31 of the read.
    const __m512 relative_last = _mm512_fmadd_ps(last_lane, slope, j_relative);
    const __m512 bottom = _mm512_mask_min_ps(j_relative, 0xffff, j_relative, relative_last);
    const __m512 top = _mm512_mask_max_ps(j_relative, 0xffff, j_relative, relative_last);
    const __mmask16 rows_fit = _mm512_cmp_ps_mask(bottom, _mm512_setzero_ps(), _CMP_GE_OQ) &
                               _mm512_cmp_ps_mask(top, _mm512_set1_ps(31.0f), _CMP_LT_OQ);
    // Read base and the last row selected (floor(top) + 1) within the column with its margins;
    // columns off the detector read a zero pair.
    const __m512 base_float = _mm512_sub_ps(_mm512_add_ps(j_floor, low), _mm512_set1_ps(float(t.row_begin - kTopMargin)));
    const __m512 last_row = _mm512_add_ps(
        base_float, _mm512_mask_roundscale_ps(top, 0xffff, top, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC));
    const __mmask16 base_fits = _mm512_cmp_ps_mask(base_float, _mm512_setzero_ps(), _CMP_GE_OQ) &
                                _mm512_cmp_ps_mask(last_row, _mm512_set1_ps(float(t.row_stride - 2)), _CMP_LE_OQ);
    const __m512i base = _mm512_mask_cvttps_epi32(one, 0xffff, base_float);
    __m512i column = _mm512_mask_cvttps_epi32(one, 0xffff, i_floor);
    const __mmask16 off = _mm512_cmp_epi32_mask(column, _mm512_set1_epi32(-1), _MM_CMPINT_LT) |
                          _mm512_cmp_epi32_mask(column, _mm512_set1_epi32(columns), _MM_CMPINT_NLT);
    column = _mm512_mask_mov_epi32(column, off, _mm512_set1_epi32(columns));
    const __mmask16 is_scalar = ~(rows_fit & base_fits) & in_run;
    const __m512i offset =
        _mm512_add_epi32(_mm512_mullo_epi32(_mm512_add_epi32(column, one), _mm512_set1_epi32(t.row_stride)), base);
    _mm512_store_si512(s.offset[b], _mm512_mask_mov_epi32(offset, is_scalar, _mm512_setzero_si512()));
    const __m512 weight = m.is_cone ? _mm512_mul_ps(_mm512_set1_ps(float(m.kappa2) * scale), _mm512_mul_ps(inverse, inverse))
                                    : _mm512_set1_ps(scale);
    const __m512 far = _mm512_mul_ps(weight, _mm512_sub_ps(i, i_floor));
    _mm512_store_ps(s.near[b], _mm512_sub_ps(weight, far));
    _mm512_store_ps(s.far[b], far);
    _mm512_store_ps(s.j[b], j_relative);
    _mm512_store_ps(s.slope[b], slope);
    s.is_scalar[b] = is_scalar;
    any_scalar |= is_scalar;
  }
  const std::size_t view_size = std::size_t(window.row_end - window.row_begin) * columns;
  const float* data[kColumnViews];
  for (int b = 0; b < block; ++b) data[b] = t.data.data() + (k0 + b) * t.view_stride();
  for (int l = 0; l < run; ++l) {
    // Two accumulators (even and odd views) halve the dependency chain of the sums.
    __m512 even = _mm512_load_ps(acc + l * kLanes), odd = _mm512_setzero_ps();
    int b = 0;
    if (!((any_scalar >> l) & 1)) {
      for (; b + 1 < block; b += 2) {
        even = _mm512_add_ps(even, column_term(data[b] + s.offset[b][l], t.row_stride, s.near[b][l], s.far[b][l],
                                               s.j[b][l], s.slope[b][l]));
        odd = _mm512_add_ps(odd, column_term(data[b + 1] + s.offset[b + 1][l], t.row_stride, s.near[b + 1][l],
                                             s.far[b + 1][l], s.j[b + 1][l], s.slope[b + 1][l]));
      }
    }
    for (; b < block; ++b) {
      if ((s.is_scalar[b] >> l) & 1) {
        const VoxelMap& m = maps[k0 + b];
        alignas(64) float term[kLanes] = {};
        for (int z = 0; z < count; ++z) {
          const Eigen::Vector3d h = m.base + (x0 + l) * m.dx + iy * m.dy + (z0 + z) * m.dz;
          term[z] = scalar_term(m, window.data.data() + (k0 + b) * view_size, window, columns, float(h.x()),
                                float(h.y()), float(h.z()), scale);
        }
        odd = _mm512_add_ps(odd, _mm512_load_ps(term));
      } else {
        odd = _mm512_add_ps(odd, column_term(data[b] + s.offset[b][l], t.row_stride, s.near[b][l], s.far[b][l],
                                             s.j[b][l], s.slope[b][l]));
      }
    }
    _mm512_store_ps(acc + l * kLanes, _mm512_add_ps(even, odd));
  }
}

// Slab [z_begin, z_end) by the column kernel. Every view's rows are transposed once (the block
// is ~1.15 times the row window); then each thread takes kChunkRows rows (group, iy) at a time
// and accumulates them over all views, kColumnViews at a time, in its own [row][ix][slice]
// buffer: two barriers per slab, so a busy machine does not stall the threads view by view.
void backproject_columns(const std::vector<VoxelMap>& maps, const RowWindow& window, int columns,
                         const VolumeGeometry& volume, int z_begin, int z_end, float scale, std::span<float> volume_slab) {
  constexpr int kChunkRows = 32;
  const int nx = volume.nx, ny = volume.ny, views = static_cast<int>(maps.size());
  const int groups = (z_end - z_begin + kLanes - 1) / kLanes;
  const int runs = (nx + kLanes - 1) / kLanes;
  const std::size_t run_size = std::size_t(kLanes) * kLanes;  // 16 voxels x 16 slices
  const std::size_t row_size = runs * run_size;
  TransposedBlock t;
  t.columns = columns;
  t.row_begin = window.row_begin;
  t.rows = window.row_end - window.row_begin;
  t.row_stride = kTopMargin + t.rows + kBottomMargin;
  t.column_count = columns + 3;
  t.data.assign(views * t.view_stride() + kReadSlack, 0.0f);
  const std::size_t view_size = std::size_t(t.rows) * columns;
#pragma omp parallel
  {
#pragma omp for schedule(static)
    for (int k = 0; k < views; ++k)
      for (int i = 0; i < columns; ++i) {
        const float* from = window.data.data() + k * view_size + i;
        float* to = t.data.data() + k * t.view_stride() + std::size_t(i + 1) * t.row_stride + kTopMargin;
        for (int r = 0; r < t.rows; ++r) to[r] = from[std::size_t(r) * columns];
      }
    auto starts = std::make_unique<ColumnStart>();
    std::vector<float, Eigen::aligned_allocator<float>> acc(kChunkRows * row_size);
#pragma omp for schedule(dynamic, 1)
    for (int chunk = 0; chunk < groups * ny; chunk += kChunkRows) {
      const int chunk_end = std::min(groups * ny, chunk + kChunkRows);
      std::fill(acc.begin(), acc.end(), 0.0f);
      for (int k0 = 0; k0 < views; k0 += kColumnViews) {
        const int block = std::min(kColumnViews, views - k0);
        for (int gy = chunk; gy < chunk_end; ++gy) {
          const int group = gy / ny, iy = gy % ny;
          const int z0 = z_begin + group * kLanes, count = std::min(kLanes, z_end - z0);
          for (int r = 0; r < runs; ++r)
            backproject_column_run(maps, k0, block, t, window, columns, iy, z0, count, r * kLanes,
                                   std::min(kLanes, nx - r * kLanes), scale, *starts,
                                   acc.data() + std::size_t(gy - chunk) * row_size + r * run_size);
        }
      }
      // Back to [slice][iy][ix].
      for (int gy = chunk; gy < chunk_end; ++gy) {
        const int group = gy / ny, iy = gy % ny;
        const int z0 = group * kLanes, count = std::min(kLanes, z_end - z_begin - z0);
        const float* row = acc.data() + std::size_t(gy - chunk) * row_size;
        for (int ix = 0; ix < nx; ++ix) {
          const float* from = row + (ix / kLanes) * run_size + (ix % kLanes) * kLanes;
          for (int z = 0; z < count; ++z) volume_slab[(std::size_t(z0 + z) * ny + iy) * nx + ix] += from[z];
        }
      }
    }
  }
}
#endif

}  // namespace

std::pair<int, int> rows_for_slices(const ScanGeometry& scan, const VolumeGeometry& volume, int z_begin, int z_end) {
  double j_min = 1e300, j_max = -1e300;
  const double half = 0.5 * volume.voxel_size;
  const Vec3 lo = volume.voxel_centre(0, 0, z_begin) - Vec3(half, half, half);
  const Vec3 hi = volume.voxel_centre(volume.nx - 1, volume.ny - 1, z_end - 1) + Vec3(half, half, half);
  for (int k = 0; k < scan.view_count(); ++k) {
    const Projection p = scan.projection(k);
    for (int corner = 0; corner < 8; ++corner) {
      const Vec3 x(corner & 1 ? hi.x() : lo.x(), corner & 2 ? hi.y() : lo.y(), corner & 4 ? hi.z() : lo.z());
      const double j = p(x).y();
      j_min = std::min(j_min, j);
      j_max = std::max(j_max, j);
    }
  }
  const int first = std::clamp(static_cast<int>(std::floor(j_min)), 0, scan.rows);
  const int last = std::clamp(static_cast<int>(std::floor(j_max)) + 2, 0, scan.rows);
  return {first, std::max(first, last)};
}

void backproject(const ScanGeometry& scan, const VolumeGeometry& volume, int z_begin, int z_end,
                 const RowWindow& window, float scale, std::span<float> volume_slab, Kernel kernel) {
  const int columns = scan.columns;
  const std::size_t slice_size = std::size_t(volume.nx) * volume.ny;
  if (volume_slab.size() < slice_size * (z_end - z_begin) ||
      window.data.size() < std::size_t(scan.view_count()) * (window.row_end - window.row_begin) * columns)
    throw std::invalid_argument("backproject: slab or row window too small");
  std::vector<VoxelMap> maps;
  bool is_parallel_fast = kernel == Kernel::fastest;
  [[maybe_unused]] bool is_column_fast = kernel == Kernel::fastest;  // used with AVX-512 only
  for (int k = 0; k < scan.view_count(); ++k) {
    maps.push_back(voxel_map(scan, volume, k));
    is_parallel_fast = is_parallel_fast && is_row_constant(maps.back(), volume) &&
                       std::abs(maps.back().dx.x()) <= kMaxPermuteSlope;
#if defined(__AVX512F__)
    is_column_fast = is_column_fast && is_column_constant(maps.back());
#else
    is_column_fast = false;
#endif
  }
  if (is_parallel_fast) {
    // Zero margins wide enough for every voxel of a slice, plus the 32-sample window.
    double i_min = 0, i_max = columns - 1;
    for (const VoxelMap& m : maps)
      for (int corner = 0; corner < 4; ++corner) {
        const double i = m.base.x() + (corner & 1 ? volume.nx - 1 : 0) * m.dx.x() + (corner & 2 ? volume.ny - 1 : 0) * m.dy.x();
        i_min = std::min(i_min, i);
        i_max = std::max(i_max, i);
      }
    const int margin = static_cast<int>(std::ceil(std::max(-i_min, i_max - columns))) + 40;
#pragma omp parallel
    {
      std::vector<float> blended(std::size_t(kViewBlock) * (columns + 2 * margin), 0.0f);
#pragma omp for schedule(dynamic, 1)
      for (int iz = z_begin; iz < z_end; ++iz)
        backproject_parallel_slice(maps, window, columns, volume, iz, margin, scale,
                                   volume_slab.data() + (iz - z_begin) * slice_size, blended);
    }
#if defined(__AVX512F__)
  } else if (is_column_fast) {
    backproject_columns(maps, window, columns, volume, z_begin, z_end, scale, volume_slab);
#endif
  } else {
    // Margins from the slab's corners on every view, capped: blocks beyond them fall back.
    double i_min = 0, i_max = columns - 1;
    const double half = 0.5 * volume.voxel_size;
    const Vec3 lo = volume.voxel_centre(0, 0, z_begin) - Vec3(half, half, half);
    const Vec3 hi = volume.voxel_centre(volume.nx - 1, volume.ny - 1, z_end - 1) + Vec3(half, half, half);
    for (int k = 0; k < scan.view_count(); ++k) {
      const Projection p = scan.projection(k);
      for (int corner = 0; corner < 8; ++corner) {
        const double i = p(Vec3(corner & 1 ? hi.x() : lo.x(), corner & 2 ? hi.y() : lo.y(),
                                corner & 4 ? hi.z() : lo.z())).x();
        i_min = std::min(i_min, i);
        i_max = std::max(i_max, i);
      }
    }
    PaddedBlock padded;
    padded.margin = std::min(256, static_cast<int>(std::ceil(std::max(-i_min, i_max - columns))) + 40);
    padded.stride = columns + 2 * padded.margin;
    padded.rows = window.row_end - window.row_begin;
    padded.row_begin = window.row_begin;
    padded.data.assign(std::size_t(kViewBlock) * (padded.rows + 1) * padded.stride, 0.0f);
    const std::size_t view_size = std::size_t(padded.rows) * columns;
    const int views = scan.view_count();
    for (int k0 = 0; k0 < views; k0 += kViewBlock) {
      const int block = std::min(kViewBlock, views - k0);
      for (int b = 0; b < block; ++b)
        for (int r = 0; r < padded.rows; ++r)
          std::copy_n(window.data.data() + (k0 + b) * view_size + std::size_t(r) * columns, columns,
                      padded.data.data() + (std::size_t(b) * (padded.rows + 1) + r) * padded.stride + padded.margin);
#pragma omp parallel for schedule(dynamic, 4) collapse(2)
      for (int iz = z_begin; iz < z_end; ++iz)
        for (int iy = 0; iy < volume.ny; ++iy)
          backproject_projective_row(maps, k0, block, padded, window, columns, volume, iy, iz, scale,
                                     volume_slab.data() + (iz - z_begin) * slice_size + std::size_t(iy) * volume.nx);
    }
  }
}

void forward_project_voxels(const ScanGeometry& scan, const VolumeGeometry& volume, int z_begin, int z_end,
                            std::span<const float> volume_slab, int row_begin, int row_end, std::span<float> window) {
  const int columns = scan.columns;
  const std::size_t view_size = std::size_t(row_end - row_begin) * columns;
  for (int k = 0; k < scan.view_count(); ++k) {
    const VoxelMap m = voxel_map(scan, volume, k);
    float* rows = window.data() + k * view_size;
    for (int iz = z_begin; iz < z_end; ++iz)
      for (int iy = 0; iy < volume.ny; ++iy)
        for (int ix = 0; ix < volume.nx; ++ix) {
          const Eigen::Vector3d h = m.base + ix * m.dx + iy * m.dy + iz * m.dz;
          const double i = h.x() / h.z(), j = h.y() / h.z();
          const double weight = m.is_cone ? m.kappa2 / (h.z() * h.z()) : 1.0;
          const double value =
              weight * volume_slab[(std::size_t(iz - z_begin) * volume.ny + iy) * volume.nx + ix];
          const int i0 = static_cast<int>(std::floor(i)), j0 = static_cast<int>(std::floor(j));
          const double fi = i - i0, fj = j - j0;
          for (int b = 0; b < 2; ++b)
            for (int a = 0; a < 2; ++a) {
              const int ii = i0 + a, jj = j0 + b;
              if (ii < 0 || ii >= columns || jj < row_begin || jj >= row_end) continue;
              rows[std::size_t(jj - row_begin) * columns + ii] +=
                  float(value * (a ? fi : 1 - fi) * (b ? fj : 1 - fj));
            }
        }
  }
}

}  // namespace vmst::xray
