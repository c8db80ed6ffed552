// The contact laws' stiffness rule (material_laws.h): softened for the highest stress, stiffened
// only where the pour's hardest impact would overlap two beads too much, never beyond the
// material. Checked against the DEM's own collision (HertzAdhesive::max_overlap), not against the
// formula material_laws uses.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <variant>

#include "vmst/dem/contact/hertz_adhesive.h"
#include "vmst/instrument/join/material_laws.h"

namespace vmst::instrument::join {
namespace {

using GlassLaws = dem::contact::ContactLawParams<dem::contact::HertzAdhesiveParams>;

constexpr double kX50 = 30e-6;

MaterialLaws glass_laws(double impact_speed) {
  const Material glass;  // glass beads, the protocol's default material
  MaterialLawsInput input;
  input.x50 = kX50;
  input.highest_stress = 500;
  input.overlap_fraction = 5e-4;
  input.impact_speed = impact_speed;
  return material_laws(glass, nominal_sample_model(glass, kX50, 500), input);
}

// The deepest overlap, of the smaller diameter, of any pair of glass beads (x50 and q x50, q
// from 1 to 10) meeting head-on at `speed` under `laws`.
double deepest_overlap(const MaterialLaws& laws, double speed) {
  const auto& params = std::get<GlassLaws>(laws.params).materials.front().normal;
  const dem::contact::HertzAdhesive law(params, dem::contact::PackingScales{});
  const auto mass = [](double d) { return Material{}.density * M_PI / 6 * d * d * d; };
  double deepest = 0;
  for (double q = 1; q <= 10; q += 1e-3) {
    const double d_s = kX50, d_b = q * kX50;
    const double r_eff = 0.5 * d_s * d_b / (d_s + d_b), m_eff = mass(d_s) * mass(d_b) / (mass(d_s) + mass(d_b));
    deepest = std::max(deepest, law.max_overlap(r_eff, m_eff, speed) / d_s);
  }
  return deepest;
}

TEST(MaterialLaws, GlassIsStiffenedOnlyWhereThePoursImpactWouldOverlapTheBeadsTooMuch) {
  const MaterialLaws stress_only = glass_laws(0);
  // The stress's softening: overlap 5e-4 x50 under 500 Pa x50^2, far below glass's 14.8 GPa.
  EXPECT_LT(stress_only.e_el, 1e-2 * Material{}.youngs_modulus);
  // A nominal tiny pour (leaving the sieve at 1 m/s, falling twice its 0.25 mm at 3000 m/s^2:
  // 2.73 m/s) stays below 4 % with the stress's modulus, which is kept.
  EXPECT_LT(deepest_overlap(stress_only, 2.73), 0.035);
  EXPECT_DOUBLE_EQ(glass_laws(2.73).e_el, stress_only.e_el);
  // Four times the gravity (4.46 m/s): the stress's modulus would let the worst pair overlap the
  // DEM's fault of 5 % (where the 4 g pour did fault); stiffened to exactly 4 %, no stiffer.
  EXPECT_GT(deepest_overlap(stress_only, 4.46), 0.05);
  const MaterialLaws heavy = glass_laws(4.46);
  EXPECT_NEAR(deepest_overlap(heavy, 4.46), 0.04, 1e-6);
  EXPECT_NEAR(heavy.stiffness, 4.0 / 3.0 * heavy.e_el * 0.5 * kX50, 1e-12 * heavy.stiffness);
  // No impact makes a contact stiffer than glass.
  EXPECT_DOUBLE_EQ(glass_laws(1e4).e_el, Material{}.youngs_modulus);
}

}  // namespace
}  // namespace vmst::instrument::join
