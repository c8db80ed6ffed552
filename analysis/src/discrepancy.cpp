#include "vmst/analysis/discrepancy.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <numeric>
#include <stdexcept>
#include <tuple>

namespace vmst::analysis {

void Observables::add(std::string_view group, int step, double position, double value) {
  keys.push_back({std::string(group), step, position});
  values.push_back(value);
}

Eigen::VectorXd Observables::vector() const {
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

Eigen::MatrixXd ensemble_covariance(const Eigen::MatrixXd& runs, double shrinkage) {
  if (runs.rows() < 2) throw std::invalid_argument("ensemble_covariance: needs at least two runs");
  if (shrinkage < 0 || shrinkage > 1)
    throw std::invalid_argument("ensemble_covariance: shrinkage outside [0, 1]");
  const Eigen::MatrixXd centred = runs.rowwise() - runs.colwise().mean();
  const Eigen::MatrixXd sample = centred.transpose() * centred / static_cast<double>(runs.rows() - 1);
  Eigen::MatrixXd shrunk = (1 - shrinkage) * sample;
  shrunk.diagonal() = sample.diagonal();
  return shrunk;
}

Whitener::Whitener(const Eigen::MatrixXd& covariance) {
  if (covariance.rows() != covariance.cols())
    throw std::invalid_argument("Whitener: covariance is not square");
  if (!covariance.isApprox(covariance.transpose()))
    throw std::invalid_argument("Whitener: covariance is not symmetric");
  Eigen::LLT<Eigen::MatrixXd> llt(covariance);
  if (llt.info() != Eigen::Success)
    throw std::invalid_argument("Whitener: covariance is not positive definite");
  factor_ = llt.matrixL();
}

Eigen::VectorXd Whitener::whiten(const Eigen::VectorXd& residual) const {
  return factor_.triangularView<Eigen::Lower>().solve(residual);
}

Eigen::MatrixXd Whitener::whiten(const Eigen::MatrixXd& columns) const {
  return factor_.triangularView<Eigen::Lower>().solve(columns);
}

// Regularized upper incomplete gamma Q(a, x): the series for x < a + 1, Lentz's continued
// fraction beyond, both to double precision.
namespace {

double upper_regularized_gamma(double a, double x) {
  if (x <= 0) return 1.0;
  const double log_prefactor = a * std::log(x) - x - std::lgamma(a);
  if (x < a + 1) {
    double term = 1.0 / a, sum = term;
    for (int n = 1; n < 10000 && std::abs(term) > 1e-17 * std::abs(sum); ++n) {
      term *= x / (a + n);
      sum += term;
    }
    return 1.0 - sum * std::exp(log_prefactor);
  }
  constexpr double kTiny = 1e-300;
  double b = x + 1 - a, c = 1 / kTiny, d = 1 / b, h = d;
  for (int n = 1; n < 10000; ++n) {
    const double an = -n * (n - a);
    b += 2;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1) < 1e-16) break;
  }
  return std::exp(log_prefactor) * h;
}

// Smallest x with f(x) <= target for a decreasing f, by bisection.
template <class F>
double invert_decreasing(F f, double target, double hi) {
  double lo = 0;
  while (f(hi) > target) hi *= 2;
  for (int i = 0; i < 200 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) > target ? lo : hi) = mid;
  }
  return hi;
}

double normal_two_sided_quantile(double alpha) {
  return invert_decreasing([](double z) { return std::erfc(z / std::numbers::sqrt2); }, alpha, 10.0);
}

// One group's index sequences: by step, each sorted by position (the autocorrelation along
// position runs over these), and by position rank across the steps (along steps).
struct GroupSequences {
  std::vector<std::vector<Eigen::Index>> along_position;
  std::vector<std::vector<Eigen::Index>> along_steps;
};

