// Plane-shear calibration (issue 8 part 2, chapter sections 2.3.2-2.3.4) on the 3D cell of
// dem/cells.h: walls structured by vanes, periodic in x (shear) and y, the upper wall
// velocity-controlled along x and force-controlled along z at the normal stress sigma.
//
// One run (run_plane_shear): the particles start as a loose gas on a jittered lattice; the
// upper wall closes in at a fixed speed until it carries a fifth of the load, then it is
// force-controlled and the load is ramped to sigma A and held; then the upper wall shears at
// v = gamma_dot h, gamma_dot = I sqrt(sigma/rho)/x50 for the inertial number I asked for and
// h the gap between the vane tips. Stresses are read on both walls and averaged (equal in
// steady state, half the noise): sigma = F_z/A, tau = F_x/A.
//
// Steady state and averaging: the run is cut into blocks of `block_strain`; the warm-up is the
// MSER truncation (White 1997): the number d of leading blocks, searched in the first half,
// that minimises the squared standard error sum_(i>=d) (x_i - mean_d)^2 / (n - d)^2 of the
// block means x_i of tau/sigma that remain. mu_macro is their mean, its uncertainty their
// standard error (blocks longer than the correlation strain, so nearly independent).
//
// calibrate_friction: the contact friction mu (sliding; twisting arm r_eff mu as the chapter
// links them) that gives a target mu_macro, by a bracketed root search (false position,
// Illinois variant) on the monotone curve mu_macro(mu). All runs share one compacted packing.
//
// run_plane_shear_yield_test: the Schulze/Jenike yield locus on the same cell (preshear at
// sigma_pre to steady state; for each sigma_i < sigma_pre the wall stops, the load drops to
// sigma_i, the packing relaxes, then it shears to failure; the peak of the window means).
//
// SI units throughout; times given in units of the inertial time t_0 = x50 sqrt(rho/sigma).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "vmst/dem/size_distribution.h"
#include "vmst/instrument/protocol.h"
#include "vmst/instrument/yield_test.h"

namespace vmst::instrument {

struct PlaneShearParams {
  Material material;                        // glass beads (model 1) or KCl (model 3), protocol.h
  dem::SizeDistribution sizes;              // the diameters drawn [m]
  double x50 = 30e-6;                       // median diameter: sets I, t_0 and the softening [m]
  double normal_stress = 5e3;               // sigma [Pa] (the chapter's calibration: 5 kPa)
  double cohesion_stress = 500;             // where the material's cohesion number holds [Pa]
  double overlap_fraction = 1e-3;           // contacts softened to this overlap / x50 at sigma
  double inertial_number = 1e-2;            // I = gamma_dot x50 / sqrt(sigma/rho)
  double length_x = 10, length_y = 5;       // periodic box [x50]
  int vane_count = 2;                       // vanes per wall across y
  double vane_height = 1, vane_thickness = 1;  // [x50]
  std::size_t particle_count = 500;
  double closing_speed = 0.3;               // of the upper wall before it is loaded [sqrt(sigma/rho)]
  double ramp_time = 10, hold_time = 10;    // load ramp and hold before shearing [t_0]
  double strain = 2;                        // shear strain of a run
  double block_strain = 0.1;                // averaging blocks
  double time_step_fraction = 0.1;          // of the shortest contact time (the friction springs')
  std::uint64_t seed = 1;
  int threads = 0;                          // DEM threads (0: dem's choice)

