// The segmentation's sweeps against their definitions, on small random grids: the grey band
// grown layer by layer (one label or contested), and the background runs of a row found from
// bit masks, across the masks' 64-voxel boundaries.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "../../analysis/src/segment_sweep.h"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace vmst::analysis::sweep {
namespace {

using Runs = std::vector<std::pair<std::size_t, std::size_t>>;

Runs zero_runs_one_by_one(const std::vector<std::uint16_t>& line) {
  Runs runs;
  for (std::size_t i = 0; i < line.size();) {
    if (line[i]) {
      ++i;
      continue;
    }
    const std::size_t first = i;
    while (i < line.size() && !line[i]) ++i;
    runs.emplace_back(first, i);
  }
  return runs;
}

TEST(ZeroRuns, AreTheRunsOfZerosOfAnyRowAcrossTheMasksBoundaries) {
  std::mt19937 rng(5);
  for (std::size_t n : {1, 2, 15, 16, 17, 63, 64, 65, 127, 128, 129, 200, 300})
    for (double zeros : {0.0, 0.1, 0.5, 0.9, 1.0})
      for (int trial = 0; trial < 20; ++trial) {
        std::bernoulli_distribution is_zero(zeros);
        std::vector<std::uint16_t> line(n);
        for (auto& v : line) v = is_zero(rng) ? 0 : std::uint16_t(1 + rng() % 60000);
        Runs runs;
        for_each_zero_run(line.data(), n, [&](std::size_t a, std::size_t b) { runs.emplace_back(a, b); });
        ASSERT_EQ(runs, zero_runs_one_by_one(line)) << "n " << n << ", zeros " << zeros;
      }
}

// The band by its definition: layer by layer, each unreached background voxel (0) next to
// voxels of the layer before (for the first, the foreground's labels) takes their label if
// they hold one, else becomes contested; contested voxels pass nothing on.
std::vector<std::int32_t> band_by_definition(std::vector<std::int32_t> labels, Grid g, int layers) {
  const long nx = g.nx, ny = g.ny, nz = g.nz;
  std::vector<int> layer_of(labels.size(), -1);  // -1: foreground or not reached
  for (int layer = 0; layer < layers; ++layer) {
    std::vector<std::int32_t> next = labels;
    for (long k = 0; k < nz; ++k)
      for (long j = 0; j < ny; ++j)
        for (long i = 0; i < nx; ++i) {
          const std::size_t p = std::size_t((k * ny + j) * nx + i);
          if (labels[p] != 0) continue;
          std::int32_t found = 0;
          bool is_contested = false;
          const long step[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};
          for (const auto& s : step) {
            const long a = i + s[0], b = j + s[1], c = k + s[2];
            if (a < 0 || b < 0 || c < 0 || a >= nx || b >= ny || c >= nz) continue;
            const std::size_t q = std::size_t((c * ny + b) * nx + a);
            const bool passes = labels[q] > 0 && (layer == 0 ? layer_of[q] == -1 : layer_of[q] == layer - 1);
            if (!passes) continue;
            if (found && found != labels[q]) is_contested = true;
            found = labels[q];
          }
          if (found) next[p] = is_contested ? kContested : found, layer_of[p] = layer;
        }
    labels = next;
  }
  return labels;
}

TEST(GrowBand, IsTheBandOfItsDefinitionOnOneTwoAndThreeThreads) {
  const Grid g{23, 19, 17};
  std::mt19937 rng(11);
#ifdef _OPENMP
  const int threads_before = omp_get_max_threads();
#endif
  for (int trial = 0; trial < 6; ++trial) {
    // Blobs of a few labels (balls about random centres), some voxels set aside, the rest 0.
    std::vector<std::int32_t> labels(g.size(), 0);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (std::int32_t l = 1; l <= 7; ++l) {
      const double cx = u(rng) * g.nx, cy = u(rng) * g.ny, cz = u(rng) * g.nz, r = 1.5 + 3.0 * u(rng);
      for (std::uint32_t k = 0; k < g.nz; ++k)
        for (std::uint32_t j = 0; j < g.ny; ++j)
          for (std::uint32_t i = 0; i < g.nx; ++i) {
            const double dx = i - cx, dy = j - cy, dz = k - cz;
            if (dx * dx + dy * dy + dz * dz < r * r) labels[(std::size_t(k) * g.ny + j) * g.nx + i] = l;
          }
    }
    for (auto& w : labels)
      if (w == 0 && u(rng) < 0.03) w = kContested;
    for (int layers : {0, 1, 3, 5}) {
      const auto expected = band_by_definition(labels, g, layers);
      for (int threads : {1, 2, 3}) {
#ifdef _OPENMP
        omp_set_num_threads(threads);
#endif
        auto grown = labels;
        grow_band(grown, g, layers);
        ASSERT_EQ(grown, expected) << "trial " << trial << ", " << layers << " layers, " << threads << " threads";
      }
    }
  }
#ifdef _OPENMP
  omp_set_num_threads(threads_before);
#endif
}

}  // namespace
}  // namespace vmst::analysis::sweep