std::map<std::string, GroupSequences> sequences_of(const Observables& layout) {
  std::map<std::pair<std::string, int>, std::vector<Eigen::Index>> runs;  // step order kept by the map
  for (std::size_t i = 0; i < layout.keys.size(); ++i)
    runs[{layout.keys[i].group, layout.keys[i].step}].push_back(static_cast<Eigen::Index>(i));
  std::map<std::string, GroupSequences> groups;
  std::map<std::pair<std::string, std::size_t>, std::vector<Eigen::Index>> by_rank;
  for (auto& [key, run] : runs) {
    std::stable_sort(run.begin(), run.end(), [&](Eigen::Index a, Eigen::Index b) {
      return layout.keys[static_cast<std::size_t>(a)].position <
             layout.keys[static_cast<std::size_t>(b)].position;
    });
    for (std::size_t rank = 0; rank < run.size(); ++rank) by_rank[{key.first, rank}].push_back(run[rank]);
    groups[key.first].along_position.push_back(run);
  }
  for (auto& [key, run] : by_rank) groups[key.first].along_steps.push_back(std::move(run));
  return groups;
}

// Lag-1 correlation of neighbours (about zero, the residuals' expected mean) times the root of
// the number of pairs: N(0, 1) for independent residuals of any common scale.
double lag1_z(const std::vector<std::vector<Eigen::Index>>& sequences, const Eigen::VectorXd& r) {
  double products = 0, first = 0, second = 0;
  std::size_t pairs = 0;
  for (const auto& sequence : sequences)
    for (std::size_t i = 1; i < sequence.size(); ++i) {
      const double a = r[sequence[i - 1]], b = r[sequence[i]];
      products += a * b;
      first += a * a;
      second += b * b;
      ++pairs;
    }
  return first > 0 && second > 0
             ? products / std::sqrt(first * second) * std::sqrt(static_cast<double>(pairs))
             : 0.0;
}

}  // namespace

double chi2_survival(double x, double dof) {
  if (dof <= 0) throw std::invalid_argument("chi2_survival: degrees of freedom must be positive");
  return upper_regularized_gamma(0.5 * dof, 0.5 * x);
}

double student_t_two_sided_quantile(double alpha, double dof) {
  if (!(dof > 0)) throw std::invalid_argument("student_t_two_sided_quantile: degrees of freedom must be positive");
  if (!(alpha > 0 && alpha < 1)) throw std::invalid_argument("student_t_two_sided_quantile: alpha outside (0, 1)");
  // P(|T| > t) = I_{dof / (dof + t^2)}(dof / 2, 1 / 2); here by Simpson's rule on the density in
  // u = atan(t / sqrt(dof)), where it is cos(u)^(dof - 1), smooth and on a finite range.
  const auto tail = [&](double t) {
    const double top = std::atan(t / std::sqrt(dof)), half = 0.5 * std::numbers::pi;
    const auto mass = [&](double a, double b) {
      constexpr int kPanels = 2000;
      const double h = (b - a) / kPanels;
      double sum = std::pow(std::cos(a), dof - 1) + std::pow(std::cos(b), dof - 1);
      for (int i = 1; i < kPanels; ++i) sum += (i % 2 ? 4 : 2) * std::pow(std::cos(a + i * h), dof - 1);
      return sum * h / 3;
    };
    return mass(top, half) / mass(0, half);
  };
  return invert_decreasing(tail, alpha, 10.0);
}

MisfitStatistics misfit_statistics(const Observables& layout, const Eigen::VectorXd& whitened,
                                   int fitted_parameters) {
  if (static_cast<std::size_t>(whitened.size()) != layout.size())
    throw std::invalid_argument("misfit_statistics: residual and layout differ in length");
  MisfitStatistics s;
  s.chi2 = whitened.squaredNorm();
  s.dof = std::max(1.0, static_cast<double>(whitened.size() - fitted_parameters));
  s.chi2_per_dof = s.chi2 / s.dof;
  s.p_value = chi2_survival(s.chi2, s.dof);
  for (const auto& [group, sequences] : sequences_of(layout)) {
    ++s.groups;
    const double along_position = lag1_z(sequences.along_position, whitened);
    const double along_steps = lag1_z(sequences.along_steps, whitened);
    if (std::abs(along_position) > std::abs(s.z_along_position)) {
      s.z_along_position = along_position;
      s.group_along_position = group;
    }
    if (std::abs(along_steps) > std::abs(s.z_along_steps)) {
      s.z_along_steps = along_steps;
      s.group_along_steps = group;
    }
  }
  s.max_abs = whitened.size() ? whitened.cwiseAbs().maxCoeff() : 0.0;
  return s;
}

