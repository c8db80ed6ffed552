#include "vmst/instrument/yield_test.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace vmst::instrument {
namespace {

// Shears for `strain`; returns the window means of tau and sigma_yy.
struct Windows {
  std::vector<double> tau, sigma;
};
Windows shear(dem::CakingCell& cell, dem::Workspace& ws, double strain, double window_strain) {
  Windows w;
  const auto per_window = std::max<std::int64_t>(1, std::llround(window_strain / (cell.shear_rate * ws.time_step)));
  const auto windows = std::max<std::int64_t>(1, std::llround(strain / window_strain));
  for (std::int64_t k = 0; k < windows; ++k) {
    double tau = 0, sigma = 0;
    for (std::int64_t s = 0; s < per_window; ++s) {
      const dem::CakingStepReport r = dem::step_caking_cell(cell, ws);
      if (r.step.failure.has_failed()) throw std::runtime_error("yield test: " + r.step.failure.message());
      tau += r.load.tau, sigma += r.load.sigma_yy;
    }
    w.tau.push_back(tau / static_cast<double>(per_window));
    w.sigma.push_back(sigma / static_cast<double>(per_window));
  }
  return w;
}

}  // namespace

std::vector<std::string> YieldTestParams::validate() const {
  std::vector<std::string> problems;
  for (const auto& p : cell.validate()) problems.push_back("cell: " + p);
  if (!(preshear_stress > 0)) problems.push_back("preshear_stress must be positive");
  if (failure_stresses.size() < 2) problems.push_back("failure_stresses: at least two");
  for (double f : failure_stresses)
    if (!(f > 0 && f < 1)) problems.push_back("failure_stresses must be fractions in (0, 1) of the preshear stress");
  if (!(preshear_strain > 0 && failure_strain > 0 && window_strain > 0 && window_strain <= failure_strain))
    problems.push_back("strains must be positive and window_strain <= failure_strain");
  if (!(relax_time >= 0)) problems.push_back("relax_time must be >= 0");
  return problems;
}

YieldTestResult run_yield_test(const YieldTestParams& params) {
  if (const auto problems = params.validate(); !problems.empty()) {
    std::string text = "yield test:";
    for (const auto& p : problems) text += "\n  " + p;
    throw std::invalid_argument(text);
  }
  YieldTestResult result;
  dem::CakingCell cell = dem::make_caking_cell(params.cell);
  cell.pressure = params.preshear_stress;
  dem::Workspace ws(cell.model, cell.state, params.threads);
  dem::refresh(cell.model, cell.state, ws);
  const Windows pre = shear(cell, ws, params.preshear_strain, params.window_strain);
  double tau = 0, sigma = 0;
  const std::size_t from = pre.tau.size() / 2;
  for (std::size_t k = from; k < pre.tau.size(); ++k) tau += pre.tau[k], sigma += pre.sigma[k];
  result.preshear = {sigma / static_cast<double>(pre.tau.size() - from), tau / static_cast<double>(pre.tau.size() - from)};

  for (const double fraction : params.failure_stresses) {
    dem::CakingCell run = cell;
    dem::Workspace rws(run.model, run.state, params.threads);
    dem::refresh(run.model, run.state, rws);
    run.pressure = fraction * params.preshear_stress;
    const double rate = run.shear_rate;
    run.shear_rate = 0;
    const auto relax_steps = static_cast<std::int64_t>(std::ceil(params.relax_time / rws.time_step));
    for (std::int64_t s = 0; s < relax_steps; ++s) dem::step_caking_cell(run, rws);
    run.shear_rate = rate;
    const Windows w = shear(run, rws, params.failure_strain, params.window_strain);
    const auto peak = std::max_element(w.tau.begin(), w.tau.end()) - w.tau.begin();
    result.failure.push_back({w.sigma[static_cast<std::size_t>(peak)], w.tau[static_cast<std::size_t>(peak)]});
  }
  result.locus = analysis::yield_locus(result.preshear, result.failure);
  return result;
}

}  // namespace vmst::instrument
