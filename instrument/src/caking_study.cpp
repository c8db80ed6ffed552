#include "vmst/instrument/caking_study.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <optional>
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

// One progress line for runs that go in parallel, counted in strain (thousandths).
class SharedProgress {
 public:
  SharedProgress(std::string label, double total_strain)
      : bar_(std::move(label), std::llround(1000 * total_strain), "strain/1000") {}
  void add(double strain) {
    const std::lock_guard lock(mutex_);
    done_ += strain;
    bar_.update(std::llround(1000 * done_));
  }

 private:
  std::mutex mutex_;
  Progress bar_;
  double done_ = 0;
};

// Runs task(k, dem_threads) for k in [0, count): up to `threads` at once (0: every core), one
// DEM thread each, as the runs of the study are small and independent; a lone task gets every
// thread (0: the DEM's choice). Each task writes only its own slots, so the results do not
// depend on the order the tasks finish in. An exception escaping a task is rethrown after all.
void run_independent(std::size_t count, int threads, const std::function<void(std::size_t, int)>& task) {
  const std::size_t cores = static_cast<std::size_t>(threads > 0 ? threads : std::max(1, omp_get_max_threads()));
  const int at_once = static_cast<int>(std::clamp<std::size_t>(count, 1, cores));
  const int dem_threads = at_once > 1 ? 1 : threads;
  std::exception_ptr error;
  std::mutex error_mutex;
#pragma omp parallel for schedule(dynamic, 1) num_threads(at_once)
  for (std::size_t k = 0; k < count; ++k) {
    try {
      task(k, dem_threads);
    } catch (...) {
      const std::lock_guard lock(error_mutex);
      if (!error) error = std::current_exception();
    }
  }
  if (error) std::rethrow_exception(error);
}

std::string describe_flow(const BandStatistics& b, const std::string& windows) {
  return (b.is_homogeneous ? std::string("homogeneous flow") : "band, median w_sb " + std::to_string(b.w_median)) +
         " (homogeneous in " + std::to_string(b.homogeneous_fraction) + " of the " + windows + " windows)";
}

// ", x of the <whose> contacts older than 1/gamma_dot" when the ages reach that far.
std::string describe_older_than_one(const ContactSurvival& ages, const std::string& whose) {
  const double share = ages.older_than_one();
  return std::isfinite(share) ? ", " + std::to_string(share) + " of " + whose + " contacts older than 1/gamma_dot" : "";
}

// ", largest caked cluster n of N disks (a caked disk's cluster m on average)" at the last window.
std::string describe_clusters(const CakingSeries& series) {
  const CakedProfile& p = series.caked_profile;
  if (p.largest_cluster.empty()) return "";
  return ", largest caked cluster " + std::to_string(p.largest_cluster.back()) + " of " + std::to_string(series.particles) +
         " disks (a caked disk's cluster " + std::to_string(p.cluster_size.back()) + " on average)";
}

// The age histogram of a cell's uncaked contacts, pooled over samples into a ContactSurvival:
// ages in steps of ContactSurvival::age_step / gamma_dot up to `reach_strain` and short of t_c
// (older ones are caked).
// Its options also count the caked contacts, so one diagnose() serves both.
class AgeSampler {
 public:
  AgeSampler(const dem::CakingCell& cell, double reach_strain) {
    const double reach = cell.t_c > 0 ? std::min(reach_strain, cell.t_c * cell.shear_rate) : reach_strain;
    options_.caking_time = cell.t_c;
    options_.age_bin_width = ContactSurvival::age_step / cell.shear_rate;
    options_.age_bins = static_cast<int>(std::floor(reach / ContactSurvival::age_step + 1e-9));
    younger_.assign(static_cast<std::size_t>(options_.age_bins), 0);
  }
  const dem::DiagnosticsOptions& options() const { return options_; }
  void add(const dem::Diagnostics& d) {
    uncaked_ += d.touching_pairs - d.caked_pairs;
    for (std::size_t k = 0; k < younger_.size(); ++k) younger_[k] += d.age_histogram[k];
  }
  ContactSurvival survival() const {
    ContactSurvival s;
    std::size_t below = 0;
    for (std::size_t k = 0; k < younger_.size() && uncaked_ > 0; ++k) {
      below += younger_[k];
      s.older_fraction.push_back(1 - static_cast<double>(below) / static_cast<double>(uncaked_));
    }
    return s;
  }

 private:
  dem::DiagnosticsOptions options_;
  std::vector<std::size_t> younger_;
  std::size_t uncaked_ = 0;
};