DetectionThresholds analytic_thresholds(const Observables& layout, int fitted_parameters,
                                        double false_alarm) {
  const double dof = std::max(1.0, static_cast<double>(layout.size()) - fitted_parameters);
  const double per_test = false_alarm / (1 + 2 * static_cast<double>(sequences_of(layout).size()));
  DetectionThresholds t;
  t.chi2_per_dof = invert_decreasing([&](double x) { return chi2_survival(x, dof); }, per_test, dof) / dof;
  t.z_structure = normal_two_sided_quantile(per_test);
  return t;
}

DetectionThresholds calibrate_thresholds(const Observables& layout,
                                         std::span<const Eigen::VectorXd> null_whitened,
                                         int fitted_parameters, double false_alarm) {
  if (null_whitened.size() < 10)
    throw std::invalid_argument("calibrate_thresholds: needs at least ten null datasets");
  std::vector<double> chi2, structure;
  for (const Eigen::VectorXd& r : null_whitened) {
    const MisfitStatistics s = misfit_statistics(layout, r, fitted_parameters);
    chi2.push_back(s.chi2_per_dof);
    structure.push_back(std::max(std::abs(s.z_along_position), std::abs(s.z_along_steps)));
  }
  // Each test at false_alarm / 2 of the null: the two families together stay at false_alarm.
  const auto upper_quantile = [&](std::vector<double>& v) {
    std::sort(v.begin(), v.end());
    const double q = 1 - false_alarm / 2;
    const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(std::ceil(q * v.size())) - 1);
    return v[i];
  };
  return {upper_quantile(chi2), upper_quantile(structure)};
}

DetectionThresholds null_moment_thresholds(const Observables& layout, std::span<const Eigen::VectorXd> null_whitened,
                                           int fitted_parameters, double false_alarm) {
  const std::size_t k = null_whitened.size();
  if (k < 3) throw std::invalid_argument("null_moment_thresholds: needs at least three null datasets");
  const double dof = std::max(1.0, static_cast<double>(layout.size()) - fitted_parameters);
  const auto groups = sequences_of(layout);
  const double per_test = false_alarm / (1 + 2 * static_cast<double>(groups.size()));
  double mean = 0, z_square = 0;
  int z_count = 0;
  std::vector<double> chi2;
  for (const Eigen::VectorXd& r : null_whitened) {
    if (static_cast<std::size_t>(r.size()) != layout.size())
      throw std::invalid_argument("null_moment_thresholds: residual and layout differ in length");
    chi2.push_back(r.squaredNorm());
    mean += chi2.back() / static_cast<double>(k);
    for (const auto& [group, sequences] : groups)
      for (const double z : {lag1_z(sequences.along_position, r), lag1_z(sequences.along_steps, r)})
        z_square += z * z, ++z_count;
  }
  double variance = 0;
  for (const double x : chi2) variance += (x - mean) * (x - mean) / static_cast<double>(k - 1);
  // No more degrees of freedom than observables: the variance is at least a scaled chi^2_dof's.
  variance = std::max(variance, 2 * mean * mean / dof);
  const double scale = variance / (2 * mean), nu = 2 * mean * mean / variance;
  const DetectionThresholds white = analytic_thresholds(layout, fitted_parameters, false_alarm);
  DetectionThresholds t;
  t.chi2_per_dof = std::max(
      white.chi2_per_dof, scale * invert_decreasing([&](double x) { return chi2_survival(x, nu); }, per_test, nu) / dof);
  t.z_structure = white.z_structure * std::max(1.0, std::sqrt(z_square / std::max(1, z_count)));
  return t;
}

bool is_discrepant(const MisfitStatistics& s, const DetectionThresholds& t) {
  return s.chi2_per_dof > t.chi2_per_dof || std::abs(s.z_along_position) > t.z_structure ||
         std::abs(s.z_along_steps) > t.z_structure;
}

