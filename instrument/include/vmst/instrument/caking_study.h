// The protocol of the 2D caking study (chapter section 3, issue 8 part 1), natural units
// P = <d> = rho = 1. Per height L_y: prepare a steady sheared state with t_c = 0 (the
// adhesion-dominated limit, which also gives tau_0 + tau_1), then for each gamma_dot t_c
// shear the fully accommodated state on with that t_c, sampling the caked fraction (contacts
// older than t_c) over strain and fitting eq. 8 to the local shear rate of each strain window.
// One more run without adhesion gives the cohesionless stress tau_0. The theory of
// analysis/caking_theory.h then takes these tau's and predicts w_sb against the measured one.
// Each seed repeats the whole series on its own cell (the chapter repeats its runs many times
// and reports the median width with the 0.1-0.9 quantiles); the runs are independent, so they
// go in parallel, one DEM thread each.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "vmst/analysis/caking.h"
#include "vmst/analysis/caking_theory.h"
#include "vmst/dem/caking_cell.h"

namespace vmst::instrument {

struct CakingStudyParams {
  dem::CakingCellParams cell;                 // height and seed are set per run from `heights`, `seeds`
  std::vector<double> heights{10, 20};        // L_y [<d>]
  std::vector<std::uint64_t> seeds{1};        // one replicate of every run per seed (sizes and order)
  std::vector<double> rate_times{0.3, 1, 3, 10, 80};  // gamma_dot t_c
  double preparation_strain = 2;   // steady shear at t_c = 0 before each series
  double total_strain = 10;        // per gamma_dot t_c (chapter: 30)
  double sample_strain = 0.05;     // caked fraction every this much strain
  double window_strain = 1;        // the shear-rate profile is averaged over windows of this strain
  double steady_from = 0.3;        // windows after this fraction of total_strain give the w_sb statistics
  double slab = 1;                 // slab height of the velocity profile [<d>]
  // Threads in all (0: every core). Independent runs (preparations, then the gamma_dot t_c runs
  // with the cohesionless one) go min(threads, runs) at once on one DEM thread each; a lone run
  // takes every thread (0: the DEM's own choice by size). The numbers do not depend on it.
  int threads = 0;
  // Inertial slopes of eq. 11 (b_0, b_1): not measured here, see caking_study.cpp.
  double b_0 = 1.1, b_1 = 0;