// Slabs of the profiles over a cell of height L_y: about params.slab high, at least 4.
std::size_t slab_count(double height, const CakingStudyParams& params) {
  return static_cast<std::size_t>(std::max(4.0, std::round(height / params.slab)));
}

// The caked and touching contacts by slab, pooled over the samples of a strain window, and
// the caked clusters at its end.
class CakedProfileSampler {
 public:
  explicit CakedProfileSampler(std::size_t slabs) : touching_(slabs, 0), caked_(slabs, 0) {}
  void add(const dem::Diagnostics& d) {
    for (std::size_t k = 0; k < touching_.size(); ++k) touching_[k] += d.touching_by_slab[k], caked_[k] += d.caked_by_slab[k];
    ++samples_;
  }
  void close_window(const dem::CakingCell& cell, CakedProfile& profile) {
    const std::vector<std::size_t> clusters = dem::caked_clusters(cell.state, cell.t_c);
    double particles = 0, squares = 0;
    for (const std::size_t size : clusters) particles += static_cast<double>(size), squares += static_cast<double>(size * size);
    profile.largest_cluster.push_back(clusters.empty() ? 0 : clusters.front());
    profile.cluster_size.push_back(clusters.empty() ? 0 : squares / particles);
    std::vector<double>& contacts = profile.contacts.emplace_back(touching_.size());
    std::vector<double>& fraction = profile.fraction.emplace_back(touching_.size());
    for (std::size_t k = 0; k < touching_.size(); ++k) {
      contacts[k] = static_cast<double>(touching_[k]) / static_cast<double>(samples_);
      fraction[k] = touching_[k] ? static_cast<double>(caked_[k]) / static_cast<double>(touching_[k])
                                 : std::numeric_limits<double>::quiet_NaN();
    }
    std::fill(touching_.begin(), touching_.end(), 0);
    std::fill(caked_.begin(), caked_.end(), 0);
    samples_ = 0;
  }

 private:
  std::vector<std::size_t> touching_, caked_;
  std::size_t samples_ = 0;
};

// The sampling of a sheared cell shared by the preparation and the runs: velocities every
// `profile_steps` (10 per load sample, for a smoother profile), a load sample every
// params.sample_strain, and every params.window_strain the window's local shear rate fitted by
// eq. 8 into `windows`.
class FlowSampler {
 public:
  FlowSampler(const dem::CakingCell& cell, const dem::Workspace& ws, double height, const CakingStudyParams& params)
      : profile_(slab_count(height, params)),
        sample_steps_(std::max<std::int64_t>(1, steps_for(cell, ws, params.sample_strain))),
        profile_steps_(std::max<std::int64_t>(1, sample_steps_ / 10)),
        window_samples_(std::max<std::int64_t>(
            1, static_cast<std::int64_t>(std::lround(params.window_strain / params.sample_strain)))),
        strain_per_profile_(static_cast<double>(profile_steps_) * cell.shear_rate * ws.time_step) {}

  std::int64_t profile_steps() const { return profile_steps_; }
  double strain_per_profile() const { return strain_per_profile_; }
  double strain() const { return strain_; }

  // Takes the cell's velocities; true when a load sample is due (strain() is then its strain).
  bool add(const dem::CakingCell& c) {
    const dem::ParticleState& p = c.state.particles;
    profile_.add(p.y, p.vx, p.mass, dem::cell_height(c));
    if (++profiles_ % 10 != 0) return false;
    strain_ += 10 * strain_per_profile_;
    ++samples_;
    return true;
  }

  // After a load sample: closes the window if one is due, returning its fit.
  std::optional<analysis::BandFit> close_window(const dem::CakingCell& c, FlowWindows& windows) {
    if (samples_ % window_samples_ != 0) return std::nullopt;
    windows.last_profile = analysis::shear_rate_profile(profile_, c.shear_rate * profile_.mean_height());
    windows.last_fit = analysis::fit_band(windows.last_profile, c.shear_rate);
    windows.end.push_back(strain_);
    windows.w_sb.push_back(windows.last_fit.w_sb);
    windows.y_sb.push_back(windows.last_fit.y_sb);
    windows.delta_bic.push_back(windows.last_fit.delta_bic);
    windows.homogeneous.push_back(windows.last_fit.is_homogeneous);
    profile_.clear();
    return windows.last_fit;
  }

 private:
  analysis::VelocityProfile profile_;
  std::int64_t sample_steps_, profile_steps_, window_samples_;
  double strain_per_profile_;
  std::int64_t profiles_ = 0, samples_ = 0;
  double strain_ = 0;
};

