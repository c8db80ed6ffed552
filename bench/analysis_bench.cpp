// Speed of the analysis pipeline on synthetic data (the tests prove accuracy; here only time).
// Segmentation: 14-voxel spheres, PSF 1 voxel, CNR 8, phi 0.36 (scenario A of the reference
// notes) and 0.55-like dense packing (B). Linking: a dense packing moved by Gaussian steps.
#include <benchmark/benchmark.h>

#include <map>
#include <numbers>
#include <random>
#include <string>

#include "vmst/analysis/segment.h"
#include "vmst/analysis/synthetic.h"
#include "vmst/analysis/track.h"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace vmst::analysis {
namespace {

constexpr double kVoxel = 2.2e-6, kD = 14.0;

const Volume& volume(int edge, double phi) {
  static std::map<std::pair<int, int>, Volume> cache;
  auto key = std::make_pair(edge, int(phi * 100));
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  const double usable = edge - 1 - 6.0;
  const int count = int(phi * usable * usable * usable / (std::numbers::pi / 6 * kD * kD * kD));
  const auto s = synthetic::pack_box({double(edge), double(edge), double(edge)}, kD, count, 3.0, 7);
  synthetic::Imaging im;
  return cache[key] =
             synthetic::render(s, {std::size_t(edge), std::size_t(edge), std::size_t(edge)}, kVoxel, im);
}

void BM_Segment(benchmark::State& state) {
  const int threads = int(state.range(2));
#ifdef _OPENMP
  omp_set_num_threads(threads);
#endif
  const Volume& v = volume(int(state.range(0)), state.range(1) / 100.0);
  SegmentParams p;
  p.particle_diameter = kD * kVoxel;
  p.psf_sigma = kVoxel;
  std::size_t found = 0;
  std::map<std::string, double> stage_ms;  // CPU per stage, all threads, summed over iterations
  for (auto _ : state) {
    const Segmentation seg = segment(v, p);
    found = seg.particles.size();
    for (const auto& s : seg.stages) stage_ms[s.name] += 1e3 * s.cpu_seconds;
  }
  for (const auto& [name, ms] : stage_ms)
    state.counters["ms " + name] = benchmark::Counter(ms, benchmark::Counter::kAvgIterations);
  state.counters["voxels/s"] =
      benchmark::Counter(double(v.size()), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["particles"] = double(found);
}
BENCHMARK(BM_Segment)
    ->Args({200, 36, 1})
    ->Args({200, 36, 2})
    ->Args({200, 50, 1})
    ->Args({200, 50, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);

void BM_Link(benchmark::State& state) {
  const int threads = int(state.range(1));
#ifdef _OPENMP
  omp_set_num_threads(threads);
#endif
  // N points on a jittered lattice of spacing d, then a Gaussian step of 0.14 d per axis.
  const std::size_t n = std::size_t(state.range(0));
  const long side = long(std::ceil(std::cbrt(double(n))));
  std::mt19937_64 rng(3);
  std::normal_distribution<double> jitter(0.0, 0.05 * kD), step(0.0, 0.14 * kD);
  ParticleTable a, b;
  for (std::size_t i = 0; i < n; ++i) {
    const double x = double(long(i) % side) * kD + jitter(rng),
                 y = double((long(i) / side) % side) * kD + jitter(rng),
                 z = double(long(i) / (side * side)) * kD + jitter(rng);
    for (ParticleTable* t : {&a, &b})
      t->id.push_back(std::int64_t(i)), t->radius.push_back(0.5 * kD), t->material.push_back(0);
    a.x.push_back(x), a.y.push_back(y), a.z.push_back(z);
    b.x.push_back(x + step(rng)), b.y.push_back(y + step(rng)), b.z.push_back(z + step(rng));
  }
  std::size_t linked = 0;
  for (auto _ : state) linked = link_frames(a, b, LinkParams{0.5 * kD}).linked;
  state.counters["links/s"] =
      benchmark::Counter(double(linked), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_Link)->Args({100000, 1})->Args({100000, 2})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace vmst::analysis

BENCHMARK_MAIN();
