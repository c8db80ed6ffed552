// The discrepancy workflow `vmst diagnose` (issue 9): a measured session against a model (the
// protocol, run on the virtual instrument), with the statistics of analysis/discrepancy.h.
//
// Cost decides the shape. Every model run is a DEM run; a diagnosis needs an ensemble of seeds
// of the base model, about one run per candidate effect and seed, and the runs of the fits.
// Common random numbers: every candidate uses the same seeds and the same prepared packings as
// the base, so that candidates differ by their physics only. The expensive shared part, pouring
// and loading the bed, runs once per seed: the timeline gets a checkpoint after the first
// set_load, and every candidate restarts from it with its effects switched on there (an effect
// that acts on the preparation is set in the protocol instead and gets a preparation of its
// own; one that changes the contact law gets a cell of that law, restored from the base's bed;
// an imaging effect needs no DEM run: the base's DEM states are scanned again). Observables of every (model, effects, seed) are cached in the work directory, so a
// re-run, and every LM evaluation that revisits a point, costs nothing.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vmst/analysis/discrepancy.h"
#include "vmst/analysis/observables.h"
#include "vmst/analysis/track.h"
#include "vmst/instrument/effects.h"
#include "vmst/instrument/preset.h"
#include "vmst/instrument/protocol.h"
#include "vmst/instrument/session.h"
#include "vmst/xray/scene.h"

namespace vmst::instrument::diagnose {

// --- Observables of a session on disk (measured or simulated, the same code) ---

// The observable grid a session implies: capillary radius, bead size and the bed's height
// range, from the session's parameters (what an experimenter knows: no truth).
analysis::ObservableParams observable_params(const std::string& session);
// Sensor logs of its shear moves, and its tomograms segmented and linked as `vmst analyze` does;
// the tomograms of the steps `tomograms` holds are replaced by those (the same DEM states scanned
// again with other imaging errors).
analysis::SessionView read_session_view(const std::string& session, const std::map<std::int64_t, Volume>& tomograms = {});
analysis::Observables session_observables(const std::string& session, const analysis::ObservableParams& params,
                                          const std::map<std::int64_t, Volume>& tomograms = {});

// --- Model runs ---

// The library's candidates (is_candidate): instrument effects, switched on at the restart after
// the first load; imaging effects, the DEM states of the base's run (kept on disk) scanned again
// with the candidate's imaging errors, no DEM run; model effects in a cell of their contact law restarted
// from the base's loaded bed; preparation effects on a bed poured with them.
std::vector<std::string> library_candidates();

struct SimulatorParams {
  std::string work_directory;  // cache/, prepared/ beds and the runs' scratch sessions
  int threads = 0;             // DEM threads; 0: dem's choice
  // Model effects (contact law) poured with, as a hidden effect acts (true), or switched into
  // the cell at the restart from the base's loaded bed (false: the candidates', see run_into).
  bool model_effects_from_pour = false;
  bool verbose = false;        // a line per run on stderr
  // A session whose first tomogram's particles (segmented as `vmst analyze` does) are every
  // seed's initial packing instead of a pour (issue 9: a model that starts where the measurement
  // started); empty: each seed pours its own bed. The seeds then differ by the noise of the
  // sensors and the scans only, and preparation effects, which act on a pour, cannot be run.
  std::string initial_packing;
};

class Simulator {
 public:
  // `model`: the protocol the measurement followed (its seed is replaced by each run's seed).
  Simulator(const Protocol& model, const Preset& preset, const analysis::ObservableParams& observables,
            SimulatorParams params);
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  // The observables of the model with `effects` switched on after the load, at `seed`: from
  // the cache, or run from the seed's prepared bed.
  analysis::Observables observables(const std::vector<EffectSetting>& effects, std::uint64_t seed);
  // The same run written as a session into `directory` (kept), with the effects hidden: the
  // session's protocol and parameters are the model's, as a measurement's would be.
  void write_session(const std::vector<EffectSetting>& effects, std::uint64_t seed, const std::string& directory);

  int runs() const { return runs_; }          // DEM runs
  int rescans() const { return rescans_; }    // runs' DEM states scanned again (imaging candidates)
  int cache_hits() const { return cache_hits_; }
  int preparations() const { return preparations_; }
  bool starts_from_measured_packing() const { return !params_.initial_packing.empty(); }
  // The measured packing as placed in the cell (row i: the DEM's bead i; id: the label found in
  // the measured first tomogram), once a bed was prepared; null otherwise.
  const analysis::ParticleTable* measured_packing() const { return packing_ ? &*packing_ : nullptr; }

 private:
  struct Prepared;
  struct Source;
  Prepared& prepared(const std::vector<EffectSetting>& preparation, std::uint64_t seed);
  Prepared& prepared(const std::vector<EffectSetting>& preparation, const std::vector<EffectSetting>& law,
                     std::uint64_t seed);
  // `cells`, when given, receives the cell (capillary and pistons, no beads) at every scan of the run.
  void run_into(const std::vector<EffectSetting>& effects, std::uint64_t seed, const std::string& directory,
                std::vector<xray::Scene>* cells = nullptr);
  // The run of `effects` (no imaging effect) kept on disk with what its scans saw.
  Source& source(const std::vector<EffectSetting>& effects, std::uint64_t seed);
  analysis::Observables rescanned(const std::vector<EffectSetting>& effects, std::uint64_t seed);
  std::string cache_key(const std::vector<EffectSetting>& effects, std::uint64_t seed) const;