// Shears a fresh cell at its current laws for params.preparation_strain, sampling the load and
// the flow; the steady stress, height and flow are those of the second half.
CakingPreparation prepare_caking_cell(dem::CakingCell& cell, const CakingStudyParams& params, int dem_threads,
                                      SharedProgress& progress) {
  dem::Workspace ws(cell.model, cell.state, dem_threads);
  dem::refresh(cell.model, cell.state, ws);
  CakingPreparation prep;
  prep.nominal_height = cell.params.height;
  prep.seed = cell.params.seed;
  prep.particles = cell.state.particles.size();
  FlowSampler sampler(cell, ws, cell.params.height, params);
  const double steady_strain = params.preparation_strain / 2;
  AgeSampler ages(cell, steady_strain);
  try {
    shear_caking_cell(cell, ws, params.preparation_strain, sampler.profile_steps(),
                      [&](const dem::CakingCell& c, const dem::CakingStepReport& r) {
                        progress.add(sampler.strain_per_profile());
                        prep.max_overlap = std::max(prep.max_overlap, r.step.max_overlap_fraction);
                        if (!sampler.add(c)) return;
                        prep.strain.push_back(sampler.strain());
                        prep.sigma_yy.push_back(r.load.sigma_yy);
                        prep.tau.push_back(r.load.tau);
                        prep.cell_height.push_back(r.height);
                        sampler.close_window(c, prep.windows);
                        if (sampler.strain() >= steady_strain) ages.add(dem::diagnose(c.model, c.state, ages.options()));
                      });
  } catch (const std::runtime_error& e) {
    prep.failure = e.what();
  }
  prep.shear_stress = mean_of_second_half(prep.tau);
  prep.height = mean_of_second_half(prep.cell_height);
  prep.bands = band_statistics({&prep.windows}, steady_strain);
  prep.ages = ages.survival();
  return prep;
}

// Fig. 8 right and the Fig. 7 inset over the seeds: per height and gamma_dot t_c, the steady
// windows of every finished run together, and the spread of their final caked fractions.
std::vector<CakingPooled> pool_over_seeds(const CakingStudy& study) {
  const CakingStudyParams& params = study.params;
  std::vector<CakingPooled> pooled;
  for (const double nominal : params.heights)
    for (const double rate_time : params.rate_times) {
      std::vector<const CakingSeries*> runs;
      for (const CakingSeries& r : study.series)
        if (r.nominal_height == nominal && r.rate_time == rate_time && r.failure.empty()) runs.push_back(&r);
      CakingPooled p;
      p.nominal_height = nominal;
      p.rate_time = rate_time;
      p.runs = runs.size();
      std::vector<const FlowWindows*> windows;
      for (const CakingSeries* r : runs) windows.push_back(&r->windows);
      p.bands = band_statistics(windows, params.steady_from * params.total_strain);
      if (runs.empty()) {
        p.height = p.caked_mean = p.caked_min = p.caked_max = std::numeric_limits<double>::quiet_NaN();
      } else {
        p.caked_min = p.caked_max = runs.front()->final_caked_fraction;
        for (const CakingSeries* r : runs) {
          p.height += r->height / static_cast<double>(runs.size());
          p.caked_mean += r->final_caked_fraction / static_cast<double>(runs.size());
          p.caked_min = std::min(p.caked_min, r->final_caked_fraction);
          p.caked_max = std::max(p.caked_max, r->final_caked_fraction);
        }
      }
      pooled.push_back(p);
    }
  return pooled;
}

}  // namespace

