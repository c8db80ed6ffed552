#include "vmst/instrument/join/material_laws.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace vmst::instrument::join {
namespace {

// Hertz modulus giving an overlap of `fraction` x50 between two x50 beads carrying P x50^2:
// F = 4/3 E sqrt(r_eff) xi^(3/2) with r_eff = x50/4.
double soft_modulus(double stress, double x50, double fraction) {
  const double force = stress * x50 * x50, xi = fraction * x50;
  return force / (4.0 / 3.0 * std::sqrt(0.25 * x50) * std::pow(xi, 1.5));
}

// For one impact speed, a pair of unequal beads overlaps by more of the smaller one's diameter
// than a pair of equal beads: (xi/d_s)^(5/2) is 2q^3/(1+q^3) sqrt((1+q)/(2q)) times an equal
// pair's for d_b = q d_s, at most 1.5757 (q = 2.79), whatever the size distribution.
constexpr double kUnequalPairFactor = 1.5757;

// Reduced mass of two x50 beads [kg].
double x50_pair_mass(double density, double x50) { return 0.5 * density * M_PI / 6 * x50 * x50 * x50; }

// Hertz modulus at which no pair of beads meeting head-on at `speed` overlaps by more than
// `fraction` of the smaller diameter: for two x50 beads xi_max^(5/2) = 15/16 m_eff v^2 / (E
// sqrt(r_eff)), m_eff = m(x50)/2, r_eff = x50/4; the unequal pair's factor on top.
double impact_modulus(double speed, double density, double x50, double fraction) {
  const double m_eff = x50_pair_mass(density, x50), xi = fraction * x50;
  return kUnequalPairFactor * 15.0 / 16.0 * m_eff * speed * speed / (std::sqrt(0.25 * x50) * std::pow(xi, 2.5));
}

// The pour's hardest impacts may overlap glass beads by this much of a diameter: below the DEM's
// overlap fault (5 %) with room for beads meeting faster than the fall (one rebounding, one
// pressed by the column; the fault of a 4 g pour came at its estimate, 5.05 %). A nominal tiny
// pour (3.4 %) needs no stiffening, a quick one (4.1 %) 9 % in modulus.
constexpr double kGlassImpactOverlap = 0.04;
// KCl's linear plastic loading does not stiffen in a hard impact as Hertz's does: bounded for
// two x50 beads (its own rule, kept as it was).
constexpr double kKclImpactOverlap = 0.02;

}  // namespace

SampleModel nominal_sample_model(const Material& material, double x50, double lowest_stress) {
  SampleModel model;
  model.friction = model.wall_friction = material.friction;
  model.adhesion = material.cohesion_number * lowest_stress * x50 * x50;
  model.caking_time = material.caking_time;
  return model;
}

MaterialLaws material_laws(const Material& material, const SampleModel& model, const MaterialLawsInput& in) {
  MaterialLaws out;
  const double x50 = in.x50, stress = in.highest_stress;
  const double f_adh = model.adhesion;
  const double soft = soft_modulus(stress, x50, in.overlap_fraction);
  if (material.kind == MaterialKind::glass_beads) {
    // Softened for the stress, stiff enough for the pour's impacts, never stiffer than glass.
    out.e_el = std::min(material.youngs_modulus,
                        std::max(soft, impact_modulus(in.impact_speed, material.density, x50, kGlassImpactOverlap)));
    out.stiffness = 4.0 / 3.0 * out.e_el * 0.5 * x50;
    dem::contact::ContactLawParams<dem::contact::HertzAdhesiveParams> glass_laws;
    dem::contact::MaterialParams<dem::contact::HertzAdhesiveParams> glass;
    glass.normal.e_el = out.e_el;
    glass.normal.f_adh = f_adh;
    glass.friction = dem::contact::glass_bead_friction(out.e_el, x50, model.friction);
    glass.friction.mu_r = model.rolling_friction;
    glass.wall.mu = model.wall_friction;
    glass_laws.materials.push_back(glass);
    out.params = glass_laws;
    out.contact_law = "hertz_adhesive";
    return out;
  }
  // KCl, model 3 (chapter eqs. 6-7): plastic loading k_1 = sigma_pl 2 pi r_eff, softened as glass
  // is (at most the same overlap at the highest stress) but never stiffer than the measured
  // contact stiffness; elastic unloading 3x stiffer at that overlap; adhesion F_c at first contact
  // turning into cement 10 F_c on the caking time, compressed with the clock (DESIGN.md 3).
  const double r_eff = 0.25 * x50, xi = in.overlap_fraction * x50;
  const double m_eff = x50_pair_mass(material.density, x50);
  const double k1 = std::min(material.contact_stiffness,
                             std::max(stress * x50 * x50 / xi, m_eff * std::pow(in.impact_speed / (kKclImpactOverlap * x50), 2)));
  dem::contact::MaterialParams<dem::contact::ElastoplasticCementParams> kcl;
  kcl.normal.sigma_pl = k1 / (kcl.normal.c_pl * r_eff);
  kcl.normal.e_el = 3 * k1 / (kcl.normal.c_el * std::sqrt(r_eff * xi));
  kcl.normal.sigma_adh = f_adh / (kcl.normal.chi_adh * r_eff * r_eff);
  kcl.normal.sigma_cem = 10 * f_adh / (kcl.normal.chi_cem * r_eff * xi);
  kcl.normal.t_c = model.caking_time > 0 ? model.caking_time / in.time_compression
                                         : std::numeric_limits<double>::infinity();
  out.stiffness = k1;
  // Walls are Hertzian (model 1): the modulus glass would get, the same overlap at the highest
  // stress. Friction springs from the Hertz modulus of the same k_n = 4/3 E x50/2 as k_1.
  out.e_el = soft;
  kcl.wall.e_el = soft;
  kcl.friction = dem::contact::glass_bead_friction(k1 / (4.0 / 3.0 * 0.5 * x50), x50, model.friction);
  kcl.friction.mu_r = model.rolling_friction;
  kcl.wall.mu = model.wall_friction;
  dem::contact::ContactLawParams<dem::contact::ElastoplasticCementParams> kcl_laws;
  kcl_laws.materials.push_back(kcl);
  out.params = kcl_laws;
  out.contact_law = "elastoplastic_cement";
  out.caking_time = kcl.normal.t_c;
  return out;
}

}  // namespace vmst::instrument::join
