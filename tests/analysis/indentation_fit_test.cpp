// Indentation fits on curves from the virtual nanoindentation (dem/indentation.h): the input
// parameters come back within 2 % without noise, and with force noise the stated one-sigma
// errors cover the truth as often as they should.
#include "vmst/analysis/indentation_fit.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "vmst/dem/indentation.h"

namespace vmst::analysis {
namespace {

using dem::contact::ContactLawParams;
using dem::contact::ElastoplasticCement;
using dem::contact::ElastoplasticCementParams;
using dem::contact::HertzAdhesive;
using dem::contact::HertzAdhesiveParams;
using dem::contact::PairTable;

PairTable<HertzAdhesive> glass_table() {
  ContactLawParams<HertzAdhesiveParams> params;
  params.materials.resize(1);
  return std::get<PairTable<HertzAdhesive>>(dem::contact::make_contact_model(params));
}

PairTable<ElastoplasticCement> kcl_table() {
  ContactLawParams<ElastoplasticCementParams> params;
  params.materials.resize(1);
  params.materials[0].wall.e_el = 30e9;
  return std::get<PairTable<ElastoplasticCement>>(dem::contact::make_contact_model(params));
}

dem::IndentationParams kcl_protocol() {
  dem::IndentationParams p;
  p.indenter = dem::Indenter::kSphere;
  p.radius = 10e-6;
  p.indenter_radius = 10e-6;
  p.density = 1980;
  p.peak_depths = {50e-9, 100e-9, 200e-9, 400e-9};
  return p;
}

ElastoplasticGeometry kcl_geometry(const dem::IndentationParams& p) {
  ElastoplasticGeometry g;
  g.r_eff = p.r_eff();
  g.c_pl = ElastoplasticCementParams{}.c_pl;
  g.c_el = ElastoplasticCementParams{}.c_el;
  return g;
}

std::vector<double> with_noise(const std::vector<double>& force, double sigma, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, sigma);
  std::vector<double> out = force;
  for (double& f : out) f += noise(rng);
  return out;
}

double peak(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }

TEST(IndentationFit, HertzGivesEBackFromAFlatPunch) {
  const dem::IndentationParams p;
  const dem::IndentationCurve c = dem::indent(glass_table().wall(0), p);
  const HertzFit f = fit_hertz(c.displacement, c.force, p.r_eff());
  const double e = HertzAdhesiveParams{}.e_el;
  EXPECT_NEAR(f.e_el, e, 0.02 * e);
  EXPECT_NEAR(f.e_el, e, 1e-6 * e);  // what it really achieves: the damping force is all that differs
  EXPECT_NEAR(f.f_adh, 0, 1e-9 * peak(c.force));
  EXPECT_EQ(f.points, p.points_per_load);
}

TEST(IndentationFit, HertzGivesEAndAdhesionBackFromTwoBeads) {
  const auto table = glass_table();
  dem::IndentationParams p;
  p.indenter = dem::Indenter::kSphere;
  const dem::IndentationCurve c = dem::indent(table.pair(0, 0), p);
  const HertzFit f = fit_hertz(c.displacement, c.force, p.r_eff());
  const HertzAdhesiveParams glass;
  EXPECT_NEAR(f.e_el, glass.e_el, 0.02 * glass.e_el);
  // F_adh r_eff / <r_eff> with r_eff = <r_eff> = 7.5 um for two 15 um beads.
  EXPECT_NEAR(f.f_adh, glass.f_adh, 0.02 * glass.f_adh);
}

TEST(IndentationFit, HertzErrorsCoverTheTruthUnderNoise) {
  const dem::IndentationParams p;
  const dem::IndentationCurve c = dem::indent(glass_table().wall(0), p);
  const double e = HertzAdhesiveParams{}.e_el;
  const double sigma = 0.01 * peak(c.force);
  int within_1 = 0, within_3 = 0;
  constexpr int kRuns = 400;
  for (int run = 0; run < kRuns; ++run) {
    const HertzFit f = fit_hertz(c.displacement, with_noise(c.force, sigma, 1000 + run), p.r_eff());
    ASSERT_GT(f.e_el_error, 0);
    within_1 += std::abs(f.e_el - e) <= f.e_el_error;
    within_3 += std::abs(f.e_el - e) <= 3 * f.e_el_error;
  }
  // One sigma covers 68.3 % (binomial sd 2.3 % for 400 runs); three sigma 99.7 %.
  EXPECT_NEAR(within_1 / double(kRuns), 0.683, 0.07);
  EXPECT_GE(within_3, kRuns - 6);
}

TEST(IndentationFit, ElastoplasticGivesYieldStressAndModulusBack) {
  const dem::IndentationParams p = kcl_protocol();
  const dem::IndentationCurve c = dem::indent(kcl_table().pair(0, 0), p);
  const ElastoplasticFit f = fit_elastoplastic(c.displacement, c.force, kcl_geometry(p));
  const ElastoplasticCementParams kcl;
  EXPECT_NEAR(f.sigma_pl, kcl.sigma_pl, 0.02 * kcl.sigma_pl);
  EXPECT_NEAR(f.e_el, kcl.e_el, 0.02 * kcl.e_el);
  ASSERT_EQ(f.branches.size(), 4u);
  EXPECT_NEAR(f.stiffness_exponent, 0.5, 0.01);  // k_2 ~ sqrt(xi_max)
  for (const auto& b : f.branches) {
    const double k1 = kcl.sigma_pl * kcl.c_pl * p.r_eff();
    const double k2 = kcl.e_el * kcl.c_el * std::sqrt(p.r_eff() * b.xi_max);
    EXPECT_NEAR(b.xi_plastic, b.xi_max * (1 - k1 / k2), 0.02 * b.xi_max);
  }
}

TEST(IndentationFit, ElastoplasticErrorsCoverTheTruthUnderNoise) {
  const dem::IndentationParams p = kcl_protocol();
  const dem::IndentationCurve c = dem::indent(kcl_table().pair(0, 0), p);
  const ElastoplasticCementParams kcl;
  const double sigma = 0.01 * peak(c.force);
  int pl_1 = 0, pl_3 = 0, el_1 = 0, el_3 = 0;
  constexpr int kRuns = 400;
  for (int run = 0; run < kRuns; ++run) {
    const ElastoplasticFit f = fit_elastoplastic(c.displacement, with_noise(c.force, sigma, 7000 + run), kcl_geometry(p));
    pl_1 += std::abs(f.sigma_pl - kcl.sigma_pl) <= f.sigma_pl_error;
    pl_3 += std::abs(f.sigma_pl - kcl.sigma_pl) <= 3 * f.sigma_pl_error;
    el_1 += std::abs(f.e_el - kcl.e_el) <= f.e_el_error;
    el_3 += std::abs(f.e_el - kcl.e_el) <= 3 * f.e_el_error;
  }
  EXPECT_NEAR(pl_1 / double(kRuns), 0.683, 0.07);
  EXPECT_NEAR(el_1 / double(kRuns), 0.683, 0.07);
  EXPECT_GE(pl_3, kRuns - 6);
  EXPECT_GE(el_3, kRuns - 6);
}

TEST(IndentationFit, RejectsTooLittleData) {
  const std::vector<double> xi = {1e-9, 2e-9};
  const std::vector<double> f = {1e-6, 2e-6};
  EXPECT_THROW(fit_hertz(xi, f, 1e-5), std::invalid_argument);
  EXPECT_THROW(fit_hertz(xi, std::vector<double>{1.0}, 1e-5), std::invalid_argument);
  ElastoplasticGeometry g;
  g.r_eff = 1e-5;
  const std::vector<double> load_only = {1e-9, 2e-9, 3e-9, 4e-9};
  EXPECT_THROW(fit_elastoplastic(load_only, load_only, g), std::invalid_argument);
}

}  // namespace
}  // namespace vmst::analysis
