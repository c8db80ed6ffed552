// The steps of issue 9 on top of the simulator: the base ensemble and its fixed covariance,
// detection with thresholds from the ensemble's own null residuals, localisation, the ranking
// of the library's candidates by their signatures (one probe run per candidate and seed), LM
// fits of the best few, AIC/BIC, and the misfit before and after on fitted and held-out data.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <stdexcept>

#include "vmst/instrument/diagnose.h"

namespace vmst::instrument::diagnose {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

struct Candidate {
  const EffectType* type = nullptr;
  double probe = 0;  // value of the first parameter the signature is taken at [SI]
};

// A difference step well above the ensemble mean's noise: a fifth of the probe when the runs
// restart from the base's beds, the probe's own step when each value pours beds of its own
// (preparation effects), whose paths part from the base's.
double difference_step(const Candidate& c) {
  const bool own_beds = c.type->stage == EffectStage::preparation;
  return (own_beds ? 1.0 : 0.2) * (c.probe - c.type->parameters[0].off);
}

// One effect with its first parameter at `value`, every other parameter off.
EffectSetting setting_of(const EffectType& type, double value) {
  EffectSetting s{std::string(type.name), {}};
  for (const EffectParameter& p : type.parameters) s.values.push_back(p.off);
  s.values[0] = value;
  return s;
}

// Rows: seeds; columns: observables.
MatrixXd ensemble(Simulator& simulator, const std::vector<EffectSetting>& effects, const DiagnoseOptions& o,
                  std::size_t expected) {
  MatrixXd runs(o.seeds, static_cast<Eigen::Index>(expected));
  for (int s = 0; s < o.seeds; ++s) {
    const analysis::Observables f = simulator.observables(effects, o.first_seed + static_cast<std::uint64_t>(s));
    if (f.size() != expected)
      throw std::runtime_error("diagnose: a model run gives " + std::to_string(f.size()) +
                               " observables, the measurement " + std::to_string(expected) +
                               " (not the measurement's protocol?)");
    runs.row(s) = f.vector().transpose();
  }
  return runs;
}

// Variances of the ensemble, estimated with more degrees of freedom than few seeds give: pooled
// over the steps at each position of a group (a grey-value ring, a density cell, an angle bin:
// the same noise at every step), then pulled towards the group's median by `pooling`. Floor:
// a thousandth of the group's typical value, squared: readings the seeds do not move at all (a
// sensor's commanded angle) still carry their sampling and resolution.
VectorXd pooled_variance(const MatrixXd& runs, const analysis::Observables& layout, double pooling) {
  const VectorXd mean = runs.colwise().mean();
  const VectorXd var = (runs.rowwise() - mean.transpose()).colwise().squaredNorm() / double(runs.rows() - 1);
  // Rank of each observable within its (group, step): its position.
  std::map<std::pair<std::string, int>, int> next;
  std::vector<std::pair<std::string, int>> slot(layout.size());
  for (std::size_t i = 0; i < layout.size(); ++i)
    slot[i] = {layout.keys[i].group, next[{layout.keys[i].group, layout.keys[i].step}]++};
  std::map<std::pair<std::string, int>, std::pair<double, int>> over_steps;
  std::map<std::string, std::pair<double, int>> square;
  for (std::size_t i = 0; i < layout.size(); ++i) {
    auto& [sum, count] = over_steps[slot[i]];
    sum += var(static_cast<Eigen::Index>(i)), ++count;
    auto& [sq, n] = square[layout.keys[i].group];
    sq += mean(static_cast<Eigen::Index>(i)) * mean(static_cast<Eigen::Index>(i)), ++n;
  }
  std::map<std::string, std::vector<double>> by_group;
  for (const auto& [key, sum_count] : over_steps) by_group[key.first].push_back(sum_count.first / sum_count.second);
  std::map<std::string, double> median;
  for (auto& [group, v] : by_group) {
    std::sort(v.begin(), v.end());
    median[group] = v[v.size() / 2];
  }
  VectorXd pooled(var.size());
  for (std::size_t i = 0; i < layout.size(); ++i) {
    const std::string& g = layout.keys[i].group;
    const auto& [sum, count] = over_steps[slot[i]];
    const double floor = 1e-6 * square[g].first / square[g].second;
    pooled(static_cast<Eigen::Index>(i)) =
        std::max((1 - pooling) * sum / count + pooling * median[g], std::max(floor, 1e-300));
  }
  return pooled;
}

analysis::Observables subset(const analysis::Observables& all, const std::vector<bool>& keep) {
  analysis::Observables out;
  for (std::size_t i = 0; i < all.size(); ++i)
    if (keep[i]) out.add(all.keys[i].group, all.keys[i].step, all.keys[i].position, all.values[i]);
  return out;
}

VectorXd select(const VectorXd& v, const std::vector<bool>& keep) {
  VectorXd out(std::count(keep.begin(), keep.end(), true));
  Eigen::Index k = 0;
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (keep[static_cast<std::size_t>(i)]) out(k++) = v(i);
  return out;
}

double chi2_per_observable(const VectorXd& data, const VectorXd& model, const VectorXd& sigma,
                           const std::vector<bool>& keep) {
  double sum = 0;
  int n = 0;
  for (Eigen::Index i = 0; i < data.size(); ++i)
    if (keep[static_cast<std::size_t>(i)]) sum += std::pow((data(i) - model(i)) / sigma(i), 2), ++n;
  return n ? sum / n : 0;
}

}  // namespace

