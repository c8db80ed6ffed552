// The caking study's runs are isolated (issue 8): a DEM fault in one gamma_dot t_c run ends
// that run, named, and the runs sheared from the same prepared cell before and after it
// complete with their measurements.
#include <gtest/gtest.h>

#include <cmath>

#include "vmst/dem/caking_cell.h"
#include "vmst/instrument/caking_study.h"

namespace vmst::instrument {
namespace {

TEST(CakingStudy, AFaultingRunEndsOnlyItselfAndIsNamed) {
  CakingStudyParams p;
  p.cell.width = 16;
  p.cell.height = 5;
  p.cell.stiffness = 1e4;
  p.cell.shear_rate = 1e-2;
  p.heights = {5};
  p.rate_times = {1, 10, 80};
  p.total_strain = 0.2;
  p.sample_strain = 0.02;
  p.window_strain = 0.1;
  p.steady_from = 0.4;
  p.threads = 1;
  ASSERT_TRUE(p.validate().empty());

  dem::CakingCell cell = dem::make_caking_cell(p.cell);
  dem::Workspace ws(cell.model, cell.state, p.threads);
  dem::refresh(cell.model, cell.state, ws);
  shear_caking_cell(cell, ws, 0.1, 1000, {});
  const double height = dem::cell_height(cell);

  // The middle run's cell has disk 1 placed a hundredth of a diameter from disk 0: an overlap
  // far beyond the DEM's 5 % limit at its first step.
  dem::CakingCell broken = cell;
  broken.state.particles.x[1] = broken.state.particles.x[0] + 0.01;
  broken.state.particles.y[1] = broken.state.particles.y[0];

  std::vector<CakingSeries> sweep;
  for (const double rate_time : p.rate_times)
    sweep.push_back(run_caking_series(rate_time == 10 ? broken : cell, height, rate_time, p));

  ASSERT_EQ(sweep.size(), 3u);
  const CakingSeries& faulted = sweep[1];
  EXPECT_NE(faulted.failure.find("overlap"), std::string::npos) << faulted.failure;
  EXPECT_NE(faulted.failure.find("particles"), std::string::npos) << faulted.failure;
  EXPECT_TRUE(faulted.strain.empty());
  for (const std::size_t k : {0u, 2u}) {
    const CakingSeries& s = sweep[k];
    EXPECT_TRUE(s.failure.empty()) << s.failure;
    EXPECT_EQ(s.rate_time, p.rate_times[k]);
    ASSERT_FALSE(s.strain.empty());
    EXPECT_NEAR(s.strain.back(), p.total_strain, 0.02);
    EXPECT_GT(s.final_caked_fraction, 0);
    EXPECT_LE(s.final_caked_fraction, 1);
    EXPECT_EQ(s.window_end.size(), 2u);
    EXPECT_GT(s.shear_stress, 0);
    EXPECT_LT(s.max_overlap, 0.05);
  }
}

}  // namespace
}  // namespace vmst::instrument
