// Cost of the report's 3D views: one OSMesa render of a packing the size of the quick preset
// (3000 beads) and of the standard one (30 000), at the report's default view size, with the
// default 2 x 2 supersampling. Counters: spheres and triangles per second.
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <random>

#include "vmst/instrument/report/render.h"

namespace {

using namespace vmst::instrument::report;

Scene3d packing(int count) {
  // Beads of 30 um at random in a cylinder of the packing fraction of a settled bed (~0.6).
  const double r = 15e-6, volume = count * 4.0 / 3 * std::numbers::pi * r * r * r / 0.6;
  const double radius = std::cbrt(volume / (2 * std::numbers::pi)), height = 2 * radius;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  Scene3d scene;
  while (static_cast<int>(scene.spheres.size()) < count) {
    const double x = u(rng) * (radius - r), y = u(rng) * (radius - r);
    if (x * x + y * y > (radius - r) * (radius - r)) continue;
    scene.spheres.add({x, y, (0.5 + 0.5 * u(rng)) * height}, r, {0.2f, 0.6f, 0.5f});
  }
  scene.bands.push_back({1.01 * radius, 0.4 * height, 0.6 * height, {1, 0, 0}, 0.18f});
  return scene;
}

void BM_RenderPacking(benchmark::State& state) {
  const int count = static_cast<int>(state.range(0));
  const Scene3d scene = packing(count);
  const double radius = std::cbrt(count * 4.0 / 3 * std::numbers::pi * std::pow(15e-6, 3) / 0.6 / (2 * std::numbers::pi));
  const Camera camera = frame_cylinder(radius, 0, 2 * radius, -1.9, 0.35, 420, 620);
  RenderParams params;
  for (auto _ : state) benchmark::DoNotOptimize(render(scene, camera, params).rgb.data());
  state.counters["spheres/s"] = benchmark::Counter(double(count) * double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["triangles/s"] =
      benchmark::Counter(320.0 * count * double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderPacking)->Arg(3000)->Arg(30000)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
