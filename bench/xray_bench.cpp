// Speed of the virtual CT's kernels (speed is measured here, never in tests):
//   build/bench/xray_bench [--benchmark_filter=...]
// Forward projection of 100 000 spheres onto a 1024 x 1024 detector, back-projection rates
// (parallel beam and FDK) on one and two threads, and the ramp filter.
#include <benchmark/benchmark.h>
#include <omp.h>

#include "vmst/xray/filter.h"
#include "vmst/xray/project.h"
#include "vmst/xray/workload.h"

namespace vmst::xray {
namespace {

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
  omp_set_num_threads(static_cast<int>(state.range(1)));
  const BackprojectionWorkload workload = backprojection_workload(beam, 512, 360, 16);
  std::vector<float> slab(workload.slab_size());
  for (auto _ : state) {
    workload.run(slab);
    benchmark::DoNotOptimize(slab.data());
  }
  state.counters["Gupdates_per_s"] =
      benchmark::Counter(workload.updates() * state.iterations() * 1e-9, benchmark::Counter::kIsRate);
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
