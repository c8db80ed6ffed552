// The statistics of the discrepancy workflow (issue 9; shared/reference/instrument_and_calibration.md
// B2-B7): observables with coordinates, a fixed noise covariance and whitening, detection of a
// misfit (global chi^2 and structured-residual statistics), localisation by group x step x
// height, ranking of candidate effects by a score test on their sensitivity signatures, and
// information criteria. Plain data in and out: the simulations that produce the observables and
// the signatures are the caller's.
//
// Everything below works on whitened residuals r = L^-1 (y - f) with L L^T = Sigma, the fixed
// covariance (measurement noise plus the spread of the simulation over seeds). A fixed Sigma is
// what makes chi^2, AIC and BIC comparable between candidate models.
#pragma once

// GCC 12 reports false -Wmaybe-uninitialized and -Warray-bounds inside its own AVX-512 intrinsics wherever
// Eigen's dense matrix products are inlined (GCC bug 105593, fixed in GCC 13); the state at the point the
// intrinsics header is read is what GCC consults, hence around the include.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Warray-bounds"
#include <Eigen/Dense>
#pragma GCC diagnostic pop
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace vmst::analysis {

// One scalar observable and the coordinates that let a misfit be localised.
struct ObservableKey {
  std::string group;    // e.g. "torque", "axial_position", "band_z", "band_w", "density"
  int step = 0;         // index of the scan step it belongs to
  double position = 0;  // coordinate within the step (height z [m], shear angle [rad], ...)
};

struct Observables {
  std::vector<ObservableKey> keys;
  std::vector<double> values;

  void add(std::string_view group, int step, double position, double value);
  std::size_t size() const { return values.size(); }
  Eigen::VectorXd vector() const;
};

// Sample covariance of an ensemble of runs (rows of `runs`, one per seed), shrunk towards its
// diagonal, Sigma = (1 - shrinkage) S + shrinkage diag(S): with fewer seeds than observables S is
// singular, and the shrinkage keeps the off-diagonal structure the ensemble can support.
Eigen::MatrixXd ensemble_covariance(const Eigen::MatrixXd& runs, double shrinkage);

// Whitening by the Cholesky factor of a fixed covariance. Throws std::invalid_argument when
// Sigma is not symmetric positive definite.
class Whitener {
 public:
  explicit Whitener(const Eigen::MatrixXd& covariance);
  Eigen::VectorXd whiten(const Eigen::VectorXd& residual) const;
  Eigen::MatrixXd whiten(const Eigen::MatrixXd& columns) const;
  Eigen::Index size() const { return factor_.rows(); }

 private:
  Eigen::MatrixXd factor_;  // lower-triangular L
};

// Upper tail of the chi^2 distribution with `dof` degrees of freedom, P(X > x).
double chi2_survival(double x, double dof);
// t with P(|T| > t) = alpha for Student's t with `dof` degrees of freedom (an interval whose
// scale is estimated from `dof` null samples).
double student_t_two_sided_quantile(double alpha, double dof);

// The statistics a misfit is judged by (B3). Lag-1 autocorrelations of each group's residuals,
// pooled over its sequences ordered by position within a step ("along position", e.g. along
// the height) and over its sequences ordered by step at equal position rank ("along steps"), as
// z-scores (N(0, 1) for independent residuals); the statistic is the group with the largest |z|,
// so that structure confined to one group is not diluted by the others.
struct MisfitStatistics {
  double chi2 = 0;
  double dof = 0;
  double chi2_per_dof = 0;
  double p_value = 1;  // of chi2 under chi^2_dof
  double z_along_position = 0;
  double z_along_steps = 0;
  std::string group_along_position, group_along_steps;  // where each was largest
  int groups = 0;
  double max_abs = 0;  // largest |r|
};
MisfitStatistics misfit_statistics(const Observables& layout, const Eigen::VectorXd& whitened,
                                   int fitted_parameters);

// Thresholds for "a discrepancy is present": the chi^2 test or an autocorrelation test fires.
// analytic_thresholds gives those for white residuals at a family-wise false-alarm rate
// (Bonferroni over the chi^2 test and two tests per group); calibrate_thresholds takes quantiles of the
// statistics on null data (the base model plus noise) instead, as the reference advises, because real
// residuals are not exactly white.
struct DetectionThresholds {
  double chi2_per_dof = 0;  // fires above
  double z_structure = 0;   // fires when |z| of either autocorrelation is above
};
DetectionThresholds analytic_thresholds(const Observables& layout, int fitted_parameters, double false_alarm);
DetectionThresholds calibrate_thresholds(const Observables& layout,
                                         std::span<const Eigen::VectorXd> null_whitened,
                                         int fitted_parameters, double false_alarm);
// From a handful of null datasets whose residuals are correlated (a model's spread over seeds,
// whitened by a diagonal covariance: one bed's offset shows in every step): chi^2 matched by its
// mean and variance over the nulls to a scaled chi^2, c chi^2_nu with nu <= dof (Satterthwaite:
// correlated residuals give a sum of unequal chi^2_1 terms), the autocorrelation z-scores of
// every group and null pooled into one RMS scale s; the thresholds are that scaled chi^2's and
// s x the normal quantile at the analytic per-test rate, never below the white-noise ones. The
// false-alarm rate holds for the fitted distribution; with few nulls its moments are uncertain,
// which the caller must state. Needs at least three nulls.
DetectionThresholds null_moment_thresholds(const Observables& layout, std::span<const Eigen::VectorXd> null_whitened,
                                           int fitted_parameters, double false_alarm);
bool is_discrepant(const MisfitStatistics& statistics, const DetectionThresholds& thresholds);

// Localisation (B4): the share of chi^2 carried by each cell of group x step x height third.
struct MisfitCell {
  std::string group;
  int step = 0;
  int region = 0;  // 0, 1, 2: lower, middle, upper third of the group's positions
  double chi2 = 0;
  int count = 0;
  double share = 0;  // chi2 / total chi2
};
std::vector<MisfitCell> localize(const Observables& layout, const Eigen::VectorXd& whitened);
// chi^2 per degree of freedom of one group (all groups when `group` is empty).
double group_chi2_per_dof(const Observables& layout, const Eigen::VectorXd& whitened, std::string_view group);

// Ranking (B5): candidate k's whitened sensitivity J_k = L^-1 df/d(alpha_k), with the directions
// the base parameters can already absorb projected out. Score statistic S_k = s_k^2 / I_k
// (s_k = J~_k . r, I_k = J~_k . J~_k) is chi^2_1 under "alpha_k = 0"; alpha_hat = s_k / I_k is
// the linearised estimate and delta_chi2 = S_k the misfit it removes.
// With correlated residuals the score's null mean is J~ . R J~ / I_k, not 1: `null_inflation`
// (at least 1; the caller's estimate from null data) divides S_k and widens alpha_sigma.
struct CandidateSignature {
  std::string name;
  Eigen::VectorXd whitened_sensitivity;  // per unit of the effect's parameter
  double null_inflation = 1;
};
struct CandidateScore {
  std::string name;
  double score = 0;  // S_k / null_inflation
  double p_value = 1;
  double alpha_hat = 0;    // linearised parameter estimate
  double alpha_sigma = 0;  // its standard error, 1 / sqrt(I_k)
  double explained = 0;    // S_k / (r~ . r~): share of the residual it can remove
  double delta_aic = 0;    // AIC(with) - AIC(base), linearised: 2 - S_k
};
struct Ranking {
  std::vector<CandidateScore> scores;  // best first
  Eigen::MatrixXd overlap;             // |cos| between projected signatures, in input order
  std::vector<std::pair<std::string, std::string>> ambiguous;  // pairs with overlap > threshold
};
Ranking rank_candidates(const Eigen::VectorXd& whitened_residual,
                        const Eigen::MatrixXd& whitened_base_jacobian,
                        std::span<const CandidateSignature> candidates, double ambiguity_overlap = 0.9);

// The decision (B5): the best candidate is added when the data are discrepant, its score is
// significant at the false-alarm rate shared over the library (Bonferroni), and the residual
// refitted linearly with it (base directions plus the candidate) is no longer discrepant.
// A discrepancy no candidate removes is "unexplained": never forced onto a library effect.
// Candidates whose signatures overlap the winner's beyond the ambiguity threshold are named.
enum class Verdict { consistent, add_effect, unexplained };
struct Decision {
  Verdict verdict = Verdict::consistent;
  std::string effect;                       // the candidate to add (add_effect), else the best one tried
  std::vector<std::string> ambiguous_with;  // candidates the data cannot tell from it
  MisfitStatistics before, after;           // after: with the candidate refitted linearly
};
Decision decide(const Observables& layout, const Eigen::VectorXd& whitened_residual,
                const Eigen::MatrixXd& whitened_base_jacobian, std::span<const CandidateSignature> candidates,
                const Ranking& ranking, const DetectionThresholds& thresholds, double false_alarm);
std::string_view to_string(Verdict verdict);

// chi^2 per observable of the observables `selected` picks (held-out data, one group), with the
// covariance restricted to them: the marginal of a Gaussian is its sub-block.
double subset_chi2_per_observable(const Eigen::VectorXd& data, const Eigen::VectorXd& model,
                                  const Eigen::MatrixXd& covariance, const std::vector<bool>& selected);

// Information criteria with the fixed covariance (-2 ln L = chi^2 up to a model-independent
// constant): AIC = chi^2 + 2 p, BIC = chi^2 + p ln n.
double aic(double chi2, int parameters);
double bic(double chi2, int parameters, std::size_t observations);

// Weighted least squares with bounds by Levenberg-Marquardt on a model the caller evaluates
// (a simulation per call, so the Jacobian is by forward differences with the caller's steps,
// which must be much larger than the simulation's noise). Interval: +-1.96 standard errors from
// (J^T Sigma^-1 J)^-1 at the optimum, clipped to the bounds.
struct ModelFitOptions {
  Eigen::VectorXd lower, upper;     // bounds of each parameter
  Eigen::VectorXd difference_step;  // forward-difference step of each parameter
  int max_iterations = 20;
  double relative_tolerance = 1e-6;  // stop when chi^2 improves by less than this, relatively
  int max_attempts = 10;             // damped trials per iteration (each one a model evaluation)
  // Stop when the undamped Gauss-Newton step of every parameter is below this many of its
  // standard errors: further steps are below what the data resolve (0: never).
  double step_tolerance = 0;
};
struct ModelFit {
  Eigen::VectorXd parameters;
  Eigen::VectorXd sigma;                        // standard errors
  Eigen::VectorXd interval_low, interval_high;  // 95 %
  Eigen::MatrixXd covariance;
  double chi2 = 0;
  int evaluations = 0;
  bool converged = false;
};
ModelFit fit_model(const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& model,
                   const Eigen::VectorXd& data, const Whitener& whitener, const Eigen::VectorXd& start,
                   const ModelFitOptions& options);

}  // namespace vmst::analysis
