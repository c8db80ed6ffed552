#include "vmst/instrument/dem_estimate.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace vmst::instrument {

DemEstimate estimate_dem_time_step(const Material& material, const SizeDistribution& size,
                                   double normal_stress) {
  constexpr double kMaxStiffnessRatio = 1e5;  // chapter table 1
  constexpr double kStepsPerCollision = 20;
  const double d50 = size.median();
  const double d_small = size.is_uniform ? size.min : size.x10;
  const double real = material.contact_stiffness > 0 ? material.contact_stiffness
                                                     : 4.0 / 3.0 * material.youngs_modulus * d50 / 2;
  DemEstimate estimate;
  estimate.stiffness = std::min(real, kMaxStiffnessRatio * normal_stress * d50);
  estimate.stiffness_ratio = estimate.stiffness / (normal_stress * d50);
  const double mass = material.density * std::numbers::pi / 6 * std::pow(d_small, 3);
  estimate.collision_time = std::numbers::pi * std::sqrt(0.5 * mass / estimate.stiffness);
  estimate.time_step = estimate.collision_time / kStepsPerCollision;
  estimate.overlap_ratio = normal_stress * d50 / estimate.stiffness;
  return estimate;
}

}  // namespace vmst::instrument
