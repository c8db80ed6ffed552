// Cost of the caking theory (chapter eqs. 8-12): one E_dis(w_sb, t_c) by adaptive quadrature,
// and the full band-width minimisation, on the chapter's 2D cell (natural units, width 88 <d>,
// gamma_dot = 5e-4). The minimisation also reports its result as counters, so that this run
// doubles as the table of predicted band widths (w_sb in <d>, E_dis / E_homogeneous).
// Run: build/bench/analysis_caking_bench
#include <benchmark/benchmark.h>

#include "vmst/analysis/caking_theory.h"

namespace vmst::analysis {
namespace {

constexpr double kGammaDot = 5e-4;

ShearBandGeometry cell(double l_y) {
  ShearBandGeometry g;
  g.l_x = 88;
  g.l_y = l_y;
  g.gamma_dot = kGammaDot;
  return g;
}

void BM_DissipationRate(benchmark::State& state) {
  CakingRheologyParams p;
  p.t_c = 10 / kGammaDot;
  const ShearBandGeometry g = cell(88);
  double w = 2.5;
  for (auto _ : state) {
    benchmark::DoNotOptimize(dissipation_rate(p, g, w));
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_DissipationRate);

// Arguments: gamma_dot t_c x 10, L_y in <d>.
void BM_PredictedBandWidth(benchmark::State& state) {
  CakingRheologyParams p;
  p.t_c = static_cast<double>(state.range(0)) / 10 / kGammaDot;
  const ShearBandGeometry g = cell(static_cast<double>(state.range(1)));
  BandMinimum m;
  for (auto _ : state) {
    m = predicted_band_width(p, g);
    benchmark::DoNotOptimize(m);
  }
  state.counters["w_sb"] = m.has_finite_minimum ? m.w_sb : 0;
  state.counters["E_over_E_hom"] = m.e_dis / m.e_homogeneous;
}
BENCHMARK(BM_PredictedBandWidth)
    ->ArgsProduct({{3, 10, 30, 100, 300, 1000}, {44, 88, 176}})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace vmst::analysis

BENCHMARK_MAIN();
