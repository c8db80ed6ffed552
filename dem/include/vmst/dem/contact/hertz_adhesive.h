// Model 1: Hertz viscoelastic with constant adhesion (glass beads; chapter eq. 5 with the
// exponent corrected to 3/2, DESIGN.md sections 3 and 10):
//
//   F_n = ( 4/3 E_el sqrt(r_eff) xi^(3/2) + gamma_n sqrt(xi) dxi/dt - F_adh r_eff/<r_eff> ) theta(xi)
//   gamma_n = damping * sqrt(4/3 E_el m_eff)
//
// The adhesion acts only while the spheres overlap; at xi <= 0 the contact is open. The
// pull-off force is therefore F_adh r_eff/<r_eff> (reached as xi -> 0+). Particle-wall
// contacts use this law without adhesion (a wall is a particle of infinite radius and mass).
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "vmst/dem/contact/contact.h"

namespace vmst::dem::contact {

struct HertzAdhesiveParams {
  double e_el = 14.8e9;  // Hertz modulus E_el [Pa] (nanoindentation fit of the glass beads)
  double damping = 1;    // gamma_n / sqrt(4/3 E_el m_eff) [-]; 1 is the chapter's choice
  // Adhesion F_adh at r_eff = <r_eff> [N]. Default: cohesion number F_c/(sigma x50^2) = 0.2 at
  // sigma = 0.5 kPa, x50 = 30 um (DESIGN.md section 3).
  double f_adh = 0.2 * 500 * 30e-6 * 30e-6;

  std::vector<std::string> validate() const;
};

// Mixing rule: E_el harmonic mean (Hertz moduli in series, a-a gives a), damping arithmetic,
// F_adh geometric mean (Berthelot rule for the work of adhesion).
HertzAdhesiveParams mix(const HertzAdhesiveParams& a, const HertzAdhesiveParams& b);

// Derived constants of one material pair; the adhesion is normalised by <r_eff>.
class HertzAdhesive {
 public:
  using Params = HertzAdhesiveParams;

  HertzAdhesive() = default;
  HertzAdhesive(const HertzAdhesiveParams& p, const PackingScales& scales)
      : k_(4.0 / 3.0 * p.e_el), c_(p.damping * std::sqrt(4.0 / 3.0 * p.e_el)),
        f_adh_per_r_(p.f_adh / scales.mean_r_eff) {}

  // The normal force; opens the contact when the spheres no longer overlap.
  [[gnu::always_inline]] NormalForce normal_force(const PairKinematics& kin, double sqrt_m_eff, History& h) const {
    if (kin.xi <= 0) return {0, 0, false};
    h.age = h.is_touching ? h.age + kin.dt : 0;
    h.is_touching = true;
    h.xi_max = std::max(h.xi_max, kin.xi);
    const double sqrt_xi = std::sqrt(kin.xi);
    const double f_adh = f_adh_per_r_ * kin.r_eff;
    const double f_n =
        sqrt_xi * (k_ * std::sqrt(kin.r_eff) * kin.xi + c_ * sqrt_m_eff * kin.xi_dot) - f_adh;
    return {f_n, f_adh, true};
  }

  // Glass beads do not age: their adhesion is there at once and stays constant.
  bool has_caked(const History&) const { return false; }

  // dF_n/dxi at rest [N/m].
  double normal_stiffness(const PairKinematics& kin, const History&) const {
    return kin.xi > 0 ? 1.5 * k_ * std::sqrt(kin.r_eff * kin.xi) : 0;
  }

  // Potential energy of the contact: the Hertz spring 8/15 E_el sqrt(r_eff) xi^(5/2) and the
  // constant adhesion -F_adh xi (conservative too; both vanish as the contact opens) [J].
  double elastic_energy(const PairKinematics& kin, const History&) const {
    if (kin.xi <= 0) return 0;
    return (0.4 * k_ * std::sqrt(kin.r_eff * kin.xi) * kin.xi - f_adh_per_r_ * kin.r_eff) * kin.xi;
  }

  // Duration of an undamped, non-adhesive head-on collision at impact speed v [s]:
  // xi_max = (15 m_eff v^2 / (16 E_el sqrt(r_eff)))^(2/5), T = 2 I xi_max / v with
  // I = int_0^1 du / sqrt(1 - u^(5/2)) = (2/5) B(2/5, 1/2).
  double collision_time(double r_eff, double m_eff, double v) const {
    return 2 * kHertzIntegral * max_overlap(r_eff, m_eff, v) / v;
  }

  // Maximum overlap of that collision [m].
  double max_overlap(double r_eff, double m_eff, double v) const {
    return std::pow(1.25 * m_eff * v * v / (k_ * std::sqrt(r_eff)), 0.4);
  }

  // The same law without adhesion: what a particle-wall contact uses.
  HertzAdhesive without_adhesion() const {
    HertzAdhesive w = *this;
    w.f_adh_per_r_ = 0;
    return w;
  }

 private:
  static constexpr double kHertzIntegral = 1.4716375922;  // (2/5) Gamma(2/5) Gamma(1/2) / Gamma(9/10)

  double k_ = 0;            // 4/3 E_el [Pa]
  double c_ = 0;            // damping sqrt(4/3 E_el) [sqrt(Pa)]
  double f_adh_per_r_ = 0;  // F_adh / <r_eff> [N/m]
};

}  // namespace vmst::dem::contact
