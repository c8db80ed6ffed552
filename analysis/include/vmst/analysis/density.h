// Number density and packing fraction n(r, z) by Gaussian coarse-graining (chapter 4, w =
// 14.9 um), averaged over phi analytically: the phi-average of a 3D Gaussian about a particle
// at (r_i, z_i) is G(z - z_i) * exp(-(r - r_i)^2 / 2w^2) I0e(r r_i / w^2) / (2 pi w^2), so the
// field integrates to the particle count (or solid volume) for any w and any grid.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "vmst/analysis/particles.h"

namespace vmst::analysis {

struct DensityParams {
  double w = 14.9e-6;                 // coarse-graining standard deviation [m]
  double axis_x = 0.0, axis_y = 0.0;  // cylinder axis [m]
  std::vector<double> r, z;           // grid (bin centres) [m]
  std::vector<std::string> validate() const;
};

struct DensityField {
  std::vector<double> r, z;     // grid [m]
  std::vector<double> number;   // [iz * nr + ir] particles per m^3
  std::vector<double> packing;  // [iz * nr + ir] solid volume fraction [-], from the radii
};

DensityField coarse_grain(const ParticleTable& particles, const DensityParams& params);

// Integral of a field over the grid's cylinder, sum of f * 2 pi r dr dz (trapezoid in r, z).
double integrate_cylindrical(const DensityField& field, std::span<const double> values);

// Evenly spaced grid [from, to] with `count` points.
std::vector<double> linspace(double from, double to, std::size_t count);

}  // namespace vmst::analysis