  std::vector<std::string> validate() const;
};

// Eq. 8 fitted to the local shear rate of each strain window of a sheared cell.
struct FlowWindows {
  std::vector<double> end, w_sb, y_sb;  // the window's end strain, the fit
  std::vector<double> delta_bic;        // BIC(eq. 8) - BIC(homogeneous)
  std::vector<bool> homogeneous;
  analysis::ShearRateProfile last_profile;  // Fig. 7 right
  analysis::BandFit last_fit;
};

// The band statistics of Fig. 8 over the steady windows (window end beyond `steady_strain`)
// of one or several runs: windows fitted without a band count as homogeneous, the widths are
// those of the windows with a band, and the flow is homogeneous when more than half of the
// windows are. Quantiles are NaN without a band window.
struct BandStatistics {
  std::size_t windows = 0;
  double homogeneous_fraction = 0;
  bool is_homogeneous = false;
  double w_median = 0, w_q10 = 0, w_q90 = 0;
};

// How long the contacts of a sheared cell live: older_fraction[k] is the share of its uncaked
// touching contacts older than age_strain(k) / gamma_dot = (k + 1) age_step / gamma_dot, pooled
// over the samples of the steady part. The ages reach only as far as the sampling starts from,
// so every sample can hold a contact of every age. The chapter takes the mean contact life to
// be 1/gamma_dot.
struct ContactSurvival {
  static constexpr double age_step = 0.1;  // [strain]
  std::vector<double> older_fraction;
  static double age_strain(std::size_t k) { return age_step * static_cast<double>(k + 1); }
  double older_than_one() const;  // the share older than 1/gamma_dot; NaN when the ages stop short of it
};

// Where the caked contacts are: the touching contacts by height, per strain window (its
// samples pooled), in the slabs of the shear-rate profile, and the share of them caked (NaN
// where a slab held no contact); and at each window's end, the clusters the caked contacts
// join particles into (dem::caked_clusters).
struct CakedProfile {
  std::vector<double> y;                       // slab centres over the run's mean height [<d>]
  std::vector<std::vector<double>> contacts;   // [window][slab]: touching pairs, mean per sample
  std::vector<std::vector<double>> fraction;   // [window][slab]: caked / touching; windows of FlowWindows
  std::vector<std::size_t> largest_cluster;    // [window]: particles in the largest caked cluster
  std::vector<double> cluster_size;            // [window]: the mean cluster of a caked particle, sum s^2 / sum s
};

struct CakingSeries {
  double nominal_height = 0;  // L_y asked for (an entry of `heights`) [<d>]
  std::uint64_t seed = 0;
  double height = 0;      // mean L_y during the run [<d>]
  double rate_time = 0;   // gamma_dot t_c
  std::size_t particles = 0;
  std::vector<double> strain, caked_fraction;         // Fig. 7 left
  FlowWindows windows;
  CakedProfile caked_profile;                         // the caked fraction by height, per window
  double final_caked_fraction = 0;                    // Fig. 7 inset
  analysis::ExponentialDecay caked_decay;             // of caked_fraction over strain
  BandStatistics bands;                               // of this run's steady windows (Fig. 8 right)
  ContactSurvival uncaked_ages;                       // the run's own contacts, younger than t_c
  double peak_inertial_number = 0;                    // median over the steady windows of the profile's peak I
  double shear_stress = 0;                            // mean tau over the steady part [P]
  double max_overlap = 0;                             // largest overlap at the profile samples [of a diameter]
  std::string failure;                                // the DEM fault that ended the run early ("" none)
};

BandStatistics band_statistics(const std::vector<const FlowWindows*>& runs, double steady_strain);

struct CakingPreparation {
  double nominal_height = 0;         // L_y asked for [<d>]
  std::uint64_t seed = 0;
  double height = 0;                 // mean L_y over the second half [<d>]
  std::size_t particles = 0;
  std::vector<double> strain, sigma_yy, tau, cell_height;  // sampled over the preparation
  FlowWindows windows;
  BandStatistics bands;              // of the second half's windows: the flow the runs start from
  ContactSurvival ages;              // of the second half, t_c = 0: every contact counts
  double shear_stress = 0;           // mean tau over the second half [P]
  double max_overlap = 0;            // of a diameter
  std::string failure;               // the DEM fault that stopped it ("" none): the height's runs are left out
};

// One (height, gamma_dot t_c) over all seeds: Fig. 8 right and the Fig. 7 inset.
struct CakingPooled {
  double nominal_height = 0, height = 0;  // asked for, and the mean over the runs [<d>]
  double rate_time = 0;
  std::size_t runs = 0;                   // that finished (a faulted run is left out)
  BandStatistics bands;
  double caked_mean = 0, caked_min = 0, caked_max = 0;  // final caked fraction over the runs
};

struct CakingStudy {
  CakingStudyParams params;
  double shear_rate = 0;       // gamma_dot [sqrt(P/(rho <d>^2))]
  double inertial_number = 0;  // gamma_dot <d> / sqrt(P / rho)
  double mean_mass = 0;
  std::vector<CakingPreparation> preparations;  // per seed and height
  std::vector<CakingSeries> series;             // per seed, height and gamma_dot t_c (in that nesting)
  std::vector<CakingPooled> pooled;             // per height and gamma_dot t_c, over the seeds
  double tau_adhesive = 0, tau_cohesionless = 0;  // steady shear stress at t_c = 0 / without adhesion [P] (NaN: not measured)
  std::string cohesionless_failure;             // the DEM fault that stopped the cohesionless run ("" none)
  ContactSurvival cohesionless_ages;            // of that run's second half: contacts without adhesion
  analysis::CakingRheologyParams rheology;      // tau_0, tau_1 filled from them
  double seconds = 0;                           // wall clock
};

// Runs the study; `report` (optional) receives one line per finished run. A DEM fault ends
// only the run it happens in, named there, and the study goes on: a gamma_dot t_c run keeps
// what it measured (run_caking_series), a failed preparation leaves its height's runs out, a
// failed cohesionless run leaves tau_0 and the theory NaN.
CakingStudy run_caking_study(const CakingStudyParams& params, const std::function<void(const std::string&)>& report = {});

// One gamma_dot t_c run of the study: a copy of `prepared` (sheared at t_c = 0 to a mean
// height `prepared_height`) has its touching contacts caked and is sheared on to
// params.total_strain with t_c = rate_time / gamma_dot on `dem_threads` (0: automatic).
// A DEM fault ends this run only: the series keeps what was measured up to the fault and
// names the fault in `failure`. `on_progress` (optional) is told of each batch of strain done.
CakingSeries run_caking_series(const dem::CakingCell& prepared, double prepared_height, double rate_time,
                               const CakingStudyParams& params, int dem_threads,
                               const std::function<void(double)>& on_progress = {});

// Shears `cell` for `strain` (gamma_dot t) with its current laws; `on_sample` sees the cell
// every `sample_steps` steps. Throws on a DEM failure, naming it.
void shear_caking_cell(dem::CakingCell& cell, dem::Workspace& ws, double strain, std::int64_t sample_steps,
                       const std::function<void(const dem::CakingCell&, const dem::CakingStepReport&)>& on_sample);

}  // namespace vmst::instrument