std::vector<MisfitCell> localize(const Observables& layout, const Eigen::VectorXd& whitened) {
  std::map<std::string, std::pair<double, double>> extent;
  for (const ObservableKey& k : layout.keys) {
    auto [it, is_new] = extent.try_emplace(k.group, k.position, k.position);
    if (!is_new) {
      it->second.first = std::min(it->second.first, k.position);
      it->second.second = std::max(it->second.second, k.position);
    }
  }
  std::map<std::tuple<std::string, int, int>, MisfitCell> cells;
  for (std::size_t i = 0; i < layout.keys.size(); ++i) {
    const ObservableKey& k = layout.keys[i];
    const auto [lo, hi] = extent[k.group];
    const int region = hi > lo ? std::clamp(static_cast<int>(3 * (k.position - lo) / (hi - lo)), 0, 2) : 0;
    MisfitCell& cell = cells[{k.group, k.step, region}];
    cell.group = k.group;
    cell.step = k.step;
    cell.region = region;
    cell.chi2 += whitened[static_cast<Eigen::Index>(i)] * whitened[static_cast<Eigen::Index>(i)];
    ++cell.count;
  }
  const double total = whitened.squaredNorm();
  std::vector<MisfitCell> out;
  for (auto& [key, cell] : cells) {
    cell.share = total > 0 ? cell.chi2 / total : 0.0;
    out.push_back(cell);
  }
  std::sort(out.begin(), out.end(), [](const MisfitCell& a, const MisfitCell& b) { return a.chi2 > b.chi2; });
  return out;
}

double group_chi2_per_dof(const Observables& layout, const Eigen::VectorXd& whitened,
                          std::string_view group) {
  double chi2 = 0;
  int count = 0;
  for (std::size_t i = 0; i < layout.keys.size(); ++i)
    if (group.empty() || layout.keys[i].group == group) {
      chi2 += whitened[static_cast<Eigen::Index>(i)] * whitened[static_cast<Eigen::Index>(i)];
      ++count;
    }
  return count ? chi2 / count : 0.0;
}

Ranking rank_candidates(const Eigen::VectorXd& residual, const Eigen::MatrixXd& base_jacobian,
                        std::span<const CandidateSignature> candidates, double ambiguity_overlap) {
  const Eigen::Index n = residual.size();
  if (base_jacobian.cols() > 0 && base_jacobian.rows() != n)
    throw std::invalid_argument("rank_candidates: base Jacobian and residual differ in length");
  // Orthonormal basis of what the base parameters can absorb.
  Eigen::MatrixXd basis(n, 0);
  if (base_jacobian.cols() > 0) {
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(base_jacobian);
    basis = qr.householderQ() * Eigen::MatrixXd::Identity(n, base_jacobian.cols());
  }
  const auto project_out = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
    return basis.cols() ? Eigen::VectorXd(v - basis * (basis.transpose() * v)) : v;
  };
  const Eigen::VectorXd r = project_out(residual);
  const double residual_chi2 = r.squaredNorm();

  Ranking ranking;
  std::vector<Eigen::VectorXd> projected;
  for (const CandidateSignature& c : candidates) {
    if (c.whitened_sensitivity.size() != n)
      throw std::invalid_argument("rank_candidates: signature of '" + c.name + "' differs in length");
    projected.push_back(project_out(c.whitened_sensitivity));
    // A signature the base parameters absorb entirely leaves only rounding behind.
    if (projected.back().squaredNorm() <= 1e-20 * c.whitened_sensitivity.squaredNorm())
      projected.back().setZero();
    const double information = projected.back().squaredNorm();
    CandidateScore s;
    s.name = c.name;
    if (!(c.null_inflation >= 1))
      throw std::invalid_argument("rank_candidates: null inflation of '" + c.name + "' below 1");
    if (information > 0) {
      const double score = projected.back().dot(r);
      s.score = score * score / information / c.null_inflation;
      s.alpha_hat = score / information;
      s.alpha_sigma = std::sqrt(c.null_inflation / information);
    } else {
      s.alpha_sigma = std::numeric_limits<double>::infinity();
    }
    s.p_value = chi2_survival(s.score, 1);
    s.explained = residual_chi2 > 0 ? s.score / residual_chi2 : 0.0;
    s.delta_aic = 2 - s.score;
    ranking.scores.push_back(s);
  }
  const auto k = static_cast<Eigen::Index>(candidates.size());
  ranking.overlap = Eigen::MatrixXd::Identity(k, k);
  for (Eigen::Index i = 0; i < k; ++i)
    for (Eigen::Index j = i + 1; j < k; ++j) {
      const double norms = projected[i].norm() * projected[j].norm();
      const double c = norms > 0 ? std::abs(projected[i].dot(projected[j])) / norms : 0.0;
      ranking.overlap(i, j) = ranking.overlap(j, i) = c;
      if (c > ambiguity_overlap) ranking.ambiguous.emplace_back(candidates[i].name, candidates[j].name);
    }
  std::stable_sort(ranking.scores.begin(), ranking.scores.end(),
                   [](const CandidateScore& a, const CandidateScore& b) { return a.score > b.score; });
  return ranking;
}

