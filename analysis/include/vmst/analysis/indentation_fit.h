// Fits of nanoindentation force-displacement curves (chapter sections 2.1, 2.3.2, 2.3.3):
// the Hertz modulus of the glass beads from the loading curve, and the yield stress and
// elastic modulus of the elastoplastic KCl model from loading and unloading. Plain data in
// (displacement = overlap xi [m], force F_n [N], compressive positive), as from
// vmst/dem/indentation.h or a measured curve; no dem/ types.
//
// Segmentation of the curve, by displacement alone: a sample beyond every earlier
// displacement is loading (virgin curve); a sample below the running maximum belongs to the
// elastic branch of that maximum (unloading and reloading); repeats of the maximum (holds)
// are ignored.
//
// Uncertainties are one standard error from linear least squares, sigma^2 (X^T X)^-1 with
// sigma^2 = RSS / (n - p): honest for independent force noise of constant variance.
#pragma once

#include <span>
#include <vector>

namespace vmst::analysis {

// F = 4/3 E_el sqrt(r_eff) xi^(3/2) - F_adh on the loading curve (chapter eq. 5, quasi-static;
// F_adh = 0 against a wall).
struct HertzFit {
  double e_el = 0;        // [Pa]
  double e_el_error = 0;  // one standard error [Pa]
  double f_adh = 0;       // constant adhesion offset [N]
  double f_adh_error = 0;
  double rms_residual = 0;  // [N]
  int points = 0;
};

// r_eff: of the contact (the particle radius for a flat punch) [m]. Throws
// std::invalid_argument with fewer than 3 loading samples or non-positive r_eff.
HertzFit fit_hertz(std::span<const double> displacement, std::span<const double> force, double r_eff);

// One elastic branch F = k_2 (xi - xi_pl) below a maximum overlap xi_max.
struct ElasticBranch {
  double xi_max = 0;        // [m]
  double stiffness = 0;     // k_2 [N/m]
  double stiffness_error = 0;
  double xi_plastic = 0;    // where the branch crosses F = 0 [m]
  int points = 0;
};

// Chapter eq. 6 with L_pl = c_pl r_eff and L_el = c_el sqrt(r_eff xi_max):
//   loading   F = sigma_pl c_pl r_eff xi                     -> sigma_pl from the slope
//   unloading F = E_el c_el sqrt(r_eff xi_max) (xi - xi_pl)   -> E_el from the branch slopes
// E_el is the weighted least-squares fit of k_2 = E_el c_el sqrt(r_eff xi_max) over all
// branches; with two or more branches the exponent of k_2 ~ xi_max^n is fitted as well
// (0.5 for the model).
struct ElastoplasticFit {
  double sigma_pl = 0;        // [Pa]
  double sigma_pl_error = 0;
  double e_el = 0;            // [Pa]
  double e_el_error = 0;
  double stiffness_exponent = 0;  // n of k_2 ~ xi_max^n (NaN with one branch)
  double stiffness_exponent_error = 0;
  std::vector<ElasticBranch> branches;
};

struct ElastoplasticGeometry {
  double r_eff = 0;    // [m]
  double c_pl = 6.283185307179586;  // L_pl / r_eff [-] (2 pi: the truncation area, as the law's default)
  double c_el = 2;     // L_el / sqrt(r_eff xi_max) [-]
};

// Throws std::invalid_argument with too few samples (3 loading, 3 per used branch, at least
// one branch with 3) or a bad geometry. Branches with fewer than 3 samples are skipped.
ElastoplasticFit fit_elastoplastic(std::span<const double> displacement, std::span<const double> force,
                                   const ElastoplasticGeometry& geometry);

}  // namespace vmst::analysis
