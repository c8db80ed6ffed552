// The statistics of the discrepancy workflow on synthetic models whose truth is known: the
// chi^2 tail against tabulated quantiles, whitening, the false-alarm rate on null data, structured
// residuals found and localised, a hidden effect ranked first with its value recovered, the
// base directions projected out, ambiguous pairs flagged, and the bounded least-squares fit
// with intervals that cover the truth at their stated rate.
#include "vmst/analysis/discrepancy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace vmst::analysis {
namespace {

// Three groups x six steps x twenty positions: the shape of the workflow's observables.
Observables layout_of(int groups = 3, int steps = 6, int positions = 20) {
  Observables o;
  for (int g = 0; g < groups; ++g)
    for (int s = 0; s < steps; ++s)
      for (int p = 0; p < positions; ++p)
        o.add("group" + std::to_string(g), s, p / double(positions - 1), 0.0);
  return o;
}

Eigen::VectorXd white(Eigen::Index n, std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  Eigen::VectorXd v(n);
  for (Eigen::Index i = 0; i < n; ++i) v[i] = normal(rng);
  return v;
}

TEST(Discrepancy, Chi2TailMatchesTabulatedQuantiles) {
  EXPECT_NEAR(chi2_survival(3.841458820694124, 1), 0.05, 1e-12);
  EXPECT_NEAR(chi2_survival(18.307038053275146, 10), 0.05, 1e-12);
  EXPECT_NEAR(chi2_survival(124.34211340400407, 100), 0.05, 1e-12);
  EXPECT_NEAR(chi2_survival(2.0, 2), std::exp(-1.0), 1e-14);  // chi^2_2 is exponential
  EXPECT_NEAR(chi2_survival(0.0, 5), 1.0, 0.0);
  EXPECT_THROW(chi2_survival(1.0, 0), std::invalid_argument);
}

TEST(Discrepancy, StudentTQuantilesMatchTables) {
  EXPECT_NEAR(student_t_two_sided_quantile(0.05, 1), 12.706204736174707, 1e-6);
  EXPECT_NEAR(student_t_two_sided_quantile(0.05, 4), 2.7764451051977987, 1e-6);
  EXPECT_NEAR(student_t_two_sided_quantile(0.01, 10), 3.169272667175838, 1e-6);
  EXPECT_NEAR(student_t_two_sided_quantile(0.05, 1000), 1.9623390808264078, 1e-6);
  EXPECT_THROW(student_t_two_sided_quantile(0.05, 0), std::invalid_argument);
}

TEST(Discrepancy, WhitenedCorrelatedNoiseHasUnitCovariance) {
  Eigen::Matrix3d sigma;
  sigma << 4.0, 1.2, 0.3, 1.2, 1.0, -0.2, 0.3, -0.2, 0.5;
  const Eigen::Matrix3d l = sigma.llt().matrixL();
  const Whitener whitener(sigma);
  std::mt19937_64 rng(1);
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  const int draws = 40000;
  for (int i = 0; i < draws; ++i) {
    const Eigen::Vector3d w = whitener.whiten(Eigen::VectorXd(l * white(3, rng)));
    covariance += w * w.transpose() / draws;
  }
  EXPECT_LT((covariance - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 0.03);
  Eigen::Matrix2d indefinite;
  indefinite << 1, 2, 2, 1;
  EXPECT_THROW(Whitener{indefinite}, std::invalid_argument);
}

TEST(Discrepancy, ShrunkEnsembleCovarianceKeepsVariancesAndIsUsableWithFewSeeds) {
  std::mt19937_64 rng(2);
  Eigen::MatrixXd runs(4, 12);  // four seeds, twelve observables: the sample covariance is singular
  for (int i = 0; i < 4; ++i) runs.row(i) = white(12, rng).transpose() * 0.1;
  const Eigen::MatrixXd sigma = ensemble_covariance(runs, 0.3);
  const Eigen::MatrixXd centred = runs.rowwise() - runs.colwise().mean();
  const Eigen::MatrixXd sample = centred.transpose() * centred / 3.0;
  EXPECT_NEAR((sigma.diagonal() - sample.diagonal()).cwiseAbs().maxCoeff(), 0.0, 1e-15);
  EXPECT_NEAR(sigma(0, 5), 0.7 * sample(0, 5), 1e-15);
  EXPECT_NO_THROW(Whitener{sigma});
  EXPECT_THROW(Whitener{sample}, std::invalid_argument);
}

TEST(Discrepancy, AnalyticThresholdsHoldTheFalseAlarmRateOnNullData) {
  const Observables layout = layout_of();
  const DetectionThresholds t = analytic_thresholds(layout, 2, 0.05);
  std::mt19937_64 rng(3);
  int alarms = 0;
  const int replicates = 600;
  for (int i = 0; i < replicates; ++i)
    alarms += is_discrepant(misfit_statistics(layout, white(360, rng), 0), t);
  // Bonferroni over three nearly independent tests: at most 5 %, and not far below it.
  const double rate = double(alarms) / replicates;
  EXPECT_LE(rate, 0.05 + 3 * std::sqrt(0.05 * 0.95 / replicates));
  EXPECT_GE(rate, 0.02);
}

TEST(Discrepancy, CalibratedThresholdsComeFromTheNullQuantiles) {
  const Observables layout = layout_of();
  std::mt19937_64 rng(4);
  std::vector<Eigen::VectorXd> nulls;
  for (int i = 0; i < 400; ++i) nulls.push_back(white(360, rng));
  const DetectionThresholds analytic = analytic_thresholds(layout, 0, 0.02);
  const DetectionThresholds calibrated = calibrate_thresholds(layout, nulls, 0, 0.02);
  EXPECT_NEAR(calibrated.chi2_per_dof, analytic.chi2_per_dof, 0.05);
  EXPECT_NEAR(calibrated.z_structure, analytic.z_structure, 0.6);
  EXPECT_THROW(calibrate_thresholds(layout, std::span(nulls).first(5), 0, 0.02), std::invalid_argument);
}

// Null residuals with a common offset per group (one bed's offset in every step and position,
// correlation 0.1 between any two of a group's residuals): the white-noise thresholds raise far
// more false alarms than their rate; thresholds matched to the moments of five nulls of the same
// kind hold it within the spread five nulls leave, and on white nulls they are the white ones.
TEST(Discrepancy, NullMomentThresholdsHoldTheFalseAlarmRateOnCorrelatedResiduals) {
  const Observables layout = layout_of();
  std::mt19937_64 rng(11);
  const double rho = 0.1, alpha = 0.05;
  const auto correlated = [&] {
    Eigen::VectorXd r = std::sqrt(1 - rho) * white(360, rng);
    const Eigen::VectorXd offset = std::sqrt(rho) * white(3, rng);
    for (std::size_t i = 0; i < layout.size(); ++i) r[Eigen::Index(i)] += offset[layout.keys[i].group.back() - '0'];
    return r;
  };
  const DetectionThresholds white_thresholds = analytic_thresholds(layout, 0, alpha);
  int white_alarms = 0, calibrated_alarms = 0;
  const int replicates = 400;
  for (int i = 0; i < replicates; ++i) {
    std::vector<Eigen::VectorXd> nulls;
    for (int k = 0; k < 5; ++k) nulls.push_back(correlated());
    const DetectionThresholds t = null_moment_thresholds(layout, nulls, 0, alpha);
    EXPECT_GE(t.chi2_per_dof, white_thresholds.chi2_per_dof);
    const MisfitStatistics s = misfit_statistics(layout, correlated(), 0);
    white_alarms += is_discrepant(s, white_thresholds);
    calibrated_alarms += is_discrepant(s, t);
  }
  EXPECT_GT(white_alarms, 8 * alpha * replicates) << calibrated_alarms;
  // Five nulls estimate a variance to +-63 %: the predictive rate exceeds the nominal one, but
  // by a factor, not by the white thresholds' order of magnitude.
  EXPECT_LT(calibrated_alarms, 2.5 * alpha * replicates) << white_alarms;

  std::vector<Eigen::VectorXd> whites;
  for (int k = 0; k < 5; ++k) whites.push_back(white(360, rng));
  const DetectionThresholds t = null_moment_thresholds(layout, whites, 0, alpha);
  EXPECT_NEAR(t.chi2_per_dof, white_thresholds.chi2_per_dof, 0.05);
  EXPECT_NEAR(t.z_structure, white_thresholds.z_structure, 0.6);
  EXPECT_THROW(null_moment_thresholds(layout, std::span(whites).first(2), 0, alpha), std::invalid_argument);
}

// A smooth bump along the height in steps 3-5 of one group: the structure test fires for that
// group, and the misfit is localised where it was put.
TEST(Discrepancy, StructuredResidualIsDetectedAndLocalised) {
  const Observables layout = layout_of();
  const DetectionThresholds t = analytic_thresholds(layout, 0, 0.01);
  std::mt19937_64 rng(5);
  Eigen::VectorXd r = white(360, rng);
  const MisfitStatistics null_statistics = misfit_statistics(layout, r, 0);
  for (std::size_t i = 0; i < layout.size(); ++i) {
    const ObservableKey& k = layout.keys[i];
    if (k.group == "group1" && k.step >= 3 && k.position > 0.5)
      r[Eigen::Index(i)] += 3.0 * std::sin(std::numbers::pi * (k.position - 0.5) / 0.5);
  }
  const MisfitStatistics s = misfit_statistics(layout, r, 0);
  EXPECT_FALSE(is_discrepant(null_statistics, t));
  EXPECT_GT(s.z_along_position, t.z_structure);
  EXPECT_EQ(s.group_along_position, "group1");
  EXPECT_EQ(s.groups, 3);
  EXPECT_TRUE(is_discrepant(s, t));
  const std::vector<MisfitCell> cells = localize(layout, r);
  ASSERT_FALSE(cells.empty());
  for (int top = 0; top < 3; ++top) {
    EXPECT_EQ(cells[top].group, "group1");
    EXPECT_GE(cells[top].step, 3);
    EXPECT_EQ(cells[top].region, 2);
  }
  double share = 0;
  for (const MisfitCell& c : cells) share += c.share;
  EXPECT_NEAR(share, 1.0, 1e-12);
  EXPECT_GT(group_chi2_per_dof(layout, r, "group1"), group_chi2_per_dof(layout, r, "group0"));
}

// The linear world of the score test: data = base(theta) + alpha * J_hidden + noise, the base
// fitted by least squares, candidates ranked on the base residual.
struct LinearWorld {
  Eigen::MatrixXd base;                     // n x 2 base Jacobian (offset and slope)
  std::vector<CandidateSignature> library;  // four smooth, distinct shapes
  explicit LinearWorld(Eigen::Index n) : base(n, 2) {
    const char* names[] = {"drag", "tilt", "wall_friction", "caking"};
    for (int k = 0; k < 4; ++k) library.push_back({names[k], Eigen::VectorXd(n)});
    for (Eigen::Index i = 0; i < n; ++i) {
      const double x = double(i) / double(n - 1);
      base(i, 0) = 1;
      base(i, 1) = x;
      library[0].whitened_sensitivity[i] = std::exp(-x / 0.1);
      library[1].whitened_sensitivity[i] = std::cos(6 * std::numbers::pi * x);
      library[2].whitened_sensitivity[i] = x * x;
      library[3].whitened_sensitivity[i] = std::exp(-(x - 0.5) * (x - 0.5) / 0.005);
    }
  }
  Eigen::VectorXd base_residual(const Eigen::VectorXd& data) const {
    const Eigen::VectorXd theta = base.colPivHouseholderQr().solve(data);
    return data - base * theta;
  }
};

TEST(Discrepancy, HiddenEffectRanksFirstWithItsValueRecovered) {
  const Eigen::Index n = 200;
  const LinearWorld world(n);
  std::mt19937_64 rng(6);
  for (int hidden = 0; hidden < 4; ++hidden) {
    SCOPED_TRACE(world.library[std::size_t(hidden)].name);
    // Ten standard errors of the effect's own (base-projected) estimate: clearly there, not huge.
    const std::span<const CandidateSignature> one(&world.library[std::size_t(hidden)], 1);
    const double sigma = rank_candidates(one[0].whitened_sensitivity, world.base, one).scores[0].alpha_sigma;
    const double alpha = 10 * sigma;
    const Eigen::VectorXd data = world.base * Eigen::Vector2d(3.0, -1.0) +
                                 alpha * world.library[std::size_t(hidden)].whitened_sensitivity +
                                 white(n, rng);
    const Ranking ranking = rank_candidates(world.base_residual(data), world.base, world.library);
    const CandidateScore& best = ranking.scores.front();
    EXPECT_EQ(best.name, world.library[std::size_t(hidden)].name);
    EXPECT_LT(best.p_value, 1e-3);
    EXPECT_NEAR(best.alpha_hat, alpha, 3.5 * best.alpha_sigma);
    EXPECT_LT(best.delta_aic, ranking.scores[1].delta_aic - 2);
  }
}

TEST(Discrepancy, WhatTheBaseParametersAbsorbScoresNothing) {
  const Eigen::Index n = 100;
  const LinearWorld world(n);
  std::mt19937_64 rng(7);
  // A candidate that is a base direction in disguise, and data with a big slope.
  const std::vector<CandidateSignature> candidates = {{"disguised_slope", 2.0 * world.base.col(1)},
                                                      world.library[0]};
  const Eigen::VectorXd data = world.base * Eigen::Vector2d(0.0, 50.0) + white(n, rng);
  const Ranking ranking = rank_candidates(world.base_residual(data), world.base, candidates);
  for (const CandidateScore& s : ranking.scores) {
    if (s.name == "disguised_slope") {
      EXPECT_LT(s.score, 1e-12);
    }
  }
  // Without the base projection the disguised slope would look strongly significant.
  const Ranking naive = rank_candidates(data, Eigen::MatrixXd(n, 0), candidates);
  EXPECT_EQ(naive.scores.front().name, "disguised_slope");
  EXPECT_GT(naive.scores.front().score, 100.0);
}

TEST(Discrepancy, NearlyCollinearSignaturesAreFlaggedAmbiguous) {
  const Eigen::Index n = 150;
  LinearWorld world(n);
  Eigen::VectorXd twin = world.library[0].whitened_sensitivity;
  for (Eigen::Index i = 0; i < n; ++i) twin[i] += 0.05 * std::sin(double(i));
  world.library.push_back({"drag_twin", twin});
  std::mt19937_64 rng(8);
  const Ranking ranking = rank_candidates(world.base_residual(white(n, rng)), world.base, world.library);
  ASSERT_EQ(ranking.ambiguous.size(), 1u);
  EXPECT_EQ(ranking.ambiguous[0], std::make_pair(std::string("drag"), std::string("drag_twin")));
  EXPECT_GT(ranking.overlap(0, 4), 0.9);
  EXPECT_LT(ranking.overlap(1, 3), 0.5);
}

// The decision on three kinds of data: a library effect hidden (added, by name), nothing hidden
// (consistent), and an effect outside the library, a drift that grows along the steps (left
// unexplained rather than pinned on the candidate that correlates best with it).
TEST(Discrepancy, DecisionAddsLibraryEffectsAndLeavesTheRestUnexplained) {
  const Observables layout = layout_of(2, 5, 20);
  const auto n = static_cast<Eigen::Index>(layout.size());
  Eigen::MatrixXd base(n, 1);
  base.setOnes();
  std::vector<CandidateSignature> library = {{"bottom_layer", Eigen::VectorXd(n)},
                                             {"top_bump", Eigen::VectorXd(n)}};
  Eigen::VectorXd drift(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const ObservableKey& k = layout.keys[std::size_t(i)];
    library[0].whitened_sensitivity[i] = std::exp(-k.position / 0.15);
    library[1].whitened_sensitivity[i] = std::exp(-(k.position - 0.8) * (k.position - 0.8) / 0.01);
    drift[i] = k.group == "group1" ? 1.5 * (k.step - 2) * std::cos(3 * k.position) : 0.0;
  }
  const DetectionThresholds t = analytic_thresholds(layout, 1, 0.01);
  const auto base_residual = [&](const Eigen::VectorXd& data) -> Eigen::VectorXd {
    return data - base * base.colPivHouseholderQr().solve(data);
  };
  std::mt19937_64 rng(10);
  int added = 0, consistent = 0, unexplained = 0;
  for (int rep = 0; rep < 20; ++rep) {
    const Eigen::VectorXd noise = white(n, rng) + Eigen::VectorXd::Constant(n, 2.0);  // offset 2: the base
    const auto run = [&](const Eigen::VectorXd& data) {
      const Eigen::VectorXd r = base_residual(data);
      return decide(layout, r, base, library, rank_candidates(r, base, library), t, 0.01);
    };
    const Decision hidden = run(3.0 * library[0].whitened_sensitivity + noise);
    added += hidden.verdict == Verdict::add_effect && hidden.effect == "bottom_layer";
    consistent += run(noise).verdict == Verdict::consistent;
    const Decision outside = run(drift + noise);
    unexplained += outside.verdict == Verdict::unexplained;
    EXPECT_NE(outside.verdict, Verdict::consistent);  // it is detected, just not attributed
  }
  EXPECT_GE(added, 19);
  EXPECT_GE(consistent, 19);
  EXPECT_GE(unexplained, 19);
}

TEST(Discrepancy, SubsetMisfitUsesTheMarginalCovariance) {
  Eigen::Matrix3d sigma;
  sigma << 1.0, 0.5, 0.0, 0.5, 2.0, 0.3, 0.0, 0.3, 4.0;
  const Eigen::Vector3d data(1.0, 2.0, 3.0), model(0.0, 0.0, 1.0);
  // Observables 0 and 2: their block is diagonal, so the misfit is (1/1 + 4/4) / 2.
  EXPECT_NEAR(subset_chi2_per_observable(data, model, sigma, {true, false, true}), 1.0, 1e-12);
  const Eigen::Vector3d r = data - model;
  EXPECT_NEAR(subset_chi2_per_observable(data, model, sigma, {true, true, true}),
              r.dot(sigma.ldlt().solve(r)) / 3, 1e-12);
  EXPECT_THROW(subset_chi2_per_observable(data, model, sigma, {false, false, false}), std::invalid_argument);
}

TEST(Discrepancy, InformationCriteriaPenaliseParametersAsDefined) {
  EXPECT_DOUBLE_EQ(aic(100.0, 3), 106.0);
  EXPECT_DOUBLE_EQ(bic(100.0, 3, 1000), 100.0 + 3 * std::log(1000.0));
}

// y = a exp(-x / b) + c: the fit finds the truth from a poor start, its 95 % intervals cover
// the truth about 95 % of the time over noise realisations, and bounds hold.
TEST(Discrepancy, BoundedFitRecoversParametersWithHonestIntervals) {
  const int n = 40;
  const double noise = 0.02;
  const auto model = [&](const Eigen::VectorXd& p) {
    Eigen::VectorXd y(n);
    for (int i = 0; i < n; ++i) y[i] = p[0] * std::exp(-(i / 10.0) / p[1]) + p[2];
    return y;
  };
  const Eigen::Vector3d truth(1.0, 0.7, 0.2);
  const Whitener whitener(Eigen::MatrixXd::Identity(n, n) * noise * noise);
  ModelFitOptions options;
  options.lower = Eigen::Vector3d(0, 0.05, -1);
  options.upper = Eigen::Vector3d(5, 5, 1);
  options.difference_step = Eigen::Vector3d::Constant(1e-6);
  std::mt19937_64 rng(9);
  int covered = 0;
  const int replicates = 200;
  for (int rep = 0; rep < replicates; ++rep) {
    const Eigen::VectorXd data = model(truth) + noise * white(n, rng);
    const ModelFit fit = fit_model(model, data, whitener, Eigen::Vector3d(2.0, 2.0, 0.0), options);
    ASSERT_TRUE(fit.converged);
    EXPECT_NEAR(fit.parameters[1], truth[1], 6 * fit.sigma[1]);
    covered += fit.interval_low[1] <= truth[1] && truth[1] <= fit.interval_high[1];
  }
  EXPECT_GE(covered, int(0.90 * replicates));
  EXPECT_LE(covered, int(0.99 * replicates));

  // Stopping once the Gauss-Newton step is a tenth of a standard error: fewer evaluations (each a
  // simulation ensemble in the workflow), and an optimum no farther than about that step.
  {
    const Eigen::VectorXd data = model(truth) + noise * white(n, rng);
    const ModelFit full = fit_model(model, data, whitener, Eigen::Vector3d(2.0, 2.0, 0.0), options);
    ModelFitOptions early = options;
    early.step_tolerance = 0.1;
    const ModelFit stopped = fit_model(model, data, whitener, Eigen::Vector3d(2.0, 2.0, 0.0), early);
    EXPECT_TRUE(stopped.converged);
    EXPECT_LT(stopped.evaluations, full.evaluations);
    for (int k = 0; k < 3; ++k) EXPECT_LT(std::abs(stopped.parameters[k] - full.parameters[k]), 0.2 * full.sigma[k]) << k;
  }

  // A decay time the bounds exclude: the fit stops at the bound.
  options.upper[1] = 0.5;
  const ModelFit bounded = fit_model(model, model(truth), whitener, Eigen::Vector3d(2.0, 0.3, 0.0), options);
  EXPECT_DOUBLE_EQ(bounded.parameters[1], 0.5);
  EXPECT_LE(bounded.interval_high[1], 0.5);
}

}  // namespace
}  // namespace vmst::analysis
