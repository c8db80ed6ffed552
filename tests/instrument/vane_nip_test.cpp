// The quick reference run's DEM fault at 7-12 deg: the capillary turns past the fixed lower
// piston and carries the bottom beads into the next lower vane, where a chain of beads spanning
// the gap from the vane's tip edge to the wall (a nip) was loaded by the turning wall until an
// overlap reached the DEM's limit (5 % of a diameter; chain forces 3x the whole piston load).
// Two things let it lock: a gap narrower than the largest beads (x90 rather than the x100 the DEM
// draws), and the softened contacts' rolling arm sqrt(2 r_eff xi), 6x that of glass under the
// same force, which kept the chain's beads from rolling out of it.
#include <gtest/gtest.h>

#include <cmath>

#include "vmst/dem/contact/registry.h"
#include "vmst/dem/walls.h"
#include "vmst/instrument/join/dem_cell.h"
#include "vmst/instrument/join/material_laws.h"
#include "vmst/instrument/plan_summary.h"

namespace vmst::instrument {
namespace {

const std::string kProtocols = std::string(VMST_SOURCE_DIR) + "/protocols/";

double stress_force(double stress, double d) { return stress * d * d; }

struct QuickCell {
  Protocol protocol;
  dem::TorsionCellGeometry geometry;
  double largest = 0;  // the largest diameter the DEM draws [m]
};

QuickCell quick_cell(const std::string& file) {
  QuickCell q;
  const ProtocolResult loaded = load_protocol(kProtocols + file);
  EXPECT_TRUE(loaded.is_valid());
  q.protocol = loaded.protocol;
  const Preset& quick = *find_preset("quick");
  const Timeline timeline = expand_for(q.protocol, quick);
  const PlanSummary plan = summarize(q.protocol, timeline, quick, time_compression_for(quick));
  q.geometry = join::cell_geometry(q.protocol, plan.scaled);
  q.largest = join::dem_sizes(q.protocol.sample.size).largest();
  return q;
}

TEST(VaneNip, TheGapPassesTheLargestBeadTheDemDraws) {
  for (const char* file : {"reference.yaml", "short.yaml"}) {
    const QuickCell q = quick_cell(file);
    EXPECT_GE(q.geometry.gap, q.largest) << file;
    // The vanes keep most of the radius (the band forms above them, not on the lower piston).
    EXPECT_GT(q.geometry.cylinder_radius - q.geometry.gap, 0.8 * q.geometry.cylinder_radius) << file;
  }
}

TEST(VaneNip, TheRollingArmIsTheContactRadiusOfTheRealGlass) {
  // A chain pinched between a vane tip and the capillary carries far more than the bed's
  // contact force; under the same force the softened contact must not roll harder than glass.
  const QuickCell q = quick_cell("reference.yaml");
  const Sample& sample = q.protocol.sample;
  const double x50 = sample.size.median();
  join::MaterialLawsInput input;
  input.x50 = x50;
  input.highest_stress = 500;
  const join::MaterialLaws laws = join::material_laws(
      sample.material, join::nominal_sample_model(sample.material, x50, q.protocol.limits.min_stress), input);
  const auto& glass = std::get<dem::contact::ContactLawParams<dem::contact::HertzAdhesiveParams>>(laws.params);
  const dem::contact::FrictionParams& f = glass.materials.at(0).friction;
  const double e_real = sample.material.youngs_modulus;
  ASSERT_LT(laws.e_el, 0.01 * e_real);  // the quick preset softens the beads
  const double r_eff = 0.25 * x50;
  for (const double force : {stress_force(500, x50), 1000 * stress_force(500, x50)}) {
    // Hertz: F = 4/3 E sqrt(r_eff) xi^(3/2).
    auto overlap = [&](double e) { return std::pow(3 * force / (4 * e * std::sqrt(r_eff)), 2.0 / 3.0); };
    const double arm_soft = (f.mu_r + f.mu_r_load * std::sqrt(2 * overlap(laws.e_el) / r_eff)) * r_eff;
    const double arm_real = std::sqrt(2 * r_eff * overlap(e_real));
    EXPECT_NEAR(arm_soft / arm_real, 1.0, 1e-12) << force;
  }
}

}  // namespace
}  // namespace vmst::instrument
