#include "vmst/instrument/caking_study.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "vmst/core/progress.h"
#include "vmst/dem/diagnostics.h"

// b_0, b_1 (eq. 11). The chapter takes them from Rognon et al. 2008 (J. Fluid Mech. 596,
// dense flows of cohesive granular materials) without quoting numbers, and this study does
// not measure them (that needs steady flows at several rates). b_0 = 1.1 is the slope of
// mu(I) = mu_min + b I for sheared 2D disks (da Cruz et al. 2005, Phys. Rev. E 72, 021309;
// quoted from memory, not checked against the paper here); b_1 = 0 keeps the inertial term
// independent of cohesion. At the quasi-static rates of the study the b term is below 1 % of
// tau (b gamma_dot sqrt(m P) ~ 5e-3 P against tau ~ 0.3 P), so the predicted widths hardly
// depend on them.

namespace vmst::instrument {
namespace {

std::int64_t steps_for(const dem::CakingCell& cell, const dem::Workspace& ws, double strain) {
  return static_cast<std::int64_t>(std::ceil(strain / (cell.shear_rate * ws.time_step)));
}

double mean_of_second_half(const std::vector<double>& v) {
  if (v.empty()) return 0;
  double s = 0;
  const std::size_t from = v.size() / 2;
  for (std::size_t k = from; k < v.size(); ++k) s += v[k];
  return s / static_cast<double>(v.size() - from);
}

}  // namespace

std::vector<std::string> CakingStudyParams::validate() const {
  std::vector<std::string> problems;
  for (const auto& p : cell.validate()) problems.push_back("cell: " + p);
  if (heights.empty()) problems.push_back("heights: at least one");
  for (double h : heights)
    if (!(h >= 3 * (cell.max_diameter + 0.1))) problems.push_back("heights: each must hold 3 of the largest disks");
  if (rate_times.empty()) problems.push_back("rate_times: at least one gamma_dot t_c");
  for (double r : rate_times)
    if (!(r > 0)) problems.push_back("rate_times: gamma_dot t_c must be positive");
  if (!(preparation_strain > 0)) problems.push_back("preparation_strain must be positive");
  if (!(total_strain > 0)) problems.push_back("total_strain must be positive");
  if (!(sample_strain > 0 && sample_strain <= total_strain)) problems.push_back("sample_strain must be in (0, total_strain]");
  if (!(window_strain > 0 && window_strain <= total_strain)) problems.push_back("window_strain must be in (0, total_strain]");
  if (!(steady_from >= 0 && steady_from < 1)) problems.push_back("steady_from must be in [0, 1)");
  if (!(slab > 0)) problems.push_back("slab must be positive");
  if (!(b_0 >= 0) || !(b_1 >= -b_0)) problems.push_back("b_0 must be >= 0 and b_0 + b_1 >= 0");
  return problems;
}

void shear_caking_cell(dem::CakingCell& cell, dem::Workspace& ws, double strain, std::int64_t sample_steps,
                       const std::function<void(const dem::CakingCell&, const dem::CakingStepReport&)>& on_sample) {
  const std::int64_t steps = steps_for(cell, ws, strain);
  for (std::int64_t s = 1; s <= steps; ++s) {
    const dem::CakingStepReport r = dem::step_caking_cell(cell, ws);
    if (r.step.failure.has_failed()) throw std::runtime_error("caking cell: " + r.step.failure.message());
    if (on_sample && s % sample_steps == 0) on_sample(cell, r);
  }
}

CakingSeries run_caking_series(const dem::CakingCell& prepared, double prepared_height, double rate_time,
                               const CakingStudyParams& params) {
  dem::CakingCell run = prepared;
  dem::set_accommodation_time(run, rate_time / run.shear_rate, true);
  dem::Workspace ws(run.model, run.state, params.threads);
  dem::refresh(run.model, run.state, ws);
  CakingSeries series;
  series.rate_time = rate_time;
  series.particles = run.state.particles.size();
  const auto bins = static_cast<std::size_t>(std::max(4.0, std::round(prepared_height / params.slab)));
  analysis::VelocityProfile profile(bins);
  const std::int64_t sample_steps = std::max<std::int64_t>(1, steps_for(run, ws, params.sample_strain));
  const std::int64_t window_samples =
      std::max<std::int64_t>(1, static_cast<std::int64_t>(std::lround(params.window_strain / params.sample_strain)));
  // Velocities are sampled 10 times per caked-fraction sample for a smoother profile.
  const std::int64_t profile_steps = std::max<std::int64_t>(1, sample_steps / 10);
  const double steady_strain = params.steady_from * params.total_strain;
  std::vector<double> taus, heights, steady_w, steady_peak_i;
  std::size_t steady_windows = 0, homogeneous = 0;
  std::int64_t samples = 0, done = 0;
  double strain = 0;
  Progress progress("caking: L_y=" + std::to_string(static_cast<int>(std::lround(prepared_height))) +
                        " gamma_dot t_c=" + std::to_string(rate_time),
                    steps_for(run, ws, params.total_strain));
  try {
    shear_caking_cell(run, ws, params.total_strain, profile_steps,
                      [&](const dem::CakingCell& c, const dem::CakingStepReport& r) {
                        const dem::ParticleState& p = c.state.particles;
                        profile.add(p.y, p.vx, p.mass, dem::cell_height(c));
                        series.max_overlap = std::max(series.max_overlap, r.step.max_overlap_fraction);
                        done += profile_steps;
                        progress.update(done);
                        if (done % (profile_steps * 10) != 0) return;
                        strain += 10 * profile_steps * c.shear_rate * ws.time_step;
                        ++samples;
                        dem::DiagnosticsOptions options;
                        options.caking_time = c.t_c;
                        series.strain.push_back(strain);
                        series.caked_fraction.push_back(dem::diagnose(c.model, c.state, options).caked_fraction);
                        if (strain >= steady_strain) {
                          taus.push_back(r.load.tau);
                          heights.push_back(r.height);
                        }
                        if (samples % window_samples != 0) return;
                        const analysis::ShearRateProfile rate =
                            analysis::shear_rate_profile(profile, c.shear_rate * profile.mean_height());
                        const analysis::BandFit fit = analysis::fit_band(rate, c.shear_rate);
                        series.window_end.push_back(strain);
                        series.window_w.push_back(fit.w_sb);
                        series.window_y.push_back(fit.y_sb);
                        series.window_delta_bic.push_back(fit.delta_bic);
                        series.window_homogeneous.push_back(fit.is_homogeneous);
                        series.last_profile = rate;
                        series.last_fit = fit;
                        if (strain > steady_strain) {
                          ++steady_windows;
                          homogeneous += fit.is_homogeneous;
                          if (!fit.is_homogeneous) steady_w.push_back(fit.w_sb);
                          // Natural units: <d> = P = rho = 1.
                          steady_peak_i.push_back(analysis::peak_inertial_number(fit, rate.height, c.shear_rate, 1, 1, 1));
                        }
                        profile.clear();
                      });
  } catch (const std::runtime_error& e) {
    series.failure = e.what();
  }
  series.final_caked_fraction = series.caked_fraction.empty() ? 0 : series.caked_fraction.back();
  series.caked_decay = analysis::fit_exponential_decay(series.strain, series.caked_fraction);
  series.homogeneous_fraction =
      steady_windows ? static_cast<double>(homogeneous) / static_cast<double>(steady_windows) : 0;
  series.is_homogeneous = 2 * homogeneous > steady_windows;
  series.w_median = analysis::quantile(steady_w, 0.5);
  series.w_q10 = analysis::quantile(steady_w, 0.1);
  series.w_q90 = analysis::quantile(steady_w, 0.9);
  series.peak_inertial_number = analysis::quantile(steady_peak_i, 0.5);
  double tau_sum = 0, height_sum = 0;
  for (std::size_t k = 0; k < taus.size(); ++k) tau_sum += taus[k], height_sum += heights[k];
  series.shear_stress = taus.empty() ? 0 : tau_sum / static_cast<double>(taus.size());
  series.height = heights.empty() ? prepared_height : height_sum / static_cast<double>(heights.size());
  return series;
}

CakingStudy run_caking_study(const CakingStudyParams& params, const std::function<void(const std::string&)>& report) {
  if (const auto problems = params.validate(); !problems.empty()) {
    std::string text = "caking study:";
    for (const auto& p : problems) text += "\n  " + p;
    throw std::invalid_argument(text);
  }
  const auto start = std::chrono::steady_clock::now();
  CakingStudy study;
  study.params = params;
  auto say = [&](const std::string& line) {
    if (report) report(line);
  };

  for (std::size_t h = 0; h < params.heights.size(); ++h) {
    dem::CakingCellParams cp = params.cell;
    cp.height = params.heights[h];
    dem::CakingCell cell = dem::make_caking_cell(cp);
    dem::Workspace ws(cell.model, cell.state, params.threads);
    dem::refresh(cell.model, cell.state, ws);
    study.shear_rate = cell.shear_rate;
    study.mean_mass = cell.mean_mass;
    study.inertial_number = dem::inertial_number(cell.shear_rate, 1, cell.pressure, 1);
    const std::int64_t sample_steps = std::max<std::int64_t>(1, steps_for(cell, ws, params.sample_strain));

    // 1. Steady shear at t_c = 0 (compaction to P first happens within it).
    CakingPreparation prep;
    prep.particles = cell.state.particles.size();
    {
      Progress progress("caking: prepare L_y=" + std::to_string(static_cast<int>(cp.height)),
                        steps_for(cell, ws, params.preparation_strain));
      std::int64_t done = 0;
      double strain = 0;
      try {
        shear_caking_cell(cell, ws, params.preparation_strain, sample_steps,
                          [&](const dem::CakingCell& c, const dem::CakingStepReport& r) {
                            done += sample_steps;
                            strain += sample_steps * c.shear_rate * ws.time_step;
                            progress.update(done);
                            prep.strain.push_back(strain);
                            prep.sigma_yy.push_back(r.load.sigma_yy);
                            prep.tau.push_back(r.load.tau);
                            prep.cell_height.push_back(r.height);
                            prep.max_overlap = std::max(prep.max_overlap, r.step.max_overlap_fraction);
                          });
      } catch (const std::runtime_error& e) {
        prep.failure = e.what();
      }
    }
    prep.shear_stress = mean_of_second_half(prep.tau);
    prep.height = mean_of_second_half(prep.cell_height);
    study.preparations.push_back(prep);
    if (!prep.failure.empty()) {
      say("preparing L_y = " + std::to_string(cp.height) + " stopped by " + prep.failure + ": its runs are left out");
      continue;
    }
    say("prepared L_y = " + std::to_string(prep.height) + " (" + std::to_string(prep.particles) +
        " disks): tau/P = " + std::to_string(prep.shear_stress));

    // 2. Each gamma_dot t_c from the same accommodated state.
    for (const double rate_time : params.rate_times) {
      CakingSeries series = run_caking_series(cell, prep.height, rate_time, params);
      if (!series.failure.empty())
        say("L_y = " + std::to_string(series.height) + ", gamma_dot t_c = " + std::to_string(rate_time) +
            ": stopped at strain " + std::to_string(series.strain.empty() ? 0.0 : series.strain.back()) + " by " +
            series.failure);
      say("L_y = " + std::to_string(series.height) + ", gamma_dot t_c = " + std::to_string(rate_time) +
          ": caked fraction " + std::to_string(series.final_caked_fraction) + " (decay rate " +
          std::to_string(series.caked_decay.rate) + " per strain, R^2 " + std::to_string(series.caked_decay.r_squared) +
          "), " + (series.is_homogeneous ? "homogeneous flow" : "band, median w_sb " + std::to_string(series.w_median)) +
          " (homogeneous in " + std::to_string(series.homogeneous_fraction) + " of the steady windows), peak I " +
          std::to_string(series.peak_inertial_number));
      study.series.push_back(std::move(series));
    }
  }

  // 3. The cohesionless limit (tau_0): the smallest cell without adhesion, from its prepared state.
  {
    dem::CakingCellParams cp = params.cell;
    cp.height = params.heights.front();
    cp.max_adhesion = 0;
    dem::CakingCell cell = dem::make_caking_cell(cp);
    dem::Workspace ws(cell.model, cell.state, params.threads);
    dem::refresh(cell.model, cell.state, ws);
    std::vector<double> taus;
    Progress progress("caking: cohesionless", steps_for(cell, ws, params.preparation_strain));
    std::int64_t done = 0;
    const std::int64_t sample_steps = std::max<std::int64_t>(1, steps_for(cell, ws, params.sample_strain));
    try {
      shear_caking_cell(cell, ws, params.preparation_strain, sample_steps,
                        [&](const dem::CakingCell&, const dem::CakingStepReport& r) {
                          done += sample_steps;
                          progress.update(done);
                          taus.push_back(r.load.tau);
                        });
      study.tau_cohesionless = mean_of_second_half(taus);
    } catch (const std::runtime_error& e) {
      // Without tau_0 there is no theory; the measured runs stand.
      study.cohesionless_failure = e.what();
      study.tau_cohesionless = std::numeric_limits<double>::quiet_NaN();
      say("the cohesionless run stopped by " + study.cohesionless_failure + ": no theory");
    }
  }
  double tau_adhesive = 0;
  std::size_t prepared = 0;
  for (const auto& p : study.preparations)
    if (p.failure.empty()) tau_adhesive += p.shear_stress, ++prepared;
  study.tau_adhesive = prepared ? tau_adhesive / static_cast<double>(prepared) : std::numeric_limits<double>::quiet_NaN();

  // Eq. 11 in the two limits: tau = tau_min + b sqrt(m P) gamma_dot.
  analysis::CakingRheologyParams& rh = study.rheology;
  rh.mass = study.mean_mass;
  rh.pressure = 1;
  rh.b_0 = params.b_0;
  rh.b_1 = params.b_1;
  const double inertial = std::sqrt(rh.mass * rh.pressure) * study.shear_rate;
  rh.tau_0 = study.tau_cohesionless - rh.b_0 * inertial;
  rh.tau_1 = study.tau_adhesive - (rh.b_0 + rh.b_1) * inertial - rh.tau_0;
  say("tau_0 = " + std::to_string(rh.tau_0) + " P, tau_1 = " + std::to_string(rh.tau_1) + " P");
  study.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return study;
}

}  // namespace vmst::instrument
