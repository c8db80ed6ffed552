#include "segment_sweep.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <barrier>
#include <optional>
#include <stdexcept>
#include <vector>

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
constexpr std::size_t kQueueChunk = 4096;  // hole fill queue chunk [voxels]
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
struct Front {
  std::vector<std::vector<std::uint32_t>> lists;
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

// Boundary voxels of the grid, slice k (all of slice 0 and nz - 1, the rim of the others).
template <class F>
void for_each_border_voxel(const Grid& g, std::uint32_t k, F&& f) {
  const std::uint32_t row = g.nx, plane = g.nx * g.ny;
  for (std::uint32_t j = 0; j < g.ny; ++j) {
    const std::uint32_t start = k * plane + j * row;
    if (k == 0 || k + 1 == g.nz || j == 0 || j + 1 == g.ny) {
      for (std::uint32_t i = 0; i < g.nx; ++i) f(start + i);
    } else {
      f(start);
      if (g.nx > 1) f(start + g.nx - 1);
    }
  }
}

}  // namespace

void flood_markers(std::span<std::int32_t> labels, Grid grid, std::span<const std::uint32_t> seeds,
                   std::span<const Centre> seed_centres, std::int32_t first_label,
                   std::span<const std::size_t> level_count) {
  if (seed_centres.size() != seeds.size()) throw std::invalid_argument("segment: one centre per seed");
  const std::size_t levels = level_count.size(), n = grid.size();
  // Claimed in the current front: kClaimBase + label, below every word of a voxel not yet
  // reached (-1 - level >= -65536), so the smallest label is the smallest word.
  constexpr std::int32_t kClaimBase = kNotForeground + 1;
  constexpr std::int32_t kClaimTop = kClaimBase + kMaxLabel;
  auto is_unreached = [](std::int32_t w) { return w < 0 && w > kClaimTop; };
  auto is_claim = [](std::int32_t w) { return w > kNotForeground && w <= kClaimTop; };

  const int threads = thread_count();  // at most; the team may be smaller
  // Every level's voxels in index order (a counting sort of the foreground by level, 4 bytes a
  // voxel). A level's first front is its voxels already labelled, found by walking its list:
  // the walk, and so the neighbours' words, go through memory in order, where a front queued
  // as the floods reached it jumped all over the volume and waited on memory for every voxel.
  std::vector<std::size_t> start(levels + 1, 0);
  for (std::size_t b = 0; b < levels; ++b) start[b + 1] = start[b] + level_count[b];
  std::vector<std::uint32_t> by_level(start[levels]);
  {
    std::vector<std::vector<std::size_t>> at(static_cast<std::size_t>(threads));
#pragma omp parallel num_threads(threads)
    {
      const std::size_t t = std::size_t(thread_id()), team = team_now();
      const std::size_t begin = n * t / team, end = n * (t + 1) / team;
      std::vector<std::size_t>& mine = at[t];
      mine.assign(levels, 0);
      for (std::size_t p = begin; p < end; ++p)
        if (is_unreached(labels[p])) ++mine[std::size_t(-1 - labels[p])];
#pragma omp barrier
      // This block's voxels of each level follow those of the blocks before it.
      std::vector<std::size_t> next(levels);
      for (std::size_t b = 0; b < levels; ++b) {
        next[b] = start[b];
        for (std::size_t u = 0; u < t; ++u) next[b] += at[u][b];
      }
      for (std::size_t p = begin; p < end; ++p)
        if (is_unreached(labels[p])) by_level[next[std::size_t(-1 - labels[p])]++] = std::uint32_t(p);
    }
  }
  for (std::size_t s = 0; s < seeds.size(); ++s) labels[seeds[s]] = first_label + std::int32_t(s);
  // The tie rule: of two labels reaching q in the same front, the one whose seed centre is
  // nearer to q (then the smaller). Nearest seed splits a neck between two beads at its middle;
  // the smaller label alone gave every tie to the bead below (labels follow the scan), and the
  // centres of a packing rose by 0.06 voxel. Sub-voxel centres put the split where the beads
  // are, not where their rounded seeds are.
  auto is_nearer = [&](std::int32_t a, std::int32_t b, std::uint32_t q) {
    const auto c = coordinates(q, grid);
    auto distance2 = [&](std::int32_t l) {
      const Centre& m = seed_centres[std::size_t(l - first_label)];
      const std::int64_t di = m[0] - kSubvoxel * c[0], dj = m[1] - kSubvoxel * c[1], dk = m[2] - kSubvoxel * c[2];
      return di * di + dj * dj + dk * dk;
    };
    const std::int64_t da = distance2(a), db = distance2(b);
    return da < db || (da == db && a < b);
  };
  // Claims p's neighbours for p's label. A claimed voxel of this level or a lower one (higher
  // distance, not reached in its own) goes to `next`, this level's next front; one of a later
  // level keeps its label and is found in that level's list.
  std::vector<std::vector<std::uint32_t>> claimed(static_cast<std::size_t>(threads));
  auto flood_from = [&](std::uint32_t p, std::size_t level, std::vector<std::uint32_t>& mine,
                        std::vector<std::uint32_t>& next) {
    const std::int32_t claim = kClaimBase + labels[p];  // p's label is final
    for_each_face_neighbour(p, grid, [&](std::uint32_t q) {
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
    std::vector<std::uint32_t>& mine = claimed[t];
    std::vector<std::uint32_t> current, following;  // a level's small fronts, on thread 0 (kept across levels)
    for (std::size_t level = 0; level < levels; ++level) {
      if (level_count[level] == 0) continue;  // (the same for all threads)
      sync->arrive_and_wait();
      // (Every thread has read the last front's size before any front list changes.)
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
        front.sweep(labels.data(), grid, t, team, *sync, [&](std::uint32_t p) { flood_from(p, level, mine, next.lists[t]); });
        settle(mine);
        front.lists[t].clear();
        front.lists[t].swap(next.lists[t]);
      }
    }
  }
}

std::size_t queue_slots(std::size_t voxels) {
  return voxels + std::size_t(thread_count()) * kQueueChunk;
}

void clear_border_connected(std::span<std::uint16_t> map, Grid grid, std::uint16_t unvisited,
                            std::span<std::uint32_t> queue_space) {
  // Reach is a set: no fronts and no barriers are needed. Each thread floods from its share of
  // the border until its own queue runs dry; the queues are chunks of queue_space, taken as
  // they fill (each voxel is queued once, so voxels + one part-filled chunk per thread suffice).
  if (queue_space.size() < queue_slots(grid.size()))
    throw std::invalid_argument("segment: hole fill queue space too small");
  std::atomic<std::size_t> chunks_taken{0};
#pragma omp parallel
  {
    std::vector<std::size_t> chunks;  // starts of this thread's chunks, in order
    std::size_t read_chunk = 0, read_at = 0, write_at = kQueueChunk;
    auto claim = [&](std::uint32_t q) {
      std::atomic_ref<std::uint16_t> word(map[q]);
      std::uint16_t expected = unvisited;
      if (word.load(std::memory_order_relaxed) != unvisited ||
          !word.compare_exchange_strong(expected, 0, std::memory_order_relaxed))
        return;
      if (write_at == kQueueChunk) {
        chunks.push_back(chunks_taken.fetch_add(1, std::memory_order_relaxed) * kQueueChunk);
        write_at = 0;
      }
      queue_space[chunks.back() + write_at++] = q;
    };
#pragma omp for schedule(static) nowait
    for (std::uint32_t k = 0; k < grid.nz; ++k) for_each_border_voxel(grid, k, claim);
    for (;;) {
      const bool is_last = read_chunk + 1 >= chunks.size();
      const std::size_t end = is_last ? write_at : kQueueChunk;
      if (read_chunk >= chunks.size() || (is_last && read_at == end)) break;
      if (read_at == end) {
        ++read_chunk, read_at = 0;
        continue;
      }
      const std::uint32_t* chunk = queue_space.data() + chunks[read_chunk];
      if (read_at + kPrefetchAhead < end) prefetch_around(map.data(), chunk[read_at + kPrefetchAhead], grid);
      for_each_face_neighbour(chunk[read_at++], grid, claim);
    }
  }
}

void grow_band(std::span<std::int32_t> labels, std::span<const std::uint16_t> map, Grid grid, int layers) {
  const int threads = thread_count();  // at most; the team may be smaller
  Front front(threads), next(threads);
  std::optional<std::barrier<>> sync;
#pragma omp parallel num_threads(threads)
  {
    const std::size_t t = std::size_t(thread_id()), team = team_now();
#pragma omp single
    sync.emplace(static_cast<std::ptrdiff_t>(team));
    const std::uint32_t row = grid.nx, plane = grid.nx * grid.ny;
    // The labels' surfaces: foreground voxels with a background face neighbour.
#pragma omp for schedule(static)
    for (std::uint32_t k = 0; k < grid.nz; ++k)
      for (std::uint32_t j = 0; j < grid.ny; ++j)
        for (std::uint32_t i = 0, p = k * plane + j * row; i < grid.nx; ++i, ++p) {
          if (!map[p]) continue;
          const bool surface = (i > 0 && !map[p - 1]) || (i + 1 < grid.nx && !map[p + 1]) ||
                               (j > 0 && !map[p - row]) || (j + 1 < grid.ny && !map[p + row]) ||
                               (k > 0 && !map[p - plane]) || (k + 1 < grid.nz && !map[p + plane]);
          if (surface) front.lists[t].push_back(p);
        }
    // Within a layer a newly reached voxel holds -label; a second, different label makes it
    // contested. Foreground and earlier layers hold positive labels: left alone.
    for (int layer = 0; layer < layers; ++layer) {
      sync->arrive_and_wait();
      front.sweep(labels.data(), grid, t, team, *sync, [&](std::uint32_t p) {
        const std::int32_t l = labels[p];
        for_each_face_neighbour(p, grid, [&](std::uint32_t q) {
          std::atomic_ref<std::int32_t> word(labels[q]);
          std::int32_t w = word.load(std::memory_order_relaxed);
          for (;;) {
            if (w == 0) {
              if (!word.compare_exchange_weak(w, -l, std::memory_order_relaxed)) continue;
              next.lists[t].push_back(q);
              return;
            }
            if (w < 0 && w != kContested && w != -l) {
              if (!word.compare_exchange_weak(w, kContested, std::memory_order_relaxed)) continue;
            }
            return;
          }
        });
      });
      front.lists[t].clear();
      for (auto q : next.lists[t])
        if (labels[q] != kContested) labels[q] = -labels[q], front.lists[t].push_back(q);
      next.lists[t].clear();
    }
  }
}

}  // namespace vmst::analysis::sweep