  Protocol model_;
  const Preset& preset_;
  analysis::ObservableParams observable_params_;
  SimulatorParams params_;
  std::string model_fingerprint_;
  std::map<std::string, std::unique_ptr<Prepared>> prepared_;
  std::map<std::string, std::unique_ptr<Source>> sources_;
  std::optional<analysis::ParticleTable> packing_;  // placed in the cell, when initial_packing is set
  int runs_ = 0, rescans_ = 0, cache_hits_ = 0, preparations_ = 0;
};

// --- The workflow ---

struct DiagnoseOptions {
  int seeds = 4;                       // ensemble size (common random numbers)
  std::uint64_t first_seed = 1000;     // seeds first_seed, first_seed + 1, ...
  // Null sessions calibrating the thresholds, the score test and the intervals: base-model runs
  // at seeds null_first_seed, +1, ..., none of them the ensemble's (nor, in the tests, a
  // measurement's): the residual of a model against an independent bed, as a measurement's is.
  int null_sessions = 4;
  std::uint64_t null_first_seed = 5000;
  double false_alarm = 0.01;           // family-wise, shared over the tests and the library
  double variance_pooling = 0;         // pulled this far towards the group median (0: a group may mix
                                       // channels of very different noise, images and sensors)
  double probe_fraction = 0.05;        // a candidate's probe: off + this x (max - off) of its first parameter
  // Per effect, the probe value itself [SI] (overrides the fraction). Imaging blurs at about a
  // voxel (4.4 um on the tiny and short presets): a blur adds in quadrature to the nominal PSF,
  // so well below it the signature is second order and a small probe sees noise. Beam hardening
  // at half the tube's spectral variance: its grey-value errors are small against the noise.
  std::map<std::string, double> probe = {{"detector_blur", 4e-6}, {"centre_of_rotation", 4e-6}, {"beam_hardening", 0.5}};
  int fit_top = 2;                     // candidates fitted fully by LM at least (more while no fit closes
                                       // the gap), and any ambiguous with one of them
  // Base-model parameters (effects that are not candidates, from their off values) refitted
  // together with an added effect (step 6), each with a difference step of this fraction of its
  // range above the off value. Empty: the winner alone.
  std::vector<std::string> base_parameters = {"contact_friction"};
  double base_step_fraction = 0.05;
  int max_iterations = 4;              // of each LM fit
  std::vector<std::string> candidates; // empty: library_candidates()
  double ambiguity_overlap = 0.9;
};

struct FittedEffect {
  std::string name, parameter;
  // sigma: the LM curvature's, times the square root of the signature's null inflation; the
  // interval: +- Student's t quantile (dof: the null sessions) x sigma, clipped to the range. SI.
  double value = 0, sigma = 0, interval_low = 0, interval_high = 0;
  double null_inflation = 1;
  double chi2 = 0, aic = 0, bic = 0;
  analysis::MisfitStatistics after;  // of the fitted data with the effect at `value` (simulated)
  int evaluations = 0;
  bool converged = false;
};

// The added effect refitted together with the base parameters (step 6).
struct JointRefit {
  std::vector<FittedEffect> parameters;  // the winner first, then the base parameters (value, sigma, interval)
  double chi2 = 0, aic = 0, bic = 0;
  analysis::MisfitStatistics after;
  int evaluations = 0;
  bool converged = false;
  Eigen::VectorXd fitted;                // model means at the joint values
  double held_out_after = 0;             // chi^2 per observable
};

struct GroupMisfit {
  std::string group;
  double before = 0, after = 0;  // chi^2 per observable, fitted data
  double after_refit = 0;        // with the joint refit (= after when there is none)
  double held_out_before = 0, held_out_after = 0;  // chi^2 per observable of its held-out step
};

struct DiagnoseReport {
  analysis::Observables measured;   // all observables
  Eigen::VectorXd base, fitted;     // model means before and after (= base when nothing is added)
  Eigen::VectorXd sigma;            // per observable, the fixed covariance's diagonal, sqrt
  std::vector<bool> held_out;       // observables not used for detection, ranking or fitting
  analysis::DetectionThresholds thresholds;  // from the null sessions (null_moment_thresholds)
  std::vector<analysis::MisfitStatistics> nulls;  // of each null session against the base
  analysis::Decision decision;
  analysis::Ranking ranking;
  std::vector<analysis::MisfitCell> cells;  // localisation of the fitted data's misfit
  std::vector<FittedEffect> fits;           // best AIC first
  std::optional<JointRefit> refit;          // when an effect is added and base parameters are named
  double base_aic = 0, base_bic = 0;
  std::vector<GroupMisfit> groups;
  double held_out_before = 0, held_out_after = 0;  // chi^2 per observable
  int simulations = 0, rescans = 0, cache_hits = 0;  // DEM runs, imaging rescans of kept runs, cache hits
};

DiagnoseReport diagnose(Simulator& simulator, const analysis::Observables& measured, const DiagnoseOptions& options);

// The figures: measured vs model before/after in units of sigma, and the discrepancy map.
void write_figures(const DiagnoseReport& report, const std::string& directory);

// A model started from the measured first tomogram against the measurement, bead by bead: each
// bead found in the measured first tomogram and placed in the model, followed through the
// measurement's links (as vmst analyze tracks them) and through the model's base run at `seed`
// (its true positions; the run is written to `model_session`). One table per tomogram on each
// side, ids the measured first tomogram's labels. Throws std::invalid_argument when the
// simulator does not start from a measured packing.
struct ParticleComparison {
  std::vector<analysis::ParticleTable> measured, model;
  std::vector<analysis::FrameComparison> tomograms;
};
ParticleComparison compare_particles(Simulator& simulator, const std::string& measured_session, std::uint64_t seed,
                                     const std::string& model_session);

}  // namespace vmst::instrument::diagnose
