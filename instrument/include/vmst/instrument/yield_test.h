// A yield-locus test after Schulze/Jenike practice (issue 8 part 2) on the 2D cell of
// dem/caking_cell.h: preshear to steady flow at sigma_pre, then for each smaller normal
// stress sigma_i: relax the preshear state to sigma_i without shear, shear again and take the
// peak shear stress (the largest mean over a strain window). analysis/yield_locus.h turns
// the points into cohesion, sigma_c, sigma_1, ff_c and phi_e. Natural units (P = 1).
#pragma once

#include <string>
#include <vector>

#include "vmst/analysis/yield_locus.h"
#include "vmst/dem/caking_cell.h"

namespace vmst::instrument {

struct YieldTestParams {
  dem::CakingCellParams cell;                          // max_adhesion sets how cohesive
  double preshear_stress = 1;                          // sigma_pre [P]
  std::vector<double> failure_stresses{0.25, 0.5, 0.75};  // sigma_i as fractions of sigma_pre
  double preshear_strain = 1;
  double relax_time = 20;          // at rest at sigma_i before shearing to failure [sqrt(m/P)]
  double failure_strain = 0.3;
  double window_strain = 0.02;     // the peak is the largest mean over a window this long
  int threads = 0;

  std::vector<std::string> validate() const;
};

struct YieldTestResult {
  analysis::StressPoint preshear;               // mean over the second half of the preshear
  std::vector<analysis::StressPoint> failure;   // sigma_i and peak tau_i
  analysis::YieldLocus locus;
};

YieldTestResult run_yield_test(const YieldTestParams& params);

}  // namespace vmst::instrument
