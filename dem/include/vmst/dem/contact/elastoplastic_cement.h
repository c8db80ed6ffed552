// Model 3: elastoplastic contact with adhesion turning into cementation (KCl, chapter eqs. 6-7,
// after Luding 2008):
//
//   loading (xi >= xi_max):   F_n = k_1 xi,                 k_1 = sigma_pl L_pl, L_pl = c_pl r_eff
//   un-/reloading:            F_n = k_2 (xi - xi_pl) + gamma_n dxi/dt,
//                             k_2 = max(k_1, E_el L_el),    L_el = c_el sqrt(r_eff xi_max)
//   plastic overlap           xi_pl = xi_max (1 - k_1/k_2)  (the branches meet at xi_max)
//   tensile threshold         F_adh(t_k) = sigma_adh A_adh exp(-t_k/t_c) + sigma_cem A_cem (1 - exp(-t_k/t_c))
//                             A_adh = chi_adh r_eff^2 (1 + xi_max/r_eff), A_cem = chi_cem r_eff xi_max
//
// Proportionality constants (defaults, each a parameter):
// - c_pl = 2 pi: a fully plastic contact of two spheres flattened by xi has the truncation area
//   pi a^2 = 2 pi r_eff xi, so F = sigma_pl 2 pi r_eff xi.
// - c_el = 2: the Hertz unloading stiffness at xi_max is 2 E_el sqrt(r_eff xi_max).
// - chi_adh = pi (area pi r_eff^2 (1 + xi_max/r_eff)), chi_cem = 2 pi (the truncation area).
// - k_2 >= k_1 (the max above): at small xi_max the contact is elastic along k_1, xi_pl = 0.
// - damping (gamma_n = damping sqrt(k_2 m_eff)) acts on the un-/reloading branch only, where
//   the chapter puts it ("viscoelastic, moderate damping"); plastic loading dissipates already.
// The contact persists to negative overlap until F_n < -F_adh (cohesion.h).
#pragma once

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "vmst/dem/contact/cohesion.h"
#include "vmst/dem/contact/contact.h"

namespace vmst::dem::contact {

// Defaults: KCl orders of magnitude (E_el 30 GPa, yield pressure 0.2 GPa, t_c = 15 min);
// sigma_adh chi_adh and sigma_cem chi_cem are calibration parameters in the chapter.
struct ElastoplasticCementParams {
  double e_el = 30e9;         // elastic modulus E_el [Pa]
  double c_el = 2;            // L_el = c_el sqrt(r_eff xi_max) [-]
  double sigma_pl = 0.2e9;    // plastic yield pressure [Pa]
  double c_pl = 2 * M_PI;     // L_pl = c_pl r_eff [-]
  double damping = 0.3;       // gamma_n / sqrt(k_2 m_eff) on the elastic branch [-]
  double sigma_adh = 1e5;     // adhesive tensile stress [Pa]
  double chi_adh = M_PI;      // A_adh = chi_adh r_eff^2 (1 + xi_max/r_eff) [-]
  double sigma_cem = 1e7;     // cement tensile stress [Pa]
  double chi_cem = 2 * M_PI;  // A_cem = chi_cem r_eff xi_max [-]
  double t_c = 900;           // caking time [s]; 0: instant, infinity: never

  std::vector<std::string> validate() const;
};

// Mixing rule: E_el and sigma_pl harmonic means (softer material governs), sigma_adh and
// sigma_cem geometric means, the dimensionless constants, damping and t_c arithmetic means.
ElastoplasticCementParams mix(const ElastoplasticCementParams& a, const ElastoplasticCementParams& b);

// Derived constants of one material pair.
class ElastoplasticCement {
 public:
  using Params = ElastoplasticCementParams;

