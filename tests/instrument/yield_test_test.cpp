// The yield-locus test on the 2D cell (issue 8 part 2): with adhesion (eta = F_adh_max/(P <d>)
// = 1) the locus has a clear positive cohesion and ff_c below the free-flowing 10; without
// adhesion the cohesion is near zero and the powder free flowing. Small cell, short strains:
// a qualitative check of the whole chain, as the chapter's glass beads (free flowing) against
// KCl (cohesive), not a calibration. Measured once (loaded machine): c = 0.12 P, ff_c = 3.3
// against c = 0.004 P, ff_c = 85.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "vmst/instrument/yield_test.h"

namespace vmst::instrument {
namespace {

YieldTestParams small(double adhesion) {
  YieldTestParams p;
  p.cell.width = 16;
  p.cell.height = 8;
  p.cell.stiffness = 1e3;
  p.cell.time_step_fraction = 0.05;
  p.cell.shear_rate = 5e-3;
  p.cell.max_adhesion = adhesion;
  p.preshear_strain = 0.4;
  p.failure_strain = 0.3;
  p.relax_time = 5;
  return p;
}

TEST(YieldTest, CohesiveSetHasCohesionCohesionlessNearlyNone) {
  const YieldTestResult cohesive = run_yield_test(small(1));
  const YieldTestResult dry = run_yield_test(small(0));
  for (const auto* r : {&cohesive, &dry})
    std::printf("preshear (%.3f, %.3f), c = %.3f P, phi_i = %.1f deg, sigma_c = %.3f, sigma_1 = %.3f, ff_c = %.3g\n",
                r->preshear.sigma, r->preshear.tau, r->locus.cohesion, r->locus.friction_angle * 180 / M_PI,
                r->locus.sigma_c, r->locus.sigma_1, r->locus.ff_c);
  for (const auto* r : {&cohesive, &dry})
    for (const auto& f : r->failure) std::printf("  failure (%.3f, %.3f)\n", f.sigma, f.tau);
  ASSERT_TRUE(cohesive.locus.is_valid);
  ASSERT_TRUE(dry.locus.is_valid);
  EXPECT_GT(cohesive.locus.cohesion, 0.05) << "F_adh_max = P <d>";
  EXPECT_LT(std::abs(dry.locus.cohesion), 0.03) << "no adhesion";
  EXPECT_GT(cohesive.locus.cohesion, 4 * std::abs(dry.locus.cohesion));
  EXPECT_NE(cohesive.locus.flowability, analysis::Flowability::free_flowing);
  EXPECT_EQ(dry.locus.flowability, analysis::Flowability::free_flowing);
  EXPECT_NEAR(cohesive.preshear.sigma, 1.0, 0.02) << "the barostat holds the preshear stress";
}

}  // namespace
}  // namespace vmst::instrument
