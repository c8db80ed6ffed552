// Speed of the virtual CT's kernels (speed is measured here, never in tests):
//   build/bench/xray_bench [--benchmark_filter=...]
// Forward projection of 100 000 spheres onto a 1024 x 1024 detector, back-projection rates
// (parallel beam and FDK) on one and two threads, and the ramp filter.
#include <benchmark/benchmark.h>
#include <omp.h>

#include <random>

#include "vmst/xray/backproject.h"
#include "vmst/xray/filter.h"
#include "vmst/xray/project.h"

namespace vmst::xray {
namespace {

ScanParams instrument_scan(Beam beam, int views) {
  ScanParams p;  // defaults: 2048^2 camera, 2x binning, 2.2 um at the axis
  p.beam = beam;
  p.view_count = views;
  if (beam == Beam::parallel) p.detector_pixel_pitch = 1.1e-6;  // same 2.2 um at the object
  return p;
}

// 100 000 beads of radius 15 um (6.8 px) in the 2 mm cell.
Scene bead_pack(int count) {
  Scene scene;
  scene.materials.push_back({"glass", "Glass, Pyrex", 2230, 220});
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> unit(-1, 1);
  while (static_cast<int>(scene.spheres.size()) < count) {
    const double x = unit(rng) * 1e-3, y = unit(rng) * 1e-3, z = unit(rng) * 1.05e-3;
    if (x * x + y * y < 0.97e-6) scene.spheres.push_back({x, y, z, 15e-6, 0, 0});
  }
  return scene;
}

void BM_ForwardProjection(benchmark::State& state) {
  const Beam beam = state.range(0) ? Beam::cone : Beam::parallel;
  const int threads = static_cast<int>(state.range(1));
  omp_set_num_threads(threads);
  const ScanGeometry g = make_geometry(instrument_scan(beam, 16));
  const Scene scene = bead_pack(100000);
  Projector projector(scene, g, {.supersampling = 1});
  std::vector<float> paths(std::size_t(g.rows) * g.columns);
  int view = 0;
  for (auto _ : state) {
    projector.path_lengths(view++ % g.view_count(), paths);
    benchmark::DoNotOptimize(paths.data());
  }
  state.counters["ms_per_view"] = benchmark::Counter(1e3 * state.iterations(), benchmark::Counter::kIsRate |
                                                                                  benchmark::Counter::kInvert);
}
BENCHMARK(BM_ForwardProjection)->ArgsProduct({{0, 1}, {1, 2}})->ArgNames({"cone", "threads"})
    ->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);

void BM_Backprojection(benchmark::State& state) {
  const Beam beam = state.range(0) ? Beam::cone : Beam::parallel;
  const int threads = static_cast<int>(state.range(1));
  omp_set_num_threads(threads);
  const int views = 360, n = 512, slices = 8;
  ScanParams params = instrument_scan(beam, views);
  params.detector_columns = params.detector_rows = 2 * n;  // 512 binned pixels
  const ScanGeometry g = make_geometry(params);
  const VolumeGeometry volume{n, n, n, params.object_pixel_size(), Vec3::Zero()};
  // Slices near the top of the volume: the cone-beam worst case for the row window.
  const int z_begin = n - 40, z_end = z_begin + slices;
  const auto [row_begin, row_end] = rows_for_slices(g, volume, z_begin, z_end);
  std::vector<float> window(std::size_t(views) * (row_end - row_begin) * g.columns);
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> unit(0, 1);
  for (float& v : window) v = unit(rng);
  std::vector<float> slab(std::size_t(n) * n * slices);
  for (auto _ : state) {
    backproject(g, volume, z_begin, z_end, RowWindow{row_begin, row_end, window}, 1.0f, slab);
    benchmark::DoNotOptimize(slab.data());
  }
  state.counters["Gupdates_per_s"] =
      benchmark::Counter(double(n) * n * slices * views * state.iterations() * 1e-9, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Backprojection)->ArgsProduct({{0, 1}, {1, 2}})->ArgNames({"cone", "threads"})
    ->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);

void BM_RampFilter(benchmark::State& state) {
  const int columns = static_cast<int>(state.range(0));
  const RampFilter filter(columns, {});
  RampFilter::Workspace workspace(filter);
  std::vector<float> row(columns, 1.0f);
  for (auto _ : state) {
    filter.apply(row, workspace);
    benchmark::DoNotOptimize(row.data());
  }
}
BENCHMARK(BM_RampFilter)->Arg(512)->Arg(1024)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace vmst::xray

BENCHMARK_MAIN();