  std::vector<std::string> validate() const;
};

// One plane-shear run: block means over the shear, and the steady state.
struct PlaneShearResult {
  std::vector<double> block_strain;   // strain at the end of each block
  std::vector<double> block_tau, block_sigma, block_mu;  // [Pa], [Pa], tau/sigma
  std::size_t warmup_blocks = 0;      // the MSER truncation
  double mu_macro = 0;                // mean of block_mu after the warm-up
  double mu_uncertainty = 0;          // standard error of that mean
  double tau = 0, sigma = 0;          // steady-state means [Pa]
  double solid_fraction = 0;          // particle volume / volume between the wall faces, steady state
  double gap = 0;                     // between the vane tips, when the shear began [m]
  double shear_rate = 0;              // [1/s]
  double inertial_number = 0;         // at the measured steady sigma
  double stiffness_ratio = 0;         // k_n / (sigma x50)
  double max_overlap_fraction = 0;    // largest overlap / smaller diameter seen
  std::int64_t steps = 0;             // DEM steps of the shear
  double seconds = 0;                 // wall-clock time of the run
};

// The steady state of a series of block means (MSER truncation, see above): warm-up length,
// mean and standard error of the rest. Needs at least 4 blocks.
struct SteadyState {
  std::size_t warmup = 0;
  double mean = 0, standard_error = 0;
};
SteadyState steady_state(const std::vector<double>& blocks);

// The packing, compacted at sigma, ready to be sheared with any friction; opaque to callers.
struct PlaneShearPacking;
class PlaneShearBench {
 public:
  // Builds the cell and compacts it (with the material's friction). Throws
  // std::invalid_argument for bad parameters, std::runtime_error when the DEM fails.
  explicit PlaneShearBench(const PlaneShearParams& params);
  ~PlaneShearBench();
  PlaneShearBench(const PlaneShearBench&) = delete;
  PlaneShearBench& operator=(const PlaneShearBench&) = delete;

  // Shears a copy of the compacted packing with contact friction mu.
  PlaneShearResult shear(double mu) const;
  // The yield-locus test from the compacted packing (material friction; sigma_pre = params'
  // normal stress; failure stresses as fractions of it; strains and windows as in YieldTestParams).
  YieldTestResult yield_test(const std::vector<double>& failure_fractions, double failure_strain,
                             double window_strain, double relax_time) const;

  const PlaneShearParams& params() const;
  double compaction_seconds() const;

 private:
  std::unique_ptr<PlaneShearPacking> packing_;
};

// One run from scratch (compaction then shear at the material's friction).
PlaneShearResult run_plane_shear(const PlaneShearParams& params);

struct FrictionPoint {
  double mu = 0;
  double mu_macro = 0, uncertainty = 0;
};

// The calibration for a noisy curve: mu_macro measured at `points` frictions spread evenly over
// [mu_low, mu_high], a straight line fitted by weighted least squares (weights 1/u_i^2) and
// solved for the target. Not a root search: that trusts each point to its own standard error, and
// in a small cell the block means are correlated and those errors understate the run-to-run
// scatter (a 150-bead cell's mu_macro fell by 3.5 of them from mu = 0.05 to 0.063), so that one
// point can send the search off. When the residuals' chi^2 / (n - 2) exceeds 1, every uncertainty is
// scaled by its square root (the Birge ratio) before the interval is formed.
struct FrictionFitParams {
  double target = 0.45;              // mu_macro wanted
  double target_uncertainty = 0;     // of the target itself (a measurement), in quadrature
  double mu_low = 0.05, mu_high = 1.0;  // where the curve is measured
  int points = 5;                    // runs, evenly spaced, both ends included

  std::vector<std::string> validate() const;
};

struct FrictionFit {
  std::vector<FrictionPoint> curve;   // every run, in the order done
  double intercept = 0, slope = 0;    // mu_macro = intercept + slope mu
  double intercept_error = 0, slope_error = 0, covariance = 0;  // after the Birge scaling
  double scatter_ratio = 1;           // the Birge ratio applied (>= 1)
  double mu = 0;                      // the line's root for the target
  double mu_uncertainty = 0;          // from the line's and the target's uncertainties
  bool is_increasing = false;         // slope above twice its error
  bool is_bracketed = false;          // the root lies within [mu_low, mu_high]
};

// Throws std::invalid_argument for bad parameters or a point without a positive uncertainty.
FrictionFit fit_friction(const FrictionFitParams& params, const std::function<FrictionPoint(double mu)>& evaluate);

}  // namespace vmst::instrument
