// ns per interact() call for each contact law on a realistic batch of touching pairs:
// polydisperse 27-32 um beads at overlaps up to 2e-3 d, random sliding, rolling and twisting
// velocities, a third of the pairs sliding; the relative velocities reverse every pass so that
// the rest keep sticking. The batch (4096 pairs) stays in L2, as the engine's sorted pair list
// mostly does. Run: build/bench/dem_contact_bench
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "vmst/dem/contact/registry.h"

namespace vmst::dem::contact {
namespace {

constexpr int kPairs = 4096;
constexpr double kDensity = 2500;  // [kg/m^3]
constexpr double kE = 1e7;         // reduced modulus of the runs [Pa]

FrictionParams glass_friction() {
  FrictionParams f;
  f.k_t = f.k_r = f.k_o = 2.0 / 7.0 * 4.0 / 3.0 * kE * 15e-6;
  return f;
}

PairModel<HertzAdhesive> hertz() {
  return {HertzAdhesive({.e_el = kE, .damping = 1, .f_adh = 9e-8}, PackingScales{}), Friction(glass_friction())};
}

PairModel<LinearAging> linear() {
  const double k_n = 4.0 / 3.0 * kE * 15e-6;
  return {LinearAging({.k_n = k_n, .damping = 1, .f_adh_max = 9e-8, .t_c = 1e-3}, PackingScales{}),
          Friction(glass_friction())};
}

PairModel<ElastoplasticCement> cement() {
  ElastoplasticCementParams p;
  p.e_el = kE;
  p.sigma_pl = kE / 20;
  return {ElastoplasticCement(p, PackingScales{}), Friction(glass_friction())};
}

struct Batch {
  std::vector<PairKinematics> forward, backward;  // the same pairs, velocities reversed
  std::vector<History> history;
};

Batch make_batch() {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> radius(13.5e-6, 16e-6), unit(-1, 1), u01(0, 1);
  Batch b;
  for (int k = 0; k < kPairs; ++k) {
    const double ri = radius(rng), rj = radius(rng);
    const double mi = kDensity * 4.0 / 3.0 * M_PI * ri * ri * ri, mj = kDensity * 4.0 / 3.0 * M_PI * rj * rj * rj;
    PairKinematics kin;
    kin.n = Eigen::Vector3d(unit(rng), unit(rng), unit(rng)).normalized();
    kin.xi = u01(rng) * 2e-3 * (ri + rj);
    kin.r_eff = ri * rj / (ri + rj);
    kin.m_eff = mi * mj / (mi + mj);
    kin.lever_i = ri - 0.5 * kin.xi;
    kin.lever_j = rj - 0.5 * kin.xi;
    const double speed = u01(rng) < 1.0 / 3 ? 1e-2 : 1e-5;  // [m/s]: slide or stick
    const auto tangential = [&] {
      const Eigen::Vector3d v(unit(rng), unit(rng), unit(rng));
      return Eigen::Vector3d(v - kin.n * kin.n.dot(v));
    };
    kin.xi_dot = 1e-4 * unit(rng);
    kin.v_t = speed * tangential();
    kin.v_roll = speed * tangential();
    kin.v_twist = speed * unit(rng);
    kin.dt = 2e-7;
    b.forward.push_back(kin);
    kin.xi_dot = -kin.xi_dot;
    kin.v_t = -kin.v_t;
    kin.v_roll = -kin.v_roll;
    kin.v_twist = -kin.v_twist;
    b.backward.push_back(kin);
  }
  b.history.resize(kPairs);
  return b;
}

template <class Law>
void run(benchmark::State& state, const PairModel<Law>& model) {
  Batch b = make_batch();
  for (int pass = 0; pass < 4; ++pass)  // age the contacts into their steady state
    for (int k = 0; k < kPairs; ++k) interact(model, pass % 2 ? b.backward[k] : b.forward[k], b.history[k]);
  bool reverse = false;
  for (auto _ : state) {
    const std::vector<PairKinematics>& kin = reverse ? b.backward : b.forward;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int k = 0; k < kPairs; ++k) {
      const ContactForce c = interact(model, kin[k], b.history[k]);
      sum += c.force + c.torque_i + c.torque_j;
    }
    benchmark::DoNotOptimize(sum);
    reverse = !reverse;
  }
  // Seconds per contact (CPU time), printed with an SI prefix: "40n" is 40 ns.
  state.counters["per_contact"] = benchmark::Counter(static_cast<double>(state.iterations()) * kPairs,
                                                     benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_interact_hertz_adhesive(benchmark::State& state) { run(state, hertz()); }
void BM_interact_linear_aging(benchmark::State& state) { run(state, linear()); }
void BM_interact_elastoplastic_cement(benchmark::State& state) { run(state, cement()); }

BENCHMARK(BM_interact_hertz_adhesive);
BENCHMARK(BM_interact_linear_aging);
BENCHMARK(BM_interact_elastoplastic_cement);

}  // namespace
}  // namespace vmst::dem::contact

BENCHMARK_MAIN();
