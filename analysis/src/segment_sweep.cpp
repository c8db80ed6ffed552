#include "segment_sweep.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <barrier>
#include <optional>
#include <limits>
#include <stdexcept>
#include <new>
#include <vector>

#ifdef __linux__
#include <sys/mman.h>
#endif

#ifdef _OPENMP
#include <omp.h>
#endif

namespace vmst::analysis::sweep {
namespace {

int thread_count() {
#ifdef _OPENMP
  return omp_get_max_threads();
#else
  return 1;
#endif
}

// The size of the team running now (1 outside a parallel region or inside a nested one): the
// sweeps' own barriers must count the threads that really run, which may be fewer than asked.
std::size_t team_now() {
#ifdef _OPENMP
  return static_cast<std::size_t>(omp_get_num_threads());
#else
  return 1;
#endif
}

int thread_id() {
#ifdef _OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}

// The sweeps wait on memory (a front's voxels lie on shells all over the volume): each fetches
// the words of the out-of-row face neighbours of the voxel kPrefetchAhead entries ahead.
constexpr std::size_t kPrefetchAhead = 12;
constexpr std::size_t kSerialFront = 4096;  // flood fronts smaller than this run on one thread
template <class T>
inline void prefetch_around(const T* data, std::uint32_t a, const Grid& g) {
  const std::size_t n = g.size(), row = g.nx, plane = std::size_t(g.nx) * g.ny;
  __builtin_prefetch(data + a);
  if (a >= plane) __builtin_prefetch(data + a - plane);
  if (a + plane < n) __builtin_prefetch(data + a + plane);
  if (a >= row) __builtin_prefetch(data + a - row);
  if (a + row < n) __builtin_prefetch(data + a + row);
}

inline std::array<std::int32_t, 3> coordinates(std::uint32_t p, const Grid& g) {
  const std::uint32_t plane = g.nx * g.ny;
  const std::uint32_t k = p / plane, rest = p - k * plane, j = rest / g.nx, i = rest - j * g.nx;
  return {std::int32_t(i), std::int32_t(j), std::int32_t(k)};
}

template <class F>
inline void for_each_face_neighbour(std::uint32_t p, const Grid& g, F&& visit) {
  const std::uint32_t plane = g.nx * g.ny;
  const std::uint32_t k = p / plane, rest = p - k * plane, j = rest / g.nx, i = rest - j * g.nx;
  if (i > 0) visit(p - 1);
  if (i + 1 < g.nx) visit(p + 1);
  if (j > 0) visit(p - g.nx);
  if (j + 1 < g.ny) visit(p + g.nx);
  if (k > 0) visit(p - plane);
  if (k + 1 < g.nz) visit(p + plane);
}

// A front held as one list per thread (each thread appends only to its own). Every thread of
// the team calls sweep(), which shares each list out in equal parts over the team; the calls
// return together. The fronts' barriers are std::barrier's, which sleep: OpenMP's spin for
// milliseconds first, and on the shared machine a waiting thread spun away as much CPU as the
// flood's work (one barrier per front, hundreds per volume).
// (Each thread's list on a cache line of its own: the threads append at every claim, and two
// lists' ends on one line made each append wait for the other thread's; two threads flooded
// no faster than one.)
struct alignas(64) ThreadList : std::vector<std::uint32_t> {};
struct Front {
  std::vector<ThreadList> lists;
  explicit Front(int threads) : lists(static_cast<std::size_t>(threads)) {}
  // Shared total, read by all threads between two barriers.
  std::size_t size() const {
    std::size_t total = 0;
    for (const auto& l : lists) total += l.size();
    return total;
  }
  template <class T, class F>
  void sweep(const T* words, const Grid& g, std::size_t t, std::size_t team, std::barrier<>& sync, F&& from) const {
    for (const auto& l : lists) {
      const std::size_t begin = l.size() * t / team, end = l.size() * (t + 1) / team;
      for (std::size_t e = begin; e < end; ++e) {
        if (e + kPrefetchAhead < end) prefetch_around(words, l[e + kPrefetchAhead], g);
        from(l[e]);
      }
    }
    sync.arrive_and_wait();
  }
};

// count[v] += the voxels p in [begin, end) with d[p] = v (v >= 1; count sized above the largest).
// Four interleaved tallies: a run of equal values would otherwise chain every increment on
// the one before.
void count_values(const std::uint16_t* d, std::size_t begin, std::size_t end, std::vector<std::size_t>& count) {
  std::vector<std::uint32_t> tally(4 * count.size(), 0);
  const std::size_t m = count.size();
  std::size_t p = begin;
  for (; p + 4 <= end; p += 4)
    ++tally[d[p]], ++tally[m + d[p + 1]], ++tally[2 * m + d[p + 2]], ++tally[3 * m + d[p + 3]];
  for (; p < end; ++p) ++tally[d[p]];
  for (std::size_t v = 1; v < m; ++v) count[v] += std::size_t(tally[v]) + tally[m + v] + tally[2 * m + v] + tally[3 * m + v];
}

// Writes each p in [begin, end) with lo <= d[p] <= hi, in index order, to out[next[d[p] - lo]++]:
// 64 voxels at a time, a mask of the ones in range and then its set bits, where a branch per
// voxel mispredicted at every shell a row crosses.
void scatter_values(const std::uint16_t* d, std::size_t begin, std::size_t end, std::uint16_t lo, std::uint16_t hi,
                    std::size_t* next, std::uint32_t* out) {
  const std::uint16_t span = std::uint16_t(hi - lo);
  auto put = [&](std::size_t p) { out[next[d[p] - lo]++] = std::uint32_t(p); };
  std::size_t p = begin;
  for (; p + 64 <= end; p += 64)
    for (std::uint64_t bits = in_range_mask(d + p, 64, lo, span); bits; bits &= bits - 1)
      put(p + unsigned(__builtin_ctzll(bits)));
  for (; p < end; ++p)
    if (std::uint16_t(d[p] - lo) <= span) put(p);
}

}  // namespace

std::unique_ptr<void, BlockFree> huge_block(std::size_t bytes) {
  constexpr std::size_t kHuge = std::size_t(2) << 20;
  bytes = (std::max<std::size_t>(bytes, 1) + kHuge - 1) / kHuge * kHuge;
  std::unique_ptr<void, BlockFree> block(std::aligned_alloc(kHuge, bytes));
  if (!block) throw std::bad_alloc();
#ifdef __linux__
  madvise(block.get(), bytes, MADV_HUGEPAGE);  // advice only: without it, ordinary pages
#endif
  return block;
}

void flood_markers(std::span<std::int32_t> labels, std::span<const std::uint16_t> distance2, Grid grid,
                   std::span<const std::uint32_t> seeds, std::span<const Centre> seed_centres,
                   std::int32_t first_label) {
  if (seed_centres.size() != seeds.size()) throw std::invalid_argument("segment: one centre per seed");
  const std::size_t n = grid.size();
  if (distance2.size() != n || labels.size() != n) throw std::invalid_argument("segment: flood needs the distance map");
  // Claimed in the current front: kClaimBase + label, below every word of a voxel not yet
  // reached (-1 - level >= -65536), so the smallest label is the smallest word.
  constexpr std::int32_t kClaimBase = kContested + 2;
  constexpr std::int32_t kClaimTop = kClaimBase + kMaxLabel;
  auto is_unreached = [](std::int32_t w) { return w < 0 && w > kClaimTop; };
  auto is_claim = [](std::int32_t w) { return w >= kClaimBase && w <= kClaimTop; };
  std::uint16_t max_d2 = 0;
#pragma omp parallel for schedule(static) reduction(max : max_d2)
  for (std::size_t p = 0; p < n; ++p) max_d2 = std::max(max_d2, distance2[p]);
  const std::size_t levels = std::size_t(max_d2) + 1;  // level = max_d2 - distance2

  const int threads = thread_count();  // at most; the team may be smaller
  // Every level's voxels in index order, by a counting sort of the distance map. A level's
  // first front is its voxels already labelled, found by walking its list: the walk, and so the
  // neighbours' words, go through memory in order, where a front queued as the floods reached
  // it jumped all over the volume and waited on memory for every voxel. The lists are sorted
  // out window by window, consecutive levels holding at most a third of the foreground each,
  // so they take 4/3 bytes per foreground voxel, not 4 (512^3 stays under 8 bytes a voxel).
  // Counted per thread block (in distance values, level_count.size() - 1 - level), then planned
  // on one thread.
  std::vector<std::vector<std::size_t>> block_count(static_cast<std::size_t>(threads));  // per thread, per distance
  std::vector<std::size_t> level_count(levels, 0), window_first{0}, start(levels + 1, 0);  // start: within the level's window
  std::unique_ptr<void, BlockFree> by_level_block;
  std::span<std::uint32_t> by_level;
  auto plan_windows = [&](std::size_t team) {
    for (std::size_t u = 0; u < team; ++u)
      for (std::size_t v = 1; v < levels; ++v) level_count[levels - 1 - v] += block_count[u][v];
    std::size_t total = 0, largest = 0;
    for (std::size_t b = 0; b < levels; ++b) total += level_count[b], largest = std::max(largest, level_count[b]);
    const std::size_t budget = std::max(total / 3 + 1, largest);
    std::size_t window_size = 0, largest_window = 0;
    for (std::size_t b = 0; b < levels; ++b) {
      if (window_size > 0 && window_size + level_count[b] > budget) window_first.push_back(b), window_size = 0;
      start[b] = window_size;
      window_size += level_count[b];
      largest_window = std::max(largest_window, window_size);
    }
    window_first.push_back(levels);
    by_level_block = huge_block(largest_window * sizeof(std::uint32_t));
    by_level = std::span<std::uint32_t>(::new (by_level_block.get()) std::uint32_t[largest_window], largest_window);
  };
  // The tie rule: of two labels reaching q in the same front, the one whose seed centre is
  // nearer to q (then the smaller). Nearest seed splits a neck between two beads at its middle;
  // the smaller label alone gave every tie to the bead below (labels follow the scan), and the
  // centres of a packing rose by 0.06 voxel. Sub-voxel centres put the split where the beads
  // are, not where their rounded seeds are.
  auto is_nearer = [&](std::int32_t a, std::int32_t b, std::uint32_t q) {
    const auto c = coordinates(q, grid);
    auto seed_distance2 = [&](std::int32_t l) {
      const Centre& m = seed_centres[std::size_t(l - first_label)];
      const std::int64_t di = m[0] - kSubvoxel * c[0], dj = m[1] - kSubvoxel * c[1], dk = m[2] - kSubvoxel * c[2];
      return di * di + dj * dj + dk * dk;
    };
    const std::int64_t da = seed_distance2(a), db = seed_distance2(b);
    return da < db || (da == db && a < b);
  };
  // Claims p's neighbours for p's label. A claimed voxel of this level or a lower one (higher
  // distance, not reached in its own) goes to `next`, this level's next front; one of a later
  // level keeps its label and is found in that level's list. (The visits are inlined by force
  // here and in grow_band: GCC called each neighbour's visit as a function, five registers saved
  // and restored per neighbour, and the flood took a quarter longer.)
  auto flood_from = [&](std::uint32_t p, std::size_t level, std::vector<std::uint32_t>& mine,
                        std::vector<std::uint32_t>& next) __attribute__((always_inline)) {
    const std::int32_t claim = kClaimBase + labels[p];  // p's label is final
    for_each_face_neighbour(p, grid, [&](std::uint32_t q) __attribute__((always_inline)) {
      std::atomic_ref<std::int32_t> word(labels[q]);
      std::int32_t w = word.load(std::memory_order_relaxed);
      for (;;) {
        if (is_unreached(w)) {
          if (!word.compare_exchange_weak(w, claim, std::memory_order_relaxed)) continue;
          if (std::size_t(-1 - w) <= level) next.push_back(q);
          mine.push_back(q);
          return;
        }
        if (is_claim(w) && w != claim && is_nearer(claim - kClaimBase, w - kClaimBase, q)) {
          if (word.compare_exchange_weak(w, claim, std::memory_order_relaxed)) return;
          continue;
        }
        return;
      }
    });
  };
  // The front is done: its claims become labels.
  auto settle = [&](std::vector<std::uint32_t>& mine) {
    for (auto q : mine) labels[q] -= kClaimBase;
    mine.clear();
  };
  Front front(threads), next(threads);
  std::optional<std::barrier<>> sync;

#pragma omp parallel num_threads(threads)
  {
    const std::size_t t = std::size_t(thread_id()), team = team_now();
#pragma omp single
    sync.emplace(static_cast<std::ptrdiff_t>(team));
    std::vector<std::uint32_t> mine;  // this front's claims of this thread
    std::vector<std::uint32_t> current, following;  // a level's small fronts, on thread 0 (kept across levels)
    // This thread's block of voxels: its words set, counted once, sorted out for each window.
    // A foreground voxel not yet reached holds -1 - level, the background 0.
    const std::size_t block_begin = n * t / team, block_end = n * (t + 1) / team;
    const std::int32_t unreached_offset = std::int32_t(levels);
    for (std::size_t p = block_begin; p < block_end; ++p)
      labels[p] = distance2[p] ? std::int32_t(distance2[p]) - unreached_offset : 0;
    block_count[t].assign(levels, 0);
    count_values(distance2.data(), block_begin, block_end, block_count[t]);
    sync->arrive_and_wait();
#pragma omp single
    {
      plan_windows(team);
      for (std::size_t s = 0; s < seeds.size(); ++s) labels[seeds[s]] = first_label + std::int32_t(s);
    }
    std::vector<std::size_t> next_entry(levels);
    for (std::size_t w = 0; w + 1 < window_first.size(); ++w) {
      // (All threads are done with the last window's lists: its last level ended on a barrier.)
      const std::size_t first_level = window_first[w], end_level = window_first[w + 1];
      // This block's voxels of each level follow the blocks before it; next_entry by distance.
      // (Distance 0, the background, is no level's.)
      const std::size_t low = std::max<std::size_t>(1, levels - end_level), high = levels - 1 - first_level;
      for (std::size_t v = low; v <= high; ++v) {
        next_entry[v - low] = start[levels - 1 - v];
        for (std::size_t u = 0; u < t; ++u) next_entry[v - low] += block_count[u][v];
      }
      if (low <= high)
        scatter_values(distance2.data(), block_begin, block_end, std::uint16_t(low), std::uint16_t(high),
                       next_entry.data(), by_level.data());
      bool is_sorted_out = false;  // all threads' lists of the window written
      for (std::size_t level = first_level; level < end_level; ++level) {
        if (level_count[level] == 0) continue;  // (the same for all threads)
        if (!is_sorted_out) sync->arrive_and_wait(), is_sorted_out = true;
        // (A level ends on a barrier after its last settle, and no front list changes before
        // the next barrier, so the next level needs none of its own.)
        // First front: the level's labelled voxels, this thread's share of its list. (A voxel
        // claimed meanwhile holds a claim word, not a label: it is in the next front.)
        {
          const std::size_t count = level_count[level];
          const std::uint32_t* list = by_level.data() + start[level];
          const std::size_t begin = count * t / team, end = count * (t + 1) / team;
          for (std::size_t e = begin; e < end; ++e) {
            if (e + kPrefetchAhead < end) prefetch_around(labels.data(), list[e + kPrefetchAhead], grid);
            if (labels[list[e]] > 0) flood_from(list[e], level, mine, next.lists[t]);
          }
          sync->arrive_and_wait();
          settle(mine);
          front.lists[t].swap(next.lists[t]);
        }
        for (;;) {
          sync->arrive_and_wait();
          const std::size_t size = front.size();
          if (size == 0) break;
          if (size < kSerialFront) {
            // The level's last fronts are small (a plateau's rim): one thread floods them all,
            // so they cost two barriers, not one each. Same fronts, same rule, same labels.
            sync->arrive_and_wait();
            // (All threads have read the size before one thread empties the lists.)
            if (t == 0) {
              for (auto& l : front.lists) current.insert(current.end(), l.begin(), l.end()), l.clear();
              while (!current.empty()) {
                for (auto p : current) flood_from(p, level, mine, following);
                settle(mine);
                current.swap(following);
                following.clear();
              }
            }
            sync->arrive_and_wait();
            break;
          }
          front.sweep(labels.data(), grid, t, team, *sync,
                      [&](std::uint32_t p) __attribute__((always_inline)) {
                        flood_from(p, level, mine, next.lists[t]);
                      });
          settle(mine);
          front.lists[t].clear();
          front.lists[t].swap(next.lists[t]);
        }
      }
    }
  }
}

std::vector<std::uint32_t> holes(std::span<const std::uint16_t> map, Grid grid) {
  // Connectivity on the background's x runs, not voxel by voxel: two runs of neighbouring rows
  // (j - 1 or k - 1) are joined when they overlap, by union-find; a run on the grid's border
  // marks its set. Each thread joins the rows of its own slab of slices (their runs are its
  // own), then the slabs' boundary rows are joined on one thread. Sets do not depend on the
  // order of the joins, so neither do the holes.
  const std::uint32_t nx = grid.nx, ny = grid.ny, nz = grid.nz;
  const std::size_t rows = std::size_t(ny) * nz;
  struct Run {
    std::uint32_t first, last;  // voxels [first, last) of the row
  };
  std::vector<std::size_t> row_start(rows + 1, 0);
  auto for_each_run = [&](std::size_t row, auto&& f) {
    for_each_zero_run(map.data() + row * nx, nx,
                      [&](std::size_t first, std::size_t last) { f(Run{std::uint32_t(first), std::uint32_t(last)}); });
  };
#pragma omp parallel for schedule(static)
  for (std::size_t row = 0; row < rows; ++row) {
    std::size_t count = 0;
    for_each_run(row, [&](Run) { ++count; });
    row_start[row + 1] = count;
  }
  for (std::size_t row = 0; row < rows; ++row) row_start[row + 1] += row_start[row];
  const std::size_t total = row_start[rows];
  if (total >= std::numeric_limits<std::uint32_t>::max()) throw std::runtime_error("segment: too many background runs");
  std::vector<Run> runs(total);
  std::vector<std::uint32_t> parent(total);
  std::vector<std::uint8_t> on_border(total);
#pragma omp parallel for schedule(static)
  for (std::size_t row = 0; row < rows; ++row) {
    const std::size_t j = row % ny, k = row / ny;
    const bool is_border_row = j == 0 || j + 1 == ny || k == 0 || k + 1 == nz;
    std::size_t r = row_start[row];
    for_each_run(row, [&](Run run) {
      runs[r] = run, parent[r] = std::uint32_t(r);
      on_border[r] = is_border_row || run.first == 0 || run.last == nx;
      ++r;
    });
  }
  auto find = [&](std::uint32_t r) {
    while (parent[r] != r) r = parent[r] = parent[parent[r]];  // path halving
    return r;
  };
  auto unite = [&](std::uint32_t a, std::uint32_t b) {
    a = find(a), b = find(b);
    if (a == b) return;
    if (a > b) std::swap(a, b);
    parent[b] = a;
    on_border[a] |= on_border[b];
  };
  // Joins the overlapping runs of two rows (both lists sorted).
  auto join_rows = [&](std::size_t row_a, std::size_t row_b) {
    std::size_t a = row_start[row_a], b = row_start[row_b];
    const std::size_t a_end = row_start[row_a + 1], b_end = row_start[row_b + 1];
    while (a < a_end && b < b_end) {
      if (runs[a].first < runs[b].last && runs[b].first < runs[a].last) unite(std::uint32_t(a), std::uint32_t(b));
      if (runs[a].last < runs[b].last) ++a;
      else ++b;
    }
  };
  const int threads = thread_count();
  std::vector<std::uint32_t> slab_start(static_cast<std::size_t>(threads) + 1, nz);
#pragma omp parallel num_threads(threads)
  {
    const std::size_t t = std::size_t(thread_id()), team = team_now();
    const std::uint32_t k0 = std::uint32_t(nz * t / team), k1 = std::uint32_t(nz * (t + 1) / team);
    slab_start[t] = k0;
    for (std::uint32_t k = k0; k < k1; ++k)
      for (std::uint32_t j = 0; j < ny; ++j) {
        const std::size_t row = std::size_t(k) * ny + j;
        if (j > 0) join_rows(row, row - 1);
        if (k > k0) join_rows(row, row - ny);
      }
  }
  for (std::uint32_t k : slab_start)
    if (k > 0 && k < nz)
      for (std::uint32_t j = 0; j < ny; ++j) join_rows(std::size_t(k) * ny + j, std::size_t(k - 1) * ny + j);
  std::vector<std::uint32_t> hole_voxels;
  for (std::size_t row = 0; row < rows; ++row)
    for (std::size_t r = row_start[row]; r < row_start[row + 1]; ++r)
      if (!on_border[find(std::uint32_t(r))])
        for (std::uint32_t i = runs[r].first; i < runs[r].last; ++i) hole_voxels.push_back(std::uint32_t(row * nx + i));
  return hole_voxels;
}

namespace {

// The grey band's words hold label l of a voxel reached in a layer of word range 0, 1 or 2 as
// -l, -(l + kMaxLabel) or l + kMaxLabel. Back to the label:
std::int32_t band_label(std::int32_t w) {  // also the identity on 0 and foreground labels
  const std::int32_t m = w < 0 ? -w : w;
  return m > kMaxLabel ? m - kMaxLabel : m;
}
constexpr int kForegroundRange = 3;  // the foreground's labels, which the first layer grows from

// The label a word of `range` passes on, 0 for a word of any other (kContested included).
// Branch-free in unsigned arithmetic, so a row's words vectorize.
template <int range>
inline std::uint32_t passed_on(std::int32_t w) {
  const std::uint32_t u = std::uint32_t(w), top = std::uint32_t(kMaxLabel);
  if constexpr (range == kForegroundRange) return (w > 0 && w < kMaxLabel) ? u : 0u;
  else if constexpr (range == 0) return (w < 0 && w > -kMaxLabel) ? 0u - u : 0u;
  else if constexpr (range == 1) return (w < -kMaxLabel && w != kContested) ? 0u - u - top : 0u;
  else return w > kMaxLabel ? u - top : 0u;
}

// One layer of the band on row `row` (its neighbour rows beside it; rows beyond the grid read
// as background): each unreached voxel takes the one label its neighbours of range `before`
// pass on, or kContested for two. Written to `out`, so the row's own words are read unchanged.
template <int before>
void grow_row(const std::int32_t* row, const std::int32_t* const (&beside)[4], std::uint32_t nx, int range,
              std::int32_t* out) {
  const std::int32_t offset = range == 0 ? 0 : kMaxLabel;
  const std::int32_t sign = range == 2 ? 1 : -1;
  auto grow = [&](std::uint32_t i, std::int32_t left, std::int32_t right) __attribute__((always_inline)) {
    const std::uint32_t l[6] = {passed_on<before>(left),         passed_on<before>(right),
                                passed_on<before>(beside[0][i]), passed_on<before>(beside[1][i]),
                                passed_on<before>(beside[2][i]), passed_on<before>(beside[3][i])};
    std::uint32_t high = 0, low_less_one = std::numeric_limits<std::uint32_t>::max();  // over the nonzero
    for (std::uint32_t v : l) high = std::max(high, v), low_less_one = std::min(low_less_one, v - 1u);
    const std::int32_t reached = high == 0                 ? 0
                                 : low_less_one + 1u == high ? sign * (std::int32_t(high) + offset)
                                                             : kContested;
    out[i] = row[i] == 0 ? reached : row[i];
  };
  if (nx == 1) return grow(0, 0, 0);
  grow(0, 0, row[1]);
  for (std::uint32_t i = 1; i + 1 < nx; ++i) grow(i, row[i - 1], row[i + 1]);
  grow(nx - 1, row[nx - 2], 0);
}

}  // namespace

void grow_band(std::span<std::int32_t> labels, Grid grid, int layers) {
  // Layer by layer, one sweep over the whole grid: an unreached background voxel (word 0) takes
  // the label of its face neighbours reached in the layer before (for the first layer, the
  // foreground's labels), or becomes contested if they hold two. A sweep reads memory in order
  // and its rows vectorize, where the fronts it replaced waited on memory at every voxel of the
  // band's thin shells.
  // Within a layer a newly reached voxel holds its label in the layer's own word range:
  // -l, -(l + kMaxLabel) and l + kMaxLabel in turn, beside the foreground's l. A word of the
  // layer before is in the range before; one of three layers earlier is in that range too, but
  // it never neighbours an unreached voxel (it reached all its neighbours in the next layer).
  // So a sweep may write in place: what it writes is in no range it reads.
  const std::uint32_t nx = grid.nx, ny = grid.ny, nz = grid.nz;
  const std::size_t plane = std::size_t(nx) * ny;
  const std::vector<std::int32_t> outside(nx, 0);  // the rows beyond the grid: background
  // Each thread sweeps a slab of slices, its first slice last (after a barrier): a slice being
  // written never neighbours one another thread is writing.
  const std::size_t team_size = std::max<std::size_t>(1, std::min(std::size_t(thread_count()), std::size_t(nz) / 2));
  for (int layer = 0; layer < layers; ++layer) {
    const int range = layer % 3, before = layer == 0 ? kForegroundRange : (layer + 2) % 3;
    auto sweep_slice = [&](std::size_t k, std::vector<std::int32_t>& row_out) {
      for (std::size_t j = 0; j < ny; ++j) {
        std::int32_t* const row = labels.data() + k * plane + j * nx;
        const std::int32_t* const beside[4] = {
            j > 0 ? row - nx : outside.data(), j + 1 < ny ? row + nx : outside.data(),
            k > 0 ? row - plane : outside.data(), k + 1 < nz ? row + plane : outside.data()};
        switch (before) {
          case 0: grow_row<0>(row, beside, nx, range, row_out.data()); break;
          case 1: grow_row<1>(row, beside, nx, range, row_out.data()); break;
          case 2: grow_row<2>(row, beside, nx, range, row_out.data()); break;
          default: grow_row<kForegroundRange>(row, beside, nx, range, row_out.data()); break;
        }
        std::copy(row_out.begin(), row_out.end(), row);
      }
    };
#pragma omp parallel num_threads(int(team_size))
    {
      const std::size_t t = std::size_t(thread_id()), team = team_now();
      const std::size_t k0 = nz * t / team, k1 = nz * (t + 1) / team;
      std::vector<std::int32_t> row_out(nx);
      for (std::size_t k = k0 + 1; k < k1; ++k) sweep_slice(k, row_out);
#pragma omp barrier
      if (k1 > k0) sweep_slice(k0, row_out);
    }
  }
#pragma omp parallel for schedule(static)
  for (std::size_t p = 0; p < labels.size(); ++p)
    if (labels[p] != kContested) labels[p] = band_label(labels[p]);
}

}  // namespace vmst::analysis::sweep
