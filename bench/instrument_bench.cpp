// Speed of the instrument layer: protocol validation, the controller cycle (its overhead on
// top of each DEM advance), sensor sampling, and session writes (compression + fsync).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "vmst/instrument/controller.h"
#include "vmst/instrument/plan.h"
#include "vmst/instrument/session.h"

namespace {

using namespace vmst::instrument;
namespace fs = std::filesystem;

const std::string kReference =
    (fs::path(__FILE__).parent_path().parent_path() / "protocols/reference.yaml").string();

void BM_LoadAndExpandReferenceProtocol(benchmark::State& state) {
  for (auto _ : state) {
    ProtocolResult result = load_protocol(kReference);
    std::vector<Problem> problems;
    benchmark::DoNotOptimize(expand(result.protocol, problems).scan_count);
  }
}
BENCHMARK(BM_LoadAndExpandReferenceProtocol)->Unit(benchmark::kMicrosecond);

// A linear spring between the pistons: next to no cost of its own.
class Spring : public Plant {
 public:
  double normal_force() const override { return gap < 2e-3 ? 785 * (2e-3 - gap) : 0.0; }
  double torque() const override { return 1e-7; }
  double piston_gap() const override { return gap; }
  double upper_angle() const override { return upper; }
  double lower_angle() const override { return 0; }
  void set_piston_velocity(double v) override { velocity = v; }
  void set_angular_velocities(double u, double, const RotationAxis&) override { rate = u; }
  void advance(double dt) override { gap += velocity * dt, upper += rate * dt; }
  void rest(double) override {}
  double gap = 1.998e-3, upper = 0, velocity = 0, rate = 0;
};

void BM_ControllerCycleWhileShearing(benchmark::State& state) {
  Spring plant;
  Clock clock(2000);
  SensorSuite sensors(SensorSuiteParams{}, 1);
  EffectSet effects;
  effects.set({"lower_piston_drag", {0.1}});
  Controller controller(ControllerParams{}, plant, clock, sensors, effects);
  SetLoad load;
  load.target = 500, load.tolerance = 10, load.settle_time = 1;
  controller.set_load(load);
  controller.run_until_done(10000000);
  controller.shear(1e6, 0.1 * 3.14159265358979 / 180);  // never reached: shearing throughout
  for (auto _ : state) {
    controller.cycle();
    if (sensors.memory().samples_taken[0] > 100000) sensors.take_series();  // bounded memory
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ControllerCycleWhileShearing);

void BM_SessionWriteStep(benchmark::State& state) {
  const auto edge = static_cast<std::uint64_t>(state.range(0));
  const fs::path dir = fs::temp_directory_path() / ("vmst_bench_session_" + std::to_string(getpid()));
  fs::remove_all(dir);
  SessionWriter writer = SessionWriter::create(dir.string(), {});
  StepRecord step;
  step.action = "scan";
  Volume volume;
  volume.dims = {edge, edge, edge};
  volume.voxel_size = 2.2e-6;
  // A smooth field with noise, compressing about as a reconstructed tomogram does.
  std::uint64_t seed = 1;
  for (std::uint64_t i = 0; i < edge * edge * edge; ++i) {
    seed = seed * 6364136223846793005ull + 1442695040888963407ull;
    volume.data.push_back(static_cast<float>(std::sin(1e-3 * static_cast<double>(i)) + 1e-3 * (seed >> 54)));
  }
  step.tomogram = std::move(volume);
  StepTruth truth;
  for (int i = 0; i < 3000; ++i) {
    truth.particles.id.push_back(i);
    for (auto* v : {&truth.particles.x, &truth.particles.y, &truth.particles.z, &truth.particles.radius})
      v->push_back(1e-6 * i);
    truth.particles.material.push_back(0);
  }
  for (auto _ : state) writer.write_step(step, truth);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * edge * edge * edge * sizeof(float)));
  fs::remove_all(dir);
}
BENCHMARK(BM_SessionWriteStep)->Arg(64)->Arg(128)->Arg(256)->Unit(benchmark::kMillisecond)->Iterations(5);

}  // namespace

BENCHMARK_MAIN();