Decision decide(const Observables& layout, const Eigen::VectorXd& residual,
                const Eigen::MatrixXd& base_jacobian, std::span<const CandidateSignature> candidates,
                const Ranking& ranking, const DetectionThresholds& thresholds, double false_alarm) {
  const auto p = static_cast<int>(base_jacobian.cols());
  Decision d;
  d.before = misfit_statistics(layout, residual, p);
  d.after = d.before;
  if (!is_discrepant(d.before, thresholds)) return d;
  d.verdict = Verdict::unexplained;
  if (ranking.scores.empty()) return d;
  const CandidateScore& best = ranking.scores.front();
  d.effect = best.name;
  const auto it = std::find_if(candidates.begin(), candidates.end(),
                               [&](const CandidateSignature& c) { return c.name == best.name; });
  if (it == candidates.end()) throw std::invalid_argument("decide: ranking names an unknown candidate");
  // Linear refit of the base directions together with the candidate.
  Eigen::MatrixXd design(residual.size(), p + 1);
  design << base_jacobian, it->whitened_sensitivity;
  const Eigen::VectorXd step = design.colPivHouseholderQr().solve(residual);
  const Eigen::VectorXd after = residual - design * step;
  d.after = misfit_statistics(layout, after, p + 1);
  const double per_candidate = false_alarm / static_cast<double>(candidates.size());
  if (best.p_value < per_candidate && !is_discrepant(d.after, thresholds)) d.verdict = Verdict::add_effect;
  for (const auto& [a, b] : ranking.ambiguous) {
    if (a == best.name) d.ambiguous_with.push_back(b);
    if (b == best.name) d.ambiguous_with.push_back(a);
  }
  return d;
}

std::string_view to_string(Verdict verdict) {
  switch (verdict) {
    case Verdict::consistent:
      return "consistent";
    case Verdict::add_effect:
      return "add_effect";
    case Verdict::unexplained:
      return "unexplained";
  }
  return "unknown";
}

double subset_chi2_per_observable(const Eigen::VectorXd& data, const Eigen::VectorXd& model,
                                  const Eigen::MatrixXd& covariance, const std::vector<bool>& selected) {
  if (data.size() != model.size() || covariance.rows() != data.size() ||
      selected.size() != static_cast<std::size_t>(data.size()))
    throw std::invalid_argument("subset_chi2_per_observable: sizes differ");
  std::vector<Eigen::Index> index;
  for (std::size_t i = 0; i < selected.size(); ++i)
    if (selected[i]) index.push_back(static_cast<Eigen::Index>(i));
  if (index.empty()) throw std::invalid_argument("subset_chi2_per_observable: nothing selected");
  const auto m = static_cast<Eigen::Index>(index.size());
  Eigen::VectorXd r(m);
  Eigen::MatrixXd block(m, m);
  for (Eigen::Index a = 0; a < m; ++a) {
    r[a] = data[index[std::size_t(a)]] - model[index[std::size_t(a)]];
    for (Eigen::Index b = 0; b < m; ++b)
      block(a, b) = covariance(index[std::size_t(a)], index[std::size_t(b)]);
  }
  return Whitener(block).whiten(r).squaredNorm() / static_cast<double>(m);
}

double aic(double chi2, int parameters) {
  return chi2 + 2.0 * parameters;
}

double bic(double chi2, int parameters, std::size_t observations) {
  return chi2 + parameters * std::log(static_cast<double>(observations));
}

