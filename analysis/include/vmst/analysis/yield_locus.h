// The yield locus of a shear test after Schulze/Jenike practice (issue 8 part 2): preshear to
// steady flow at (sigma_pre, tau_pre), then shear to failure at smaller normal stresses
// sigma_i giving peak shear stresses tau_i. Any consistent stress unit.
//
//   yield locus        tau = c + tan(phi_i) sigma, least squares through the failure points
//   sigma_c            unconfined yield strength: the Mohr circle through the origin tangent to
//                      the locus, 2 c (1 + sin phi_i) / cos phi_i
//   sigma_1            major principal stress of steady flow: the Mohr circle through the
//                      preshear point tangent to the locus (the one whose tangent point is
//                      nearest the preshear point)
//   phi_e              effective angle of internal friction: sin phi_e = (sigma_1 - sigma_2)/(sigma_1 + sigma_2)
//   ff_c               sigma_1 / sigma_c, classed after Jenike
#pragma once

#include <span>
#include <string_view>

namespace vmst::analysis {

struct StressPoint {
  double sigma = 0;  // normal stress on the shear plane
  double tau = 0;    // shear stress
};

enum class Flowability { not_flowing, very_cohesive, cohesive, easy_flowing, free_flowing };

// Jenike: ff_c < 1 not flowing, 1-2 very cohesive, 2-4 cohesive, 4-10 easy flowing, > 10 free
// flowing (also for sigma_c <= 0, ff_c = infinity).
Flowability jenike_class(double ff_c);
std::string_view name(Flowability f);

struct YieldLocus {
  double cohesion = 0;         // c, the locus at sigma = 0
  double friction_angle = 0;   // phi_i [rad]
  double sigma_c = 0;          // unconfined yield strength
  double sigma_1 = 0, sigma_2 = 0;  // principal stresses of the steady-flow circle
  double effective_angle = 0;  // phi_e [rad]
  double ff_c = 0;             // sigma_1 / sigma_c (infinity when sigma_c <= 0)
  Flowability flowability = Flowability::free_flowing;
  bool is_valid = false;       // false with fewer than 2 distinct sigma_i or no tangent circle
};

YieldLocus yield_locus(StressPoint preshear, std::span<const StressPoint> failure);

}  // namespace vmst::analysis
