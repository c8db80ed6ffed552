// The 2D caking cell (issue 8): disks as made, the barostat holding sigma_yy at P, and the
// switch to a finite accommodation time from a fully accommodated state.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "vmst/dem/caking_cell.h"
#include "vmst/dem/diagnostics.h"

namespace vmst::dem {
namespace {

CakingCellParams small_cell() {
  CakingCellParams p;
  p.width = 16;
  p.height = 8;
  p.stiffness = 1e4;
  p.shear_rate = 5e-3;
  return p;
}

TEST(CakingCell, DisksFollowTheChapterSizesAndUnits) {
  const CakingCell cell = make_caking_cell(small_cell());
  const ParticleState& p = cell.state.particles;
  ASSERT_GT(p.size(), 100u);
  double sum_d = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double d = 2 * p.radius[i];
    EXPECT_GE(d, 0.5);
    EXPECT_LE(d, 1.5);
    EXPECT_DOUBLE_EQ(p.mass[i], std::numbers::pi / 4 * d * d);
    EXPECT_DOUBLE_EQ(1 / p.inv_inertia[i], p.mass[i] * d * d / 8);
    sum_d += d;
  }
  EXPECT_NEAR(sum_d / static_cast<double>(p.size()), 1.0, 0.06);
  // The count fills 0.82 of the area with disks of the expected mean area pi/4 <d^2>.
  const double mean_area = std::numbers::pi / 4 * (0.25 + 0.75 + 2.25) / 3;
  EXPECT_EQ(p.size(), static_cast<std::size_t>(std::lround(0.82 * 16 * 8 / mean_area)));
  EXPECT_NEAR(cell.shear_rate, 5e-3 * std::sqrt(1 / cell.mean_mass), 1e-15);
  EXPECT_NEAR(cell.control_rate, 50 * cell.shear_rate, 1e-15);
  EXPECT_TRUE(cell.model.domain.is_lees_edwards);
  EXPECT_FALSE(small_cell().validate().size());
  CakingCellParams bad = small_cell();
  bad.control_rate = 10;
  EXPECT_EQ(bad.validate().size(), 1u);
}

// The barostat: from the loose rows the cell compacts to P; a step of the target to 1.2 P and
// back is followed without overshoot (the error keeps its sign, no oscillation) into 1 % of
// the target; under steady shear with full adhesion the mean over each 0.05 of strain stays
// within 1 % of P.
TEST(CakingCell, PressureConvergesToPWithoutOscillating) {
  CakingCellParams params = small_cell();
  params.stiffness = 1e3;
  params.time_step_fraction = 0.05;  // 0.1 lets the summed rotational dashpots ring (period 2)
  CakingCell cell = make_caking_cell(params);
  Workspace ws(cell.model, cell.state);
  refresh(cell.model, cell.state, ws);
  const double start_height = cell_height(cell);
  const double rate = cell.shear_rate;
  cell.shear_rate = 0;
  for (int s = 0; s < 6000; ++s) ASSERT_FALSE(step_caking_cell(cell, ws).step.failure.has_failed());
  EXPECT_LT(cell_height(cell), 0.8 * start_height) << "the cell compacted";

  for (const double target : {1.2, 1.0}) {
    const double from = normal_load(cell.model, cell.state).sigma_yy;
    const double sign = target > from ? 1 : -1;
    cell.pressure = target;
    double overshoot = 0, last = 0;
    for (int s = 0; s < 4000; ++s) {
      const CakingStepReport r = step_caking_cell(cell, ws);
      ASSERT_FALSE(r.step.failure.has_failed()) << r.step.failure.message();
      last = (r.load.sigma_yy - target) / target;
      overshoot = std::max(overshoot, sign * last);
    }
    EXPECT_LT(std::abs(last), 0.01) << "target " << target;
    EXPECT_LT(overshoot, 0.01) << "target " << target << ": crossed it";
  }

  cell.shear_rate = rate;
  const auto per_window = static_cast<int>(0.05 / (rate * ws.time_step));
  for (int w = 0; w < 4; ++w) {
    double sum = 0;
    for (int s = 0; s < per_window; ++s) {
      const CakingStepReport r = step_caking_cell(cell, ws);
      ASSERT_FALSE(r.step.failure.has_failed()) << r.step.failure.message();
      sum += r.load.sigma_yy;
    }
    EXPECT_NEAR(sum / per_window, 1.0, 0.01) << "window " << w;
  }
}

TEST(CakingCell, FiniteAccommodationStartsFromCakedContacts) {
  CakingCell cell = make_caking_cell(small_cell());
  Workspace ws(cell.model, cell.state);
  refresh(cell.model, cell.state, ws);
  cell.shear_rate = 0;
  for (int s = 0; s < 8000; ++s) step_caking_cell(cell, ws);
  const double t_c = 10;
  set_accommodation_time(cell, t_c, true);
  DiagnosticsOptions options;
  options.caking_time = t_c;
  const Diagnostics d = diagnose(cell.model, cell.state, options);
  ASSERT_GT(d.touching_pairs, 50u);
  EXPECT_DOUBLE_EQ(d.caked_fraction, 1.0);
  // The law now has t_c: a fresh contact builds adhesion 1 - exp(-t/t_c).
  const auto& table = std::get<contact::PairTable<contact::LinearAging>>(cell.model.laws);
  const double f = table.pairs[0].normal.adhesion(0.25, t_c);
  EXPECT_NEAR(f, 10 * (1 - std::exp(-1.0)), 1e-12);
}

}  // namespace
}  // namespace vmst::dem