std::vector<std::string> library_candidates() {
  // Sensor faults are not candidates: they are calibrated out, never a model's explanation.
  std::vector<std::string> names;
  for (const EffectType& type : effect_types())
    if (type.is_candidate) names.emplace_back(type.name);
  return names;
}

DiagnoseReport diagnose(Simulator& simulator, const analysis::Observables& measured, const DiagnoseOptions& o) {
  if (o.seeds < 3) throw std::invalid_argument("diagnose: needs at least three seeds");
  if (o.null_sessions < 3) throw std::invalid_argument("diagnose: needs at least three null sessions");
  if (o.null_first_seed < o.first_seed + static_cast<std::uint64_t>(o.seeds) &&
      o.first_seed < o.null_first_seed + static_cast<std::uint64_t>(o.null_sessions))
    throw std::invalid_argument("diagnose: the null sessions' seeds overlap the ensemble's");
  DiagnoseReport report;
  report.measured = measured;
  const std::size_t n = measured.size();
  const VectorXd y = measured.vector();

  // Held out: each group's last step (the last tomogram, the last move), never fitted.
  std::map<std::string, int> last_step;
  for (const auto& k : measured.keys) last_step[k.group] = std::max(last_step[k.group], k.step);
  report.held_out.resize(n);
  std::vector<bool> fitted(n);
  for (std::size_t i = 0; i < n; ++i) {
    report.held_out[i] = measured.keys[i].step == last_step[measured.keys[i].group] && last_step[measured.keys[i].group] > 0;
    fitted[i] = !report.held_out[i];
  }
  const analysis::Observables layout = subset(measured, fitted);

  // The base ensemble and the fixed covariance: the measurement is one more realisation, the
  // model the mean of N, so Sigma = (1 + 1/N) S (diagonal, pooled within groups).
  const MatrixXd base_runs = ensemble(simulator, {}, o, n);
  const VectorXd base = base_runs.colwise().mean();
  const VectorXd variance = pooled_variance(base_runs, measured, o.variance_pooling) * (1 + 1.0 / o.seeds);
  report.base = base;
  report.fitted = base;
  report.sigma = variance.cwiseSqrt();
  const VectorXd sigma_fit = select(report.sigma, fitted);
  const analysis::Whitener whitener(MatrixXd(select(variance, fitted).asDiagonal()));
  const auto whiten = [&](const VectorXd& residual_all) -> VectorXd {
    return select(residual_all, fitted).cwiseQuotient(sigma_fit);
  };

  // The null sessions: the base model at seeds of its own, against the ensemble as a
  // measurement is. Their residuals carry what a diagonal covariance of few seeds leaves out
  // (the bed-to-bed offsets every step shares), and calibrate the detection thresholds.
  DiagnoseOptions null_options = o;
  null_options.seeds = o.null_sessions;
  null_options.first_seed = o.null_first_seed;
  const MatrixXd null_runs = ensemble(simulator, {}, null_options, n);
  std::vector<VectorXd> null_residuals;
  for (int k = 0; k < o.null_sessions; ++k) {
    null_residuals.push_back(whiten(null_runs.row(k).transpose() - base));
    report.nulls.push_back(analysis::misfit_statistics(layout, null_residuals.back(), 0));
  }
  report.thresholds = analysis::null_moment_thresholds(layout, null_residuals, 0, o.false_alarm);

  // Detect and localise.
  const VectorXd residual = whiten(y - base);
  report.cells = analysis::localize(layout, residual);

  // Signatures: one probe per candidate and seed, against the base at the same seeds; each
  // with its score's inflation on the null residuals (J . r_null)^2 / (J . J), which is 1 for
  // white residuals.
  std::vector<Candidate> candidates;
  for (const std::string& name : o.candidates.empty() ? library_candidates() : o.candidates) {
    const EffectType* type = find_effect_type(name);
    if (type == nullptr) throw std::invalid_argument("diagnose: no effect named '" + name + "'");
    // A measured packing has absorbed whatever the preparation did: nothing to try there.
    if (type->stage == EffectStage::preparation && simulator.starts_from_measured_packing()) continue;
    const EffectParameter& first = type->parameters[0];
    const auto it = o.probe.find(name);
    const double probe = it != o.probe.end() ? it->second : first.off + o.probe_fraction * (first.max - first.off);
    candidates.push_back({type, probe});
  }
  std::vector<analysis::CandidateSignature> signatures;
  for (const Candidate& c : candidates) {
    const MatrixXd runs = ensemble(simulator, {setting_of(*c.type, c.probe)}, o, n);
    const VectorXd sensitivity = (runs - base_runs).colwise().mean().transpose() / (c.probe - c.type->parameters[0].off);
    analysis::CandidateSignature signature{std::string(c.type->name), select(sensitivity, fitted).cwiseQuotient(sigma_fit)};
    const double information = signature.whitened_sensitivity.squaredNorm();
    double inflation = 0;
    for (const VectorXd& r : null_residuals)
      inflation += information > 0 ? std::pow(signature.whitened_sensitivity.dot(r), 2) / information / o.null_sessions : 0;
    signature.null_inflation = std::max(1.0, inflation);
    signatures.push_back(std::move(signature));
  }
  const MatrixXd no_base(residual.size(), 0);
  report.ranking = analysis::rank_candidates(residual, no_base, signatures, o.ambiguity_overlap);
  report.decision =
      analysis::decide(layout, residual, no_base, signatures, report.ranking, report.thresholds, o.false_alarm);
  report.base_aic = analysis::aic(report.decision.before.chi2, 0);
  report.base_bic = analysis::bic(report.decision.before.chi2, 0, layout.size());

  // Discrepant: fit the best few (every one the calibrated score test finds significant, up to
  // fit_top) by LM, each evaluation the ensemble mean at that value, cached. The linear refit
  // of decide() only ranks; whether the winner explains the data is judged on its simulation.
  // While no fit closes the gap, the next significant candidate is fitted too: a probe's noise can
  // lift a wrong candidate's linear score above the right one's (an axis offset's did, over beam
  // hardening's, on the sanitizer build's beds), and a score is not a reason to stop looking.
  const auto closes_the_gap = [&](const FittedEffect& f) {
    return f.aic < report.base_aic && !is_discrepant(f.after, report.thresholds);
  };
  if (is_discrepant(report.decision.before, report.thresholds)) {
    report.decision.verdict = analysis::Verdict::unexplained;
    const double per_candidate = o.false_alarm / static_cast<double>(candidates.size());
    const double t_quantile = analysis::student_t_two_sided_quantile(0.05, o.null_sessions);
    // Beyond the best fit_top, a candidate the signatures cannot tell from one already fitted
    // (an ambiguous pair) is fitted too: then its simulation, not its linearised score, decides.
    const auto is_ambiguous_with_a_fit = [&](const std::string& name) {
      for (const auto& [a, b] : report.ranking.ambiguous)
        for (const FittedEffect& f : report.fits)
          if ((a == name && b == f.name) || (b == name && a == f.name)) return true;
      return false;
    };
    for (const analysis::CandidateScore& score : report.ranking.scores) {
      if (score.p_value >= per_candidate) break;
      const bool one_closes = std::any_of(report.fits.begin(), report.fits.end(), closes_the_gap);
      if (static_cast<int>(report.fits.size()) >= o.fit_top && one_closes && !is_ambiguous_with_a_fit(score.name)) break;
      const Candidate& c = *std::find_if(candidates.begin(), candidates.end(),
                                         [&](const Candidate& k) { return k.type->name == score.name; });
      const analysis::CandidateSignature& signature = *std::find_if(
          signatures.begin(), signatures.end(), [&](const analysis::CandidateSignature& k) { return k.name == score.name; });
      const EffectParameter& parameter = c.type->parameters[0];
      const auto model = [&](const VectorXd& alpha) -> VectorXd {
        return select(ensemble(simulator, {setting_of(*c.type, alpha(0))}, o, n).colwise().mean().transpose(), fitted);
      };
      analysis::ModelFitOptions fit_options;
      fit_options.lower = VectorXd::Constant(1, parameter.min);
      fit_options.upper = VectorXd::Constant(1, parameter.max);
      fit_options.difference_step = VectorXd::Constant(1, difference_step(c));
      fit_options.max_iterations = o.max_iterations;
      fit_options.relative_tolerance = 1e-3;
      // Every trial is an ensemble of runs: stop once a step is a tenth of a standard error, and
      // give a rejected step three shorter tries only.
      fit_options.step_tolerance = 0.1;
      fit_options.max_attempts = 3;
      const double start = std::clamp(parameter.off + score.alpha_hat, parameter.min, parameter.max);
      // A candidate whose model refuses a trial value (beam hardening below the spectrum model's
      // lowest tube voltage) is left unfitted, not the whole diagnosis aborted.
      analysis::ModelFit fit;
      try {
        fit = analysis::fit_model(model, select(y, fitted), whitener, VectorXd::Constant(1, start), fit_options);
      } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "diagnose: %s not fitted: %s\n", score.name.c_str(), e.what());
        continue;
      }
      FittedEffect f;
      f.name = score.name;
      f.parameter = std::string(parameter.name);
      f.value = fit.parameters(0);
      f.null_inflation = signature.null_inflation;
      f.sigma = fit.sigma(0) * std::sqrt(signature.null_inflation);
      f.interval_low = std::max(parameter.min, f.value - t_quantile * f.sigma);
      f.interval_high = std::min(parameter.max, f.value + t_quantile * f.sigma);
      f.chi2 = fit.chi2;
      f.aic = analysis::aic(fit.chi2, 1);
      f.bic = analysis::bic(fit.chi2, 1, layout.size());
      f.evaluations = fit.evaluations;
      f.converged = fit.converged;
      f.after = analysis::misfit_statistics(layout, whitener.whiten(VectorXd(select(y, fitted) - model(fit.parameters))), 1);
      report.fits.push_back(f);
    }
    // A fit that closes the gap ranks before one that does not, then by AIC: the search went on
    // to find the one that explains the data, and a lower AIC that leaves a discrepancy must
    // not hide it.
    std::sort(report.fits.begin(), report.fits.end(), [&](const FittedEffect& a, const FittedEffect& b) {
      const bool a_closes = closes_the_gap(a), b_closes = closes_the_gap(b);
      return a_closes != b_closes ? a_closes : a.aic < b.aic;
    });
    if (!report.fits.empty()) {
      const FittedEffect& winner = report.fits.front();
      report.decision.effect = winner.name;
      report.decision.after = winner.after;
      // Added when it lowers AIC and leaves no discrepancy behind: never forced onto a residual.
      if (closes_the_gap(winner)) {
        report.decision.verdict = analysis::Verdict::add_effect;
        report.fitted = ensemble(simulator, {setting_of(*find_effect_type(winner.name), winner.value)}, o, n)
                            .colwise()
                            .mean()
                            .transpose();
      }
    }
  }

  // Step 6: the added effect refitted together with the base parameters, from the winner's value
  // and the base's; each interval from the joint curvature, widened by that parameter's null
  // inflation (of its signature at the start, which the fit's first Jacobian evaluates anyway).
  if (report.decision.verdict == analysis::Verdict::add_effect && !o.base_parameters.empty()) {
    const FittedEffect& winner = report.fits.front();
    const Candidate& c = *std::find_if(candidates.begin(), candidates.end(),
                                       [&](const Candidate& k) { return k.type->name == winner.name; });
    std::vector<const EffectType*> types = {c.type};
    for (const std::string& name : o.base_parameters) {
      const EffectType* type = find_effect_type(name);
      if (type == nullptr) throw std::invalid_argument("diagnose: no base parameter named '" + name + "'");
      types.push_back(type);
    }
    const auto p = static_cast<Eigen::Index>(types.size());
    const auto effects_at = [&](const VectorXd& alpha) {
      std::vector<EffectSetting> effects;
      for (Eigen::Index k = 0; k < p; ++k) effects.push_back(setting_of(*types[static_cast<std::size_t>(k)], alpha(k)));
      return effects;
    };
    const auto mean_at = [&](const VectorXd& alpha) -> VectorXd {
      return ensemble(simulator, effects_at(alpha), o, n).colwise().mean().transpose();
    };
    analysis::ModelFitOptions fit_options;
    fit_options.lower.resize(p), fit_options.upper.resize(p), fit_options.difference_step.resize(p);
    VectorXd start(p);
    for (Eigen::Index k = 0; k < p; ++k) {
      const EffectParameter& q = types[static_cast<std::size_t>(k)]->parameters[0];
      fit_options.lower(k) = q.min, fit_options.upper(k) = q.max;
      fit_options.difference_step(k) = k == 0 ? difference_step(c) : o.base_step_fraction * (q.max - q.off);
      start(k) = k == 0 ? winner.value : q.off;
    }
    fit_options.max_iterations = o.max_iterations;
    fit_options.relative_tolerance = 1e-3;
    fit_options.step_tolerance = 0.1;
    fit_options.max_attempts = 3;
    const analysis::ModelFit fit = analysis::fit_model(
        [&](const VectorXd& alpha) -> VectorXd { return select(mean_at(alpha), fitted); }, select(y, fitted), whitener,
        start, fit_options);
    const double t_quantile = analysis::student_t_two_sided_quantile(0.05, o.null_sessions);
    const VectorXd at_start = whiten(mean_at(start));
    JointRefit refit;
    for (Eigen::Index k = 0; k < p; ++k) {
      const EffectParameter& q = types[static_cast<std::size_t>(k)]->parameters[0];
      FittedEffect f;
      f.name = std::string(types[static_cast<std::size_t>(k)]->name);
      f.parameter = std::string(q.name);
      f.value = fit.parameters(k);
      if (k == 0) {
        f.null_inflation = winner.null_inflation;
      } else {
        VectorXd step = start;
        step(k) += fit_options.difference_step(k);
        const VectorXd j = (whiten(mean_at(step)) - at_start) / fit_options.difference_step(k);
        double inflation = 0;
        for (const VectorXd& r : null_residuals)
          inflation += j.squaredNorm() > 0 ? std::pow(j.dot(r), 2) / j.squaredNorm() / o.null_sessions : 0;
        f.null_inflation = std::max(1.0, inflation);
      }
      f.sigma = fit.sigma(k) * std::sqrt(f.null_inflation);
      f.interval_low = std::max(q.min, f.value - t_quantile * f.sigma);
      f.interval_high = std::min(q.max, f.value + t_quantile * f.sigma);
      f.evaluations = fit.evaluations;
      f.converged = fit.converged;
      refit.parameters.push_back(f);
    }
    refit.chi2 = fit.chi2;
    refit.aic = analysis::aic(fit.chi2, static_cast<int>(p));
    refit.bic = analysis::bic(fit.chi2, static_cast<int>(p), layout.size());
    refit.evaluations = fit.evaluations;
    refit.converged = fit.converged;
    refit.fitted = mean_at(fit.parameters);
    refit.after = analysis::misfit_statistics(layout, whiten(y - refit.fitted), static_cast<int>(p));
    refit.held_out_after = chi2_per_observable(y, refit.fitted, report.sigma, report.held_out);
    report.refit = std::move(refit);
  }

  // Misfit per group on the fitted data, and on the held-out data, before and after.
  std::map<std::string, std::pair<std::vector<bool>, std::vector<bool>>> of_group;  // fitted, held out
  for (std::size_t i = 0; i < n; ++i) {
    auto& [mask, held] = of_group[measured.keys[i].group];
    if (mask.empty()) mask.assign(n, false), held.assign(n, false);
    mask[i] = fitted[i];
    held[i] = report.held_out[i];
  }
  for (const auto& [group, masks] : of_group) {
    const auto& [mask, held] = masks;
    const double after = chi2_per_observable(y, report.fitted, report.sigma, mask);
    report.groups.push_back({group, chi2_per_observable(y, base, report.sigma, mask), after,
                             report.refit ? chi2_per_observable(y, report.refit->fitted, report.sigma, mask) : after,
                             chi2_per_observable(y, base, report.sigma, held),
                             chi2_per_observable(y, report.fitted, report.sigma, held)});
  }
  report.held_out_before = chi2_per_observable(y, base, report.sigma, report.held_out);
  report.held_out_after = chi2_per_observable(y, report.fitted, report.sigma, report.held_out);
  report.simulations = simulator.runs();
  report.rescans = simulator.rescans();
  report.cache_hits = simulator.cache_hits();
  return report;
}

}  // namespace vmst::instrument::diagnose
