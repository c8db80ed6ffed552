// Estimates of what dem/ will compute itself: contact stiffness, collision time and time step.
// They exist so that `vmst plan` can say how long a run takes before dem/ is joined; when
// dem/ lands, the lead replaces estimate_dem_time_step() with dem's own figures. Nothing
// else in instrument/ computes DEM-side quantities.
#pragma once

#include "vmst/instrument/protocol.h"

namespace vmst::instrument {

struct DemEstimate {
  double stiffness = 0;        // normal contact stiffness used [N/m]
  double stiffness_ratio = 0;  // k_n / (P x50), the documented scaling (DESIGN.md section 3)
  double collision_time = 0;   // pi sqrt(m_eff / k_n) for two x10 particles [s]
  double time_step = 0;        // collision_time / 20 [s]
  double overlap_ratio = 0;    // typical overlap / x50 = P x50^2 / k_n / x50
};

// k_n from the material (glass: 4/3 E x50/2; KCl: the measured contact stiffness), scaled
// down to at most 1e5 P x50 as DESIGN.md section 3 allows (overlaps stay ~1e-5 x50).
DemEstimate estimate_dem_time_step(const Material& material, const SizeDistribution& size,
                                   double normal_stress);

}  // namespace vmst::instrument
