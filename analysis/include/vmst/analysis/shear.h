// Image-based local shear deformation (chapter 2.2, eqs. 1-3). 1D: the angle that rotates
// slice z of tomogram a onto slice z of tomogram b. 2D: k concentric rings of equal area per
// slice, each rotated and shifted vertically on its own. Rotation about a vertical axis through
// (axis_x, axis_y), bilinear interpolation, normalized cross-correlation; the angle search is
// coarse-to-fine (1 deg, then 0.1 deg, then 0.01 deg where asked), not a brute-force scan.
#pragma once

#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "vmst/analysis/particles.h"
#include "vmst/analysis/volume.h"

namespace vmst::analysis {

inline constexpr double kDegree = std::numbers::pi / 180.0;

struct ShearDeformationParams {
  int rings = 10;                                            // k equal-area rings (2D)
  double axis_x = std::numeric_limits<double>::quiet_NaN();  // rotation axis [m]; NaN: volume centre
  double axis_y = std::numeric_limits<double>::quiet_NaN();
  double radius = std::numeric_limits<double>::quiet_NaN();  // outer radius of the rings [m]; NaN: inscribed
  double applied_angle = 0.5 * kDegree;                      // rotation applied between a and b [rad]
  double margin = 1.0 * kDegree;      // search alpha in [-margin, applied + margin] [rad]
  double resolution = 0.1 * kDegree;  // final angle step [rad] (0.01 deg for the pistons)
  int z_step = 1;                     // evaluate every z_step-th slice
  int slab_half_thickness = 2;        // correlate slices z -+ this many together [voxels]
  // Both tomograms are smoothed before correlating: interpolated raw noise biases the angle.
  double smoothing_sigma_voxels = 1.0;
  std::vector<std::string> validate() const;
};

// 2D local shear deformation on a grid of slices x rings (1D: one ring, no shift).
struct LocalShearDeformation {
  double axis_x = 0.0, axis_y = 0.0;  // [m]
  std::vector<double> ring_edges;     // k+1 radii [m]
  std::vector<double> ring_radius;    // k central radii (half the ring's area inside) [m]
  std::vector<double> z;              // slice heights [m]
  std::vector<double> angle;          // [slice * k + ring] rotation a -> b [rad]
  std::vector<double> shift;          // [slice * k + ring] vertical shift a -> b [m]
  std::vector<double> correlation;    // [slice * k + ring] best normalized cross-correlation

  std::size_t rings() const { return ring_radius.size(); }
  // Rotation and shift at (r, z), bilinear in z and the ring radii, clamped at the ends.
  std::array<double, 2> at(double r, double height) const;
  // Where a particle at (x, y, z) in a would be in b if it followed the local deformation.
  std::array<double, 3> predict(double x, double y, double height) const;
};

// Eq. 2 with the vertical range of eq. 3: [h_min, h_max] = [min(dz, 0), max(dz, 0)] with
// dz = height_b - height_a, the change of stack height [m] (0 for a pure rotation).
LocalShearDeformation local_shear_2d(const Volume& a, const Volume& b, const ShearDeformationParams& params,
                                     double stack_height_change = 0.0);
// Eq. 1: one ring covering the slice, no vertical shift.
LocalShearDeformation local_shear_1d(const Volume& a, const Volume& b, const ShearDeformationParams& params);

// Rotation of a piston: eq. 1 on the slices [k0, k1] together, to `resolution` (0.01 deg).
double piston_rotation(const Volume& a, const Volume& b, std::size_t k0, std::size_t k1,
                       const ShearDeformationParams& params);

// The table moved by the local deformation: the prior for linking large steps.
ParticleTable predict(const ParticleTable& table, const LocalShearDeformation& field);

}  // namespace vmst::analysis