ModelFit fit_model(const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& model,
                   const Eigen::VectorXd& data, const Whitener& whitener, const Eigen::VectorXd& start,
                   const ModelFitOptions& options) {
  const Eigen::Index p = start.size();
  if (options.lower.size() != p || options.upper.size() != p || options.difference_step.size() != p)
    throw std::invalid_argument("fit_model: bounds and steps must have one entry per parameter");
  if (data.size() != whitener.size())
    throw std::invalid_argument("fit_model: data and covariance differ in size");
  ModelFit fit;
  const auto clamp = [&](Eigen::VectorXd x) {
    return Eigen::VectorXd(x.cwiseMax(options.lower).cwiseMin(options.upper));
  };
  const auto evaluate = [&](const Eigen::VectorXd& x) {
    ++fit.evaluations;
    const Eigen::VectorXd f = model(x);
    if (f.size() != data.size())
      throw std::invalid_argument("fit_model: model returned the wrong number of values");
    return f;
  };
  // Whitened Jacobian by forward differences, stepping inwards at an upper bound.
  const auto jacobian = [&](const Eigen::VectorXd& x, const Eigen::VectorXd& fx) {
    Eigen::MatrixXd j(data.size(), p);
    for (Eigen::Index k = 0; k < p; ++k) {
      Eigen::VectorXd shifted = x;
      double h = options.difference_step[k];
      if (shifted[k] + h > options.upper[k]) h = -h;
      shifted[k] += h;
      j.col(k) = whitener.whiten(Eigen::VectorXd((evaluate(shifted) - fx) / h));
    }
    return j;
  };

  Eigen::VectorXd x = clamp(start);
  Eigen::VectorXd fx = evaluate(x);
  Eigen::VectorXd r = whitener.whiten(Eigen::VectorXd(data - fx));
  double chi2 = r.squaredNorm();
  Eigen::MatrixXd j = jacobian(x, fx);
  double lambda = 1e-3;
  for (int iteration = 0; iteration < options.max_iterations && !fit.converged; ++iteration) {
    const Eigen::MatrixXd normal = j.transpose() * j;
    const Eigen::VectorXd gradient = j.transpose() * r;
    if (options.step_tolerance > 0) {
      const Eigen::LDLT<Eigen::MatrixXd> ldlt(normal);
      const Eigen::VectorXd sigma =
          ldlt.solve(Eigen::MatrixXd::Identity(p, p)).diagonal().cwiseMax(0.0).cwiseSqrt();
      if ((ldlt.solve(gradient).cwiseAbs().array() < options.step_tolerance * sigma.array()).all()) {
        fit.converged = true;
        break;
      }
    }
    bool improved = false;
    for (int attempt = 0; attempt < options.max_attempts && !improved; ++attempt) {
      Eigen::MatrixXd damped = normal;
      damped.diagonal() += lambda * normal.diagonal().cwiseMax(1e-12);
      const Eigen::VectorXd trial = clamp(x + damped.ldlt().solve(gradient));
      if ((trial - x).norm() == 0) break;  // pinned at a bound
      const Eigen::VectorXd f_trial = evaluate(trial);
      const Eigen::VectorXd r_trial = whitener.whiten(Eigen::VectorXd(data - f_trial));
      const double chi2_trial = r_trial.squaredNorm();
      if (chi2_trial < chi2) {
        fit.converged = chi2 - chi2_trial < options.relative_tolerance * chi2;
        x = trial;
        fx = f_trial;
        r = r_trial;
        chi2 = chi2_trial;
        lambda = std::max(lambda / 3, 1e-9);
        improved = true;
      } else {
        lambda *= 4;
      }
    }
    if (!improved) {
      fit.converged = true;  // no downhill step left at this linearisation
      break;
    }
    j = jacobian(x, fx);
  }
  fit.parameters = x;
  fit.chi2 = chi2;
  fit.covariance = (j.transpose() * j).ldlt().solve(Eigen::MatrixXd::Identity(p, p));
  fit.sigma = fit.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
  fit.interval_low = (x - 1.96 * fit.sigma).cwiseMax(options.lower);
  fit.interval_high = (x + 1.96 * fit.sigma).cwiseMin(options.upper);
  return fit;
}

}  // namespace vmst::analysis