std::vector<std::string> CakingStudyParams::validate() const {
  std::vector<std::string> problems;
  for (const auto& p : cell.validate()) problems.push_back("cell: " + p);
  if (heights.empty()) problems.push_back("heights: at least one");
  for (double h : heights)
    if (!(h >= 3 * (cell.max_diameter + 0.1))) problems.push_back("heights: each must hold 3 of the largest disks");
  if (seeds.empty()) problems.push_back("seeds: at least one");
  for (std::size_t k = 0; k < seeds.size(); ++k)
    if (std::find(seeds.begin(), seeds.begin() + static_cast<std::ptrdiff_t>(k), seeds[k]) != seeds.begin() + static_cast<std::ptrdiff_t>(k))
      problems.push_back("seeds: " + std::to_string(seeds[k]) + " twice (a repeated seed repeats its runs exactly)");
  if (threads < 0) problems.push_back("threads must be >= 0 (0: every core)");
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

double ContactSurvival::older_than_one() const {
  const auto one = static_cast<std::size_t>(std::lround(1 / age_step)) - 1;
  return one < older_fraction.size() ? older_fraction[one] : std::numeric_limits<double>::quiet_NaN();
}

BandStatistics band_statistics(const std::vector<const FlowWindows*>& runs, double steady_strain) {
  BandStatistics b;
  std::vector<double> widths;
  std::size_t homogeneous = 0;
  for (const FlowWindows* r : runs)
    for (std::size_t k = 0; k < r->end.size(); ++k) {
      if (!(r->end[k] > steady_strain)) continue;
      ++b.windows;
      if (r->homogeneous[k]) ++homogeneous;
      else widths.push_back(r->w_sb[k]);
    }
  b.homogeneous_fraction = b.windows ? static_cast<double>(homogeneous) / static_cast<double>(b.windows) : 0;
  b.is_homogeneous = 2 * homogeneous > b.windows;
  b.w_median = analysis::quantile(widths, 0.5);
  b.w_q10 = analysis::quantile(widths, 0.1);
  b.w_q90 = analysis::quantile(widths, 0.9);
  return b;
}

CakingSeries run_caking_series(const dem::CakingCell& prepared, double prepared_height, double rate_time,
                               const CakingStudyParams& params, int dem_threads,
                               const std::function<void(double)>& on_progress) {
  dem::CakingCell run = prepared;
  dem::set_accommodation_time(run, rate_time / run.shear_rate, true);
  dem::Workspace ws(run.model, run.state, dem_threads);
  dem::refresh(run.model, run.state, ws);
  CakingSeries series;
  series.nominal_height = run.params.height;
  series.seed = run.params.seed;
  series.rate_time = rate_time;
  series.particles = run.state.particles.size();
  FlowSampler sampler(run, ws, prepared_height, params);
  const double steady_strain = params.steady_from * params.total_strain;
  AgeSampler ages(run, steady_strain);
  const std::size_t slabs = slab_count(prepared_height, params);
  dem::DiagnosticsOptions diagnostics = ages.options();
  diagnostics.slabs = static_cast<int>(slabs);
  CakedProfileSampler caked_by_height(slabs);
  std::vector<double> taus, heights, steady_peak_i;
  try {
    shear_caking_cell(run, ws, params.total_strain, sampler.profile_steps(),
                      [&](const dem::CakingCell& c, const dem::CakingStepReport& r) {
                        series.max_overlap = std::max(series.max_overlap, r.step.max_overlap_fraction);
                        if (on_progress) on_progress(sampler.strain_per_profile());
                        if (!sampler.add(c)) return;
                        const double strain = sampler.strain();
                        const dem::Diagnostics d = dem::diagnose(c.model, c.state, diagnostics);
                        caked_by_height.add(d);
                        series.strain.push_back(strain);
                        series.caked_fraction.push_back(d.caked_fraction);
                        if (strain >= steady_strain) {
                          ages.add(d);
                          taus.push_back(r.load.tau);
                          heights.push_back(r.height);
                        }
                        const std::optional<analysis::BandFit> fit = sampler.close_window(c, series.windows);
                        if (fit) caked_by_height.close_window(c, series.caked_profile);
                        // Natural units: <d> = P = rho = 1.
                        if (fit && strain > steady_strain)
                          steady_peak_i.push_back(analysis::peak_inertial_number(
                              *fit, series.windows.last_profile.height, c.shear_rate, 1, 1, 1));
                      });
  } catch (const std::runtime_error& e) {
    series.failure = e.what();
  }
  series.final_caked_fraction = series.caked_fraction.empty() ? 0 : series.caked_fraction.back();
  series.caked_decay = analysis::fit_exponential_decay(series.strain, series.caked_fraction);
  series.bands = band_statistics({&series.windows}, steady_strain);
  series.uncaked_ages = ages.survival();
  series.peak_inertial_number = analysis::quantile(steady_peak_i, 0.5);
  double tau_sum = 0, height_sum = 0;
  for (std::size_t k = 0; k < taus.size(); ++k) tau_sum += taus[k], height_sum += heights[k];
  series.shear_stress = taus.empty() ? 0 : tau_sum / static_cast<double>(taus.size());
  series.height = heights.empty() ? prepared_height : height_sum / static_cast<double>(heights.size());
  for (std::size_t k = 0; k < slabs; ++k)
    series.caked_profile.y.push_back((static_cast<double>(k) + 0.5) * series.height / static_cast<double>(slabs));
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
  std::mutex report_mutex;
  auto say = [&](const std::string& line) {
    const std::lock_guard lock(report_mutex);
    if (report) report(line);
  };

  // 1. Per seed and height, steady shear at t_c = 0 (compaction to P first happens within it).
  const std::size_t heights = params.heights.size();
  const std::size_t jobs = params.seeds.size() * heights;
  std::vector<dem::CakingCell> cells(jobs);
  study.preparations.resize(jobs);
  {
    SharedProgress progress("caking: prepare", static_cast<double>(jobs) * params.preparation_strain);
    run_independent(jobs, params.threads, [&](std::size_t j, int dem_threads) {
      dem::CakingCellParams cp = params.cell;
      cp.seed = params.seeds[j / heights];
      cp.height = params.heights[j % heights];
      cells[j] = dem::make_caking_cell(cp);
      study.preparations[j] = prepare_caking_cell(cells[j], params, dem_threads, progress);
      const CakingPreparation& prep = study.preparations[j];
      if (!prep.failure.empty())
        say("preparing L_y = " + std::to_string(cp.height) + " (seed " + std::to_string(cp.seed) + ") stopped by " +
            prep.failure + ": its runs are left out");
      else
        say("prepared L_y = " + std::to_string(prep.height) + " (seed " + std::to_string(cp.seed) + ", " +
            std::to_string(prep.particles) + " disks): tau/P = " + std::to_string(prep.shear_stress) + ", " +
            describe_flow(prep.bands, "second half") + describe_older_than_one(prep.ages, "the"));
    });
  }
  const dem::CakingCell& last = cells.back();
  study.shear_rate = last.shear_rate;
  study.mean_mass = last.mean_mass;
  study.inertial_number = dem::inertial_number(last.shear_rate, 1, last.pressure, 1);

  // 2. Each gamma_dot t_c from its prepared, accommodated state, and the cohesionless limit
  //    (tau_0): the first seed's smallest cell without adhesion, sheared from loose rows.
  std::vector<std::size_t> series_job;  // the preparation each series starts from
  for (std::size_t j = 0; j < jobs; ++j)
    if (study.preparations[j].failure.empty()) series_job.insert(series_job.end(), params.rate_times.size(), j);
  study.series.resize(series_job.size());
  std::vector<double> cohesionless_taus;
  {
    SharedProgress progress("caking: runs", static_cast<double>(series_job.size()) * params.total_strain +
                                                params.preparation_strain);
    run_independent(series_job.size() + 1, params.threads, [&](std::size_t k, int dem_threads) {
      if (k == series_job.size()) {
        dem::CakingCellParams cp = params.cell;
        cp.seed = params.seeds.front();
        cp.height = params.heights.front();
        cp.max_adhesion = 0;
        dem::CakingCell cell = dem::make_caking_cell(cp);
        const CakingPreparation run = prepare_caking_cell(cell, params, dem_threads, progress);
        if (run.failure.empty()) {
          study.tau_cohesionless = run.shear_stress;
          study.cohesionless_ages = run.ages;
          say("cohesionless L_y = " + std::to_string(run.height) + ": tau/P = " + std::to_string(run.shear_stress) +
              describe_older_than_one(run.ages, "the"));
        } else {
          // Without tau_0 there is no theory; the measured runs stand.
          study.cohesionless_failure = run.failure;
          study.tau_cohesionless = std::numeric_limits<double>::quiet_NaN();
          say("the cohesionless run stopped by " + run.failure + ": no theory");
        }
        return;
      }
      const std::size_t j = series_job[k];
      const CakingPreparation& prep = study.preparations[j];
      const double rate_time = params.rate_times[k % params.rate_times.size()];
      CakingSeries& series = study.series[k];
      series = run_caking_series(cells[j], prep.height, rate_time, params, dem_threads,
                                 [&](double strain) { progress.add(strain); });
      const std::string run = "L_y = " + std::to_string(series.height) + " (seed " + std::to_string(series.seed) +
                              "), gamma_dot t_c = " + std::to_string(rate_time);
      if (!series.failure.empty())
        say(run + ": stopped at strain " + std::to_string(series.strain.empty() ? 0.0 : series.strain.back()) + " by " +
            series.failure);
      say(run + ": caked fraction " + std::to_string(series.final_caked_fraction) + " (decay rate " +
          std::to_string(series.caked_decay.rate) + " per strain, R^2 " + std::to_string(series.caked_decay.r_squared) +
          "), " + describe_flow(series.bands, "steady") + ", peak I " + std::to_string(series.peak_inertial_number) +
          describe_older_than_one(series.uncaked_ages, "its uncaked") + describe_clusters(series));
    });
  }
  study.pooled = pool_over_seeds(study);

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