  ElastoplasticCement() = default;
  // The packing scales are not used: eqs. 6-7 scale with r_eff and xi_max only.
  ElastoplasticCement(const ElastoplasticCementParams& p, const PackingScales&)
      : k1_per_r_(p.sigma_pl * p.c_pl), k2_factor_(p.e_el * p.c_el), damping_(p.damping),
        adh_(p.sigma_adh * p.chi_adh), cem_(p.sigma_cem * p.chi_cem), decay_(p.t_c) {}

  [[gnu::always_inline]] NormalForce normal_force(const PairKinematics& kin, double sqrt_m_eff, History& h) const {
    if (!h.is_touching) {
      if (kin.xi <= 0) return {0, 0, false};
      h = History{};
      h.is_touching = true;
    } else {
      h.age += kin.dt;
    }
    const double r = kin.r_eff;
    const double k1 = k1_per_r_ * r;
    double f_n;
    if (kin.xi >= h.xi_max) {
      // Plastic loading: the maximum overlap and with it the plastic overlap grow.
      h.xi_max = kin.xi;
      h.xi_plastic = h.xi_max * (1 - k1 / unloading_stiffness(k1, r, h.xi_max));
      f_n = k1 * kin.xi;
    } else {
      const double k2 = unloading_stiffness(k1, r, h.xi_max);
      f_n = k2 * (kin.xi - h.xi_plastic) + damping_ * std::sqrt(k2) * sqrt_m_eff * kin.xi_dot;
    }
    return cohesive_limit(f_n, adhesion(r, h.xi_max, h.age), kin.xi);
  }

  // Tensile threshold F_adh(t_k) of eq. 7 [N].
  double adhesion(double r_eff, double xi_max, double age) const {
    const double e = decay_(age);
    return adh_ * r_eff * (r_eff + xi_max) * e + cem_ * r_eff * xi_max * (1 - e);
  }

  // Older than t_c (for the caked fraction of the diagnostics).
  bool has_caked(const History& h) const { return h.is_touching && decay_.has_caked(h.age); }

  // k_2 for a given xi_max [N/m].
  double unloading_stiffness(double r_eff, double xi_max) const {
    return unloading_stiffness(k1_per_r_ * r_eff, r_eff, xi_max);
  }

  // dF_n/dxi at rest: k_1 on the loading branch, k_2 below xi_max [N/m].
  double normal_stiffness(const PairKinematics& kin, const History& h) const {
    const double k1 = k1_per_r_ * kin.r_eff;
    return kin.xi >= h.xi_max ? k1 : unloading_stiffness(k1, kin.r_eff, h.xi_max);
  }

  // Recoverable energy of the elastic branch, 1/2 k_2 (xi - xi_pl)^2 [J].
  double elastic_energy(const PairKinematics& kin, const History& h) const {
    if (!h.is_touching) return 0;
    const double x = kin.xi - h.xi_plastic;
    return 0.5 * unloading_stiffness(kin.r_eff, h.xi_max) * x * x;
  }

  // Duration of an undamped, non-adhesive head-on collision at impact speed v: a quarter period
  // on k_1 up to xi_max = v sqrt(m_eff/k_1), a quarter period back on k_2 [s].
  double collision_time(double r_eff, double m_eff, double v) const {
    const double k1 = k1_per_r_ * r_eff;
    const double k2 = unloading_stiffness(k1, r_eff, v * std::sqrt(m_eff / k1));
    return 0.5 * M_PI * (std::sqrt(m_eff / k1) + std::sqrt(m_eff / k2));
  }

 private:
  double unloading_stiffness(double k1, double r_eff, double xi_max) const {
    return std::max(k1, k2_factor_ * std::sqrt(r_eff * xi_max));
  }

  double k1_per_r_ = 0;   // sigma_pl c_pl [Pa]
  double k2_factor_ = 0;  // E_el c_el [Pa]
  double damping_ = 0;
  double adh_ = 0;        // sigma_adh chi_adh [Pa]
  double cem_ = 0;        // sigma_cem chi_cem [Pa]
  AgeDecay decay_;
};

}  // namespace vmst::dem::contact
