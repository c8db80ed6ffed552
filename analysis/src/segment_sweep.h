// The segmentation's sweeps over a voxel grid (6-connected), parallel and deterministic: the
// marker flood of the watershed, the hole fill (background not connected to the border) and
// the grey band grown around the labels. The flood runs front by front; within a front the
// threads claim voxels with atomic compare-exchange, and a voxel claimed twice in one front is
// decided by a rule that does not depend on the order of the claims. The band sweeps the whole
// grid once per layer, each voxel decided from the layer before; the hole fill joins sets. So
// the result is the same for any number of threads (test: segment_details_test, labels for 1,
// 2 and 3 threads).
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <memory>
#include <span>
#include <vector>

#ifdef __SSE2__
#include <emmintrin.h>
#endif

namespace vmst::analysis::sweep {

// Label words shared with segment.cpp.
constexpr std::int32_t kContested = std::numeric_limits<std::int32_t>::min();  // band voxel of two labels
constexpr std::int32_t kMaxLabel = std::int32_t(1) << 30;  // labels are 1 .. kMaxLabel - 1

// A seed's centre in 1/kSubvoxel voxel units (voxel (i, j, k) is at kSubvoxel * (i, j, k)).
constexpr std::int32_t kSubvoxel = 64;
using Centre = std::array<std::int32_t, 3>;

struct Grid {
  std::uint32_t nx = 0, ny = 0, nz = 0;  // below 2^32 voxels in all: 32-bit index arithmetic
  std::size_t size() const { return std::size_t(nx) * ny * nz; }
};

// Volume-sized blocks on 2 MB boundaries, advised as transparent huge pages: on this VM a
// fresh 4 kB page cost ~15 us at first touch, and the floods' random reads miss the TLB less.
struct BlockFree {
  void operator()(void* p) const { std::free(p); }
};
std::unique_ptr<void, BlockFree> huge_block(std::size_t bytes);

// Marker-based priority flood (the watershed) on the levels of distance2, the squared
// distance to the background: level = max(distance2) - distance2, 0 flooded first. labels is
// written whole: 0 on the background (distance 0), a label on every foreground voxel a seed
// reaches, and -1 - level on the foreground no seed reaches. Seed s (a foreground voxel) gets
// label first_label + s and starts at its own level. Levels are flooded in order; within a
// level, front by front from the voxels already reached: a voxel goes to the first front that
// reaches it, and among the labels reaching it in that front to the one whose seed centre
// (seed_centres[s], sub-voxel) is nearest (then the smallest label). A voxel reached from a
// higher level waits for its own; one of a lower (or the same) level is flooded in the current
// one.
void flood_markers(std::span<std::int32_t> labels, std::span<const std::uint16_t> distance2, Grid grid,
                   std::span<const std::uint32_t> seeds, std::span<const Centre> seed_centres,
                   std::int32_t first_label);

// Bit b of the result: whether lo <= d[b] <= lo + span, for the min(count, 64) voxels from d
// (an unsigned compare, d - lo <= span, by saturating subtraction: SSE2 has none; GCC built such a
// mask a voxel at a time, 7 instructions each).
inline std::uint64_t in_range_mask(const std::uint16_t* d, std::size_t count, std::uint16_t lo, std::uint16_t span) {
  std::uint64_t mask = 0;
  std::size_t b = 0;
#ifdef __SSE2__
  const __m128i low = _mm_set1_epi16(std::int16_t(lo)), top = _mm_set1_epi16(std::int16_t(span));
  const __m128i zero = _mm_setzero_si128();
  auto in_range = [&](std::size_t o) {
    const __m128i x = _mm_sub_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(d + o)), low);
    return _mm_cmpeq_epi16(_mm_subs_epu16(x, top), zero);
  };
  for (; b + 16 <= count && b < 64; b += 16)
    mask |= std::uint64_t(std::uint32_t(_mm_movemask_epi8(_mm_packs_epi16(in_range(b), in_range(b + 8))))) << b;
#endif
  for (; b < count && b < 64; ++b) mask |= std::uint64_t(std::uint16_t(d[b] - lo) <= span) << b;
  return mask;
}

// f(first, last) for each run [first, last) of zeros of line[0, n), in order: from the bit
// masks of 64 voxels at a time, so a run costs two bit scans instead of a branch per voxel.
template <class F>
inline void for_each_zero_run(const std::uint16_t* line, std::size_t n, F&& f) {
  std::size_t first = 0;
  bool in_run = false;
  for (std::size_t c = 0; c < n; c += 64) {
    const std::size_t count = std::min<std::size_t>(64, n - c);
    const std::uint64_t valid = count == 64 ? ~std::uint64_t(0) : (std::uint64_t(1) << count) - 1;
    const std::uint64_t zeros = in_range_mask(line + c, count, 0, 0);
    std::size_t b = 0;
    while (b < count) {
      // The next change: the first nonzero (inside a run) or the first zero (outside) from b.
      const std::uint64_t wanted = (in_run ? ~zeros & valid : zeros) >> b;
      if (!wanted) break;
      b += std::size_t(__builtin_ctzll(wanted));
      if (in_run) f(first, c + b);
      else first = c + b;
      in_run = !in_run;
    }
  }
  if (in_run) f(first, n);
}

// The hole fill: the background voxels (map 0) not 6-connected through background to the
// grid's border, in increasing index order.
std::vector<std::uint32_t> holes(std::span<const std::uint16_t> map, Grid grid);

// Grey band: each positive label grows `layers` voxels into the background (label 0), one
// layer at a time from the label surfaces; a voxel reached by two labels in the same layer
// becomes kContested, given to neither. On entry the only negative word is kContested (left
// alone).
void grow_band(std::span<std::int32_t> labels, Grid grid, int layers);

}  // namespace vmst::analysis::sweep
