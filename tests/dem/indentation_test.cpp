// The virtual nanoindentation driver against the closed forms of the laws it drives.
#include "vmst/dem/indentation.h"

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

namespace vmst::dem {
namespace {

using contact::ContactLawParams;
using contact::ElastoplasticCement;
using contact::ElastoplasticCementParams;
using contact::HertzAdhesive;
using contact::HertzAdhesiveParams;
using contact::PairTable;

PairTable<HertzAdhesive> glass_table() {
  ContactLawParams<HertzAdhesiveParams> params;
  params.materials.resize(1);
  return std::get<PairTable<HertzAdhesive>>(contact::make_contact_model(params));
}

PairTable<ElastoplasticCement> kcl_table() {
  ContactLawParams<ElastoplasticCementParams> params;
  params.materials.resize(1);
  params.materials[0].wall.e_el = 30e9;
  return std::get<PairTable<ElastoplasticCement>>(contact::make_contact_model(params));
}

TEST(Indentation, ValidateNamesEveryBadField) {
  IndentationParams p;
  p.radius = 0;
  p.peak_depths = {2e-7, 1e-7};
  p.speed = -1;
  p.unload_end_fraction = 1;
  const auto problems = p.validate();
  // radius; both depths not below the (zero) radius; peak_depths[1] not increasing; speed; fraction
  EXPECT_EQ(problems.size(), 6u);
  EXPECT_THROW(indent(glass_table().wall(0), p), std::invalid_argument);
  EXPECT_TRUE(IndentationParams{}.validate().empty());
}

TEST(Indentation, FlatPunchOnGlassFollowsHertzAndRetracesOnUnloading) {
  const auto table = glass_table();
  IndentationParams p;  // flat punch, 100 nm into a 15 um radius bead
  const IndentationCurve c = indent(table.wall(0), p);
  ASSERT_EQ(c.displacement.size(), c.force.size());
  const double k = 4.0 / 3.0 * HertzAdhesiveParams{}.e_el * std::sqrt(p.radius);
  // Eq. 5 without adhesion; the damping force follows the prescribed rate (+v, 0, -v) and is
  // below 1e-6 of the elastic one beyond 1 nm at 10 nm/s.
  const double c_n = std::sqrt(4.0 / 3.0 * HertzAdhesiveParams{}.e_el * p.m_eff());
  int unloading = 0;
  for (std::size_t i = 0; i < c.force.size(); ++i) {
    const double xi = c.displacement[i];
    const double hertz = k * xi * std::sqrt(xi);
    const double rate = c.phase[i] == IndentationPhase::kLoad ? p.speed
                        : c.phase[i] == IndentationPhase::kHold ? 0 : -p.speed;
    EXPECT_NEAR(c.force[i], hertz + c_n * std::sqrt(xi) * rate, 1e-12 * hertz) << "sample " << i;
    if (xi > 1e-9) {
      EXPECT_NEAR(c.force[i], hertz, 1e-6 * hertz) << "sample " << i;
    }
    if (i > 0) {
      EXPECT_GT(c.time[i], c.time[i - 1]);
    }
    unloading += c.phase[i] == IndentationPhase::kUnload;
  }
  EXPECT_EQ(c.phase.front(), IndentationPhase::kLoad);
  EXPECT_GT(unloading, 100);
  // Unloading stops once the force is 10 % of the peak: xi = 0.1^(2/3) of the peak depth.
  EXPECT_LE(c.force.back(), 0.1 * k * std::pow(p.peak_depths[0], 1.5));
  EXPECT_NEAR(c.displacement.back(), std::pow(0.1, 2.0 / 3.0) * p.peak_depths[0], 2 * p.peak_depths[0] / p.points_per_load);
}

TEST(Indentation, SphereOnKclLoadsPlasticallyAndUnloadsAlongTheElasticBranch) {
  const auto table = kcl_table();
  const auto& pair = table.pair(0, 0);
  IndentationParams p;
  p.indenter = Indenter::kSphere;
  p.radius = 10e-6;
  p.indenter_radius = 10e-6;
  p.density = 1980;
  p.peak_depths = {50e-9, 100e-9, 200e-9};
  const IndentationCurve c = indent(pair, p);
  const double r_eff = 5e-6;
  ASSERT_DOUBLE_EQ(p.r_eff(), r_eff);
  const double k1 = ElastoplasticCementParams{}.sigma_pl * ElastoplasticCementParams{}.c_pl * r_eff;
  double running_max = 0;
  double xi_plastic = 0;
  int cycles = 0;
  for (std::size_t i = 0; i < c.force.size(); ++i) {
    const double xi = c.displacement[i];
    if (xi > running_max) {
      EXPECT_NEAR(c.force[i], k1 * xi, 1e-9 * k1 * xi) << "loading sample " << i;
      running_max = xi;
      const double k2 = pair.normal.unloading_stiffness(r_eff, running_max);
      xi_plastic = running_max * (1 - k1 / k2);
    } else if (xi < running_max) {
      const double k2 = pair.normal.unloading_stiffness(r_eff, running_max);
      const double damping = ElastoplasticCementParams{}.damping * std::sqrt(k2 * p.m_eff()) * p.speed;
      EXPECT_NEAR(std::abs(c.force[i] - k2 * (xi - xi_plastic)), damping, 1e-9 * k2 * running_max)
          << "elastic sample " << i;
    } else if (c.phase[i] == IndentationPhase::kHold) {  // at the running maximum
      EXPECT_NEAR(c.force[i], k1 * xi, 1e-9 * k1 * xi);  // no creep in the model
    }
    cycles += i > 0 && c.phase[i] == IndentationPhase::kHold && c.phase[i - 1] == IndentationPhase::kLoad;
  }
  EXPECT_EQ(cycles, 3);
  EXPECT_DOUBLE_EQ(running_max, 200e-9);
}

}  // namespace
}  // namespace vmst::dem
