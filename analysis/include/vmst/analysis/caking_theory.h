// Minimal-dissipation theory of shear banding in caking granular matter (chapter section 3,
// eqs. 8-12, with the sign of eqs. 10-11 corrected per DESIGN.md section 10). 2D, so stresses
// are forces per length; any consistent units work (the 2D study uses P = <d> = m = 1).
//
// Local rheology (eqs. 9-11), to first order in the cohesion number eta:
//   a(G)   = 1 - exp(-<t_k>/t_c),  <t_k> = 1/G         (fraction of the adhesion built up)
//   eta    = eta_max a(G)
//   tau(G) = tau_0 + tau_1 a(G) + (b_0 + b_1 a(G)) sqrt(m P) G
// tau_0, b_0 are the cohesionless limit (t_c -> infinity); tau_0 + tau_1, b_0 + b_1 the
// adhesion-dominated limit (t_c -> 0): tau_min and b linear in eta between the two, as eq. 11.
//
// Profile (eq. 8), normalised so that the wall velocity is gamma_dot L_y for y_sb = 0:
//   G(y) = gamma_dot L_y / (sqrt(2 pi) w erf(L_y / (2 sqrt 2 w))) exp(-(y - y_sb)^2 / (2 w^2))
// Dissipation (eq. 12): E(w, t_c) = L_x int_{-L_y/2}^{L_y/2} tau(G(y)) G(y) dy.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace vmst::analysis {

// Eq. 11. b_0, b_1 are the slopes of mu(I) = mu_min + b I (I = G sqrt(m/P) in 2D) of [Rog08]
// (Rognon et al. 2008, dense flows of cohesive granular materials); the chapter quotes no
// numbers for them nor for tau_0, tau_1 (it measured tau_0, tau_1 in its own runs). The
// defaults here are illustrative values of the right order, in units of P, kept for the
// constructed cases of the tests. `vmst caking` (instrument/caking_study.h) measures tau_0
// (steady flow without adhesion) and tau_0 + tau_1 (steady flow at t_c = 0) on the 2D cell and
// uses those; its b_0, b_1 and their source are documented in instrument/src/caking_study.cpp.
struct CakingRheologyParams {
  double tau_0 = 0.26;  // yield stress without cohesion [P]
  double tau_1 = 0.30;  // increment of the yield stress when fully accommodated [P]
  double b_0 = 1.0;     // inertial slope without cohesion [-]
  double b_1 = 1.0;     // increment of the inertial slope when fully accommodated [-]
  double mass = 1;      // particle mass m [mass unit]
  double pressure = 1;  // normal load P [force / length in 2D]
  double t_c = 1;       // accommodation time [time]; 0: instant, infinity: never

  std::vector<std::string> validate() const;
};

struct ShearBandGeometry {
  double l_x = 88;        // cell width along the shear [length]
  double l_y = 88;        // cell height [length]
  double gamma_dot = 1;   // imposed mean shear rate: wall velocity / L_y [1/time]
  double y_sb = 0;        // band centre, in [-L_y/2, L_y/2] [length]

  std::vector<std::string> validate() const;
};

// 1 - exp(-1/(G t_c)) (eq. 10 over eta_max); 1 at t_c = 0, 0 at t_c = infinity.
double accommodated_fraction(double shear_rate, double t_c);

// tau(G) of eq. 11 [stress].
double local_shear_stress(const CakingRheologyParams& p, double shear_rate);

// G(y) of eq. 8 for band width w [1/time].
double band_shear_rate(const ShearBandGeometry& g, double w_sb, double y);

// E(w, t_c) of eq. 12 by adaptive Gauss-Kronrod (7-15) quadrature, split at the band centre,
// to a relative accuracy of 1e-10 [power: stress x length^2 / time].
double dissipation_rate(const CakingRheologyParams& p, const ShearBandGeometry& g, double w_sb);

// The same in closed form for t_c -> 0 (adhesion dominated) or t_c -> infinity
// (cementation dominated), where a(G) is 1 or 0 everywhere:
//   E = L_x [ tau_lim int G dy + b_lim sqrt(m P) int G^2 dy ], both integrals as erf.
enum class CakingLimit { kAdhesionDominated, kCementationDominated };
double dissipation_rate_limit(const CakingRheologyParams& p, const ShearBandGeometry& g, double w_sb,
                              CakingLimit limit);

// E for homogeneous shear (w -> infinity, G = gamma_dot everywhere).
double dissipation_rate_homogeneous(const CakingRheologyParams& p, const ShearBandGeometry& g);

// Search range and resolution of the band-width minimisation.
struct BandSearchOptions {
  double w_min = 0.5;      // smallest band width considered [length] (about a grain)
  double w_max = 0;        // largest; 0: 10 L_y (shear then indistinguishable from homogeneous)
  int grid_points = 200;   // log-spaced bracketing scan
  double tolerance = 1e-8; // relative tolerance on w of the golden-section refinement
};

struct BandMinimum {
  bool has_finite_minimum = false;  // an interior local minimum of E(w) in [w_min, w_max]
  double w_sb = 0;                  // its location [length] (0 if none)
  double e_dis = 0;                 // E there (if none: E at w_max)
  double e_homogeneous = 0;         // E of homogeneous shear, for comparison
  bool is_below_homogeneous() const { return has_finite_minimum && e_dis < e_homogeneous; }
};

// The lowest interior local minimum of a function of w > 0: scan a log grid for brackets
// (f(w_{i-1}) > f(w_i) <= f(w_{i+1})), refine each by golden section, keep the lowest. A
// function decreasing to w_max (or increasing from w_min) has no finite minimum.
BandMinimum minimise_band_width(const std::function<double(double)>& e_of_w, const BandSearchOptions& opt);

// The predicted band width: the minimum of dissipation_rate over w_sb.
BandMinimum predicted_band_width(const CakingRheologyParams& p, const ShearBandGeometry& g,
                                 const BandSearchOptions& opt = {});

}  // namespace vmst::analysis
