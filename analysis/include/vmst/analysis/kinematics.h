// From tracks to the shear band (chapter 2.2 and 4): rotation axis from weighted circle-centre
// fits per height, angular displacements normalized between the pistons, and least-squares
// fits of eq. 13, v(z) = 1/2 + 1/2 erf((z - z_sb) / w_sb), per radial bin.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "vmst/analysis/particles.h"
#include "vmst/analysis/track.h"

namespace vmst::analysis {

// Rotation axis: centre (x, y) per height bin and the straight line through them.
struct AxisFit {
  std::vector<double> z, x, y;  // bin centres and their circle centres [m] (a curved axis)
  std::vector<double> weight;   // sum of weights per bin [m^2]
  double x0 = 0, y0 = 0;        // line x = x0 + tx z, y = y0 + ty z [m]
  double tx = 0, ty = 0;        // tilt [-]
  std::array<double, 2> centre(double height) const { return {x0 + tx * height, y0 + ty * height}; }
};

// Pairs (a[i], b[links.target[i]]) of one or more steps; each pair's perpendicular bisector
// passes through the centre, so the Kasa circle condition |c - p1|^2 = |c - p2|^2 is linear in c
// (no need to group particles by speed: every pair has its own circle about the same centre).
// Least squares per height bin of `bin_height` (the possibly curved axis) and, over all pairs at
// once, for the line c(z) = c0 + t z. The linear form weights each pair by its squared chord:
// long arcs of fast particles decide, particles at rest carry no weight; chords shorter than
// min_chord [m] are skipped.
struct StepPairs {
  const ParticleTable* a;
  const ParticleTable* b;
  const Links* links;
};
AxisFit fit_axis(std::span<const StepPairs> steps, double bin_height, double min_chord);

// Angular displacement of each linked particle about the axis, normalized to [0, 1] between the
// lower and upper piston rotations measured in the image: (dphi - lower) / (upper - lower).
// Rows: the linked rows of a. Radius and height from the mean of both positions.
struct AngularDisplacement {
  std::vector<double> r, z, v;  // [m], [m], [-]
  // Relative inverse variance of v, (r (upper - lower))^2: a bead's position error moves v by
  // about error / (r |upper - lower|), so near the axis and in small steps v is noisy.
  std::vector<double> weight;
  std::vector<std::int64_t> row;
};
AngularDisplacement normalized_angular_displacement(const ParticleTable& a, const ParticleTable& b,
                                                    const Links& links, const AxisFit& axis, double lower,
                                                    double upper);

struct ErfFit {
  double z_sb = 0, w_sb = 0;              // [m]
  double sigma_z_sb = 0, sigma_w_sb = 0;  // one-sigma uncertainties from the covariance [m]
  double rms = 0;                         // residual RMS [-]
  std::size_t n = 0;
  bool converged = false;
};
// Levenberg-Marquardt fit of eq. 13 to (z, v), weighted least squares when `weight` (relative
// inverse variances, one per point) is given. Pooling steps of different sizes needs the
// weights: a 0.5 deg step's v is ten times noisier than a 5 deg step's.
ErfFit fit_erf(std::span<const double> z, std::span<const double> v, std::span<const double> weight = {});
// Whether a fit describes a band in a bed whose fitted points span [z_low, z_high]: converged,
// narrower than that span and centred within one width of it. A band on the lower piston centres
// below its lowest bead; before a band forms, a small step's fit is a ramp wider than the bed.
bool is_band_in_bed(const ErfFit& fit, double z_low, double z_high);

struct ShearBandProfile {
  std::vector<double> r;  // bin centres [m]
  std::vector<ErfFit> fit;
};
// Eq. 13 per radial bin of width `bin_width` (bins with fewer than min_points are skipped),
// weighted by d.weight when it has one per point (within a bin r still varies: the inner
// beads' v is the noisier).
ShearBandProfile fit_shear_band(const AngularDisplacement& d, double bin_width, std::size_t min_points = 30);

}  // namespace vmst::analysis
