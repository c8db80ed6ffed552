// Speed of the DEM step on a settled bed loaded by 100 g (the peer comparison's packing,
// smaller): microseconds per particle-step and touching contacts per particle as counters.
// `vmst bench dem` runs the full comparison against LAMMPS.
#include <benchmark/benchmark.h>

#include "vmst/dem/cells.h"
#include "vmst/dem/diagnostics.h"
#include "vmst/dem/lammps.h"
#include "vmst/dem/step.h"

namespace {

using namespace vmst::dem;

const Bed& settled_bed() {
  static const Bed bed = [] {
    const LammpsGranular settings;
    BedParams params;
    params.nx = params.ny = 10;  // 2500 spheres
    params.spacing = 1.05;
    Bed b = make_bed(params, equivalent_laws(settings));
    b.model.integration.time_step = settings.time_step;
    b.model.neighbor.skin = settings.skin;
    b.model.failure.keep_last_good = false;
    Workspace ws(b.model, b.state);
    refresh(b.model, b.state, ws);
    settle(b.model, b.state, ws, 12000, 1e-16, 500);
    return b;
  }();
  return bed;
}

void BM_Step(benchmark::State& bench) {
  const Bed& bed = settled_bed();
  State state = bed.state;
  Workspace ws(bed.model, state, static_cast<int>(bench.range(0)));
  refresh(bed.model, state, ws);
  for (int s = 0; s < 100; ++s) step(bed.model, state, ws);
  for (auto _ : bench) benchmark::DoNotOptimize(step(bed.model, state, ws));
  const double n = static_cast<double>(state.particles.size());
  bench.counters["us_per_particle_step"] =
      benchmark::Counter(n * static_cast<double>(bench.iterations()) * 1e-6,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  bench.counters["contacts_per_particle"] = diagnose(bed.model, state).coordination;
  bench.counters["bytes_per_particle"] = static_cast<double>(memory_bytes(state) + memory_bytes(ws)) / n;
}
BENCHMARK(BM_Step)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
