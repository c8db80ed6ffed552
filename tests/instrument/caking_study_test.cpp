// The caking study's runs are isolated (issue 8): a DEM fault in one gamma_dot t_c run ends
// that run, named, and the runs sheared from the same prepared cell before and after it
// complete with their measurements. Runs in parallel give the numbers of runs in series, and
// the statistics over seeds pool the steady windows of every seed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "vmst/dem/caking_cell.h"
#include "vmst/instrument/caking_study.h"

namespace vmst::instrument {
namespace {

// A 16 x 5 <d> cell, soft and fast (k_n/P 1e4, gamma_dot 1e-2), sheared for 0.2 on one thread.
CakingStudyParams small_fast_cell() {
  CakingStudyParams p;
  p.cell.width = 16;
  p.cell.height = 5;
  p.cell.stiffness = 1e4;
  p.cell.shear_rate = 1e-2;
  p.heights = {5};
  p.total_strain = 0.2;
  p.threads = 1;
  return p;
}

// That cell made and sheared at t_c = 0 for a strain of 0.1: the start of a run.
dem::CakingCell sheared_cell(const CakingStudyParams& p) {
  dem::CakingCell cell = dem::make_caking_cell(p.cell);
  dem::Workspace ws(cell.model, cell.state, p.threads);
  dem::refresh(cell.model, cell.state, ws);
  shear_caking_cell(cell, ws, 0.1, 1000, {});
  return cell;
}

TEST(CakingStudy, AFaultingRunEndsOnlyItselfAndIsNamed) {
  CakingStudyParams p = small_fast_cell();
  p.rate_times = {1, 10, 80};
  p.sample_strain = 0.02;
  p.window_strain = 0.1;
  p.steady_from = 0.4;
  ASSERT_TRUE(p.validate().empty());
  const dem::CakingCell cell = sheared_cell(p);
  const double height = dem::cell_height(cell);

  // The middle run's cell has disk 1 placed a hundredth of a diameter from disk 0: an overlap
  // far beyond the DEM's 5 % limit at its first step.
  dem::CakingCell broken = cell;
  broken.state.particles.x[1] = broken.state.particles.x[0] + 0.01;
  broken.state.particles.y[1] = broken.state.particles.y[0];

  std::vector<CakingSeries> sweep;
  for (const double rate_time : p.rate_times)
    sweep.push_back(run_caking_series(rate_time == 10 ? broken : cell, height, rate_time, p, p.threads));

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
    EXPECT_EQ(s.windows.end.size(), 2u);
    EXPECT_GT(s.shear_stress, 0);
    EXPECT_LT(s.max_overlap, 0.05);
  }
}

// With one sample per window the by-height profile must hold that sample's contacts: its
// slabs' caked shares, weighted by their contacts, give the caked fraction sampled.
TEST(CakingStudy, CakedProfilePartitionsTheContactsOfEachWindowByHeight) {
  CakingStudyParams p = small_fast_cell();
  p.sample_strain = 0.05;
  p.window_strain = 0.05;
  ASSERT_TRUE(p.validate().empty());
  const dem::CakingCell cell = sheared_cell(p);
  const CakingSeries s = run_caking_series(cell, dem::cell_height(cell), 80, p, p.threads);

  ASSERT_TRUE(s.failure.empty()) << s.failure;
  ASSERT_EQ(s.caked_fraction.size(), 4u);
  ASSERT_EQ(s.caked_profile.fraction.size(), 4u);
  ASSERT_EQ(s.caked_profile.contacts.size(), 4u);
  ASSERT_EQ(s.caked_profile.y.size(), 5u);  // slabs of about 1 <d> over L_y ~ 5
  EXPECT_NEAR(s.caked_profile.y.front(), s.height / 10, 1e-12);
  EXPECT_NEAR(s.caked_profile.y.back(), s.height * 0.9, 1e-12);
  double caked_before = std::numeric_limits<double>::infinity();
  for (std::size_t w = 0; w < 4; ++w) {
    double contacts = 0, caked = 0;
    for (std::size_t k = 0; k < 5; ++k) {
      EXPECT_GT(s.caked_profile.contacts[w][k], 0) << "window " << w << ", slab " << k;
      contacts += s.caked_profile.contacts[w][k];
      caked += s.caked_profile.contacts[w][k] * s.caked_profile.fraction[w][k];
    }
    EXPECT_NEAR(caked / contacts, s.caked_fraction[w], 1e-12) << "window " << w;
    // No contact formed in the run reaches the age t_c = 80 / gamma_dot: caked ones are only lost.
    EXPECT_LE(caked, caked_before + 1e-9) << "window " << w;
    caked_before = caked;
  }
  // The cell starts fully caked, most disks in one cluster. With caked contacts only lost, the
  // caked graph only loses edges: clusters split and never grow.
  ASSERT_EQ(s.caked_profile.largest_cluster.size(), 4u);
  EXPECT_GT(s.caked_profile.largest_cluster[0], s.particles / 2);
  for (std::size_t w = 1; w < 4; ++w) {
    EXPECT_LE(s.caked_profile.largest_cluster[w], s.caked_profile.largest_cluster[w - 1]) << "window " << w;
    EXPECT_LE(s.caked_profile.cluster_size[w], s.caked_profile.cluster_size[w - 1] + 1e-12) << "window " << w;
  }
}

FlowWindows windows(std::vector<double> end, std::vector<double> w, std::vector<bool> homogeneous) {
  FlowWindows s;
  s.end = std::move(end);
  s.w_sb = std::move(w);
  s.homogeneous = std::move(homogeneous);
  return s;
}

TEST(CakingStudy, BandStatisticsPoolTheSteadyWindowsOfEveryRun) {
  // Steady from strain 1: the first window of each run is left out, whatever it holds.
  const FlowWindows a = windows({0.5, 1.5, 2.5, 3.5}, {100, 2, 4, 9}, {false, false, false, true});
  const FlowWindows b = windows({0.5, 1.5, 2.5}, {100, 6, 8}, {true, false, true});
  const BandStatistics one = band_statistics({&a}, 1);
  EXPECT_EQ(one.windows, 3u);
  EXPECT_DOUBLE_EQ(one.homogeneous_fraction, 1.0 / 3);
  EXPECT_FALSE(one.is_homogeneous);
  EXPECT_DOUBLE_EQ(one.w_median, 3);  // of the band windows 2 and 4
  const BandStatistics both = band_statistics({&a, &b}, 1);
  EXPECT_EQ(both.windows, 5u);
  EXPECT_DOUBLE_EQ(both.homogeneous_fraction, 2.0 / 5);
  EXPECT_FALSE(both.is_homogeneous);
  EXPECT_DOUBLE_EQ(both.w_median, 4);  // of 2, 4, 6
  EXPECT_DOUBLE_EQ(both.w_q10, 2.4);
  EXPECT_DOUBLE_EQ(both.w_q90, 5.6);
  // Half homogeneous is not "more than half": a band; three of four are homogeneous.
  const FlowWindows c = windows({2, 3}, {5, 7}, {true, false});
  EXPECT_FALSE(band_statistics({&c}, 1).is_homogeneous);
  const FlowWindows d = windows({2, 3, 4, 5}, {5, 7, 1, 1}, {true, true, false, true});
  EXPECT_TRUE(band_statistics({&d}, 1).is_homogeneous);
  EXPECT_TRUE(std::isnan(band_statistics({&b}, 2).w_median));  // its one steady window has no band
}

TEST(CakingStudy, ParallelRunsOverSeedsGiveTheNumbersOfSerialRuns) {
  CakingStudyParams p = small_fast_cell();
  p.seeds = {1, 2};
  p.rate_times = {1, 80};
  p.preparation_strain = 0.24;
  p.sample_strain = 0.02;
  p.window_strain = 0.04;
  p.steady_from = 0.5;
  ASSERT_TRUE(p.validate().empty());
  p.threads = 1;
  const CakingStudy serial = run_caking_study(p);
  p.threads = 2;
  const CakingStudy parallel = run_caking_study(p);

  ASSERT_EQ(serial.series.size(), 4u);
  ASSERT_EQ(parallel.series.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) {
    const CakingSeries& a = serial.series[k];
    const CakingSeries& b = parallel.series[k];
    EXPECT_TRUE(a.failure.empty()) << a.failure;
    EXPECT_EQ(a.seed, p.seeds[k / 2]);
    EXPECT_EQ(a.rate_time, p.rate_times[k % 2]);
    EXPECT_EQ(a.nominal_height, 5);
    EXPECT_EQ(a.seed, b.seed);
    EXPECT_EQ(a.rate_time, b.rate_time);
    EXPECT_EQ(a.caked_fraction, b.caked_fraction);  // to the bit
    EXPECT_EQ(a.windows.w_sb, b.windows.w_sb);
    EXPECT_EQ(a.shear_stress, b.shear_stress);
    // The run's own contacts over its steady part (from strain 0.1): one age step.
    // Formed in the run with next to no adhesion, they break as soon as the flow pulls (0.15-0.23
    // here), where the t_c = 0 flow's adhesive contacts last (0.73-0.78 below).
    ASSERT_EQ(a.uncaked_ages.older_fraction.size(), 1u);
    EXPECT_LT(a.uncaked_ages.older_fraction[0], 0.4);
    EXPECT_EQ(a.uncaked_ages.older_fraction, b.uncaked_ages.older_fraction);
  }
  // The preparations measure the flow the runs start from: a window per window_strain, the
  // second half's windows in its statistics.
  ASSERT_EQ(serial.preparations.size(), 2u);
  for (std::size_t j = 0; j < 2; ++j) {
    const CakingPreparation& a = serial.preparations[j];
    EXPECT_EQ(a.windows.end.size(), 6u);
    EXPECT_NEAR(a.windows.end.back(), p.preparation_strain, 1e-3);
    EXPECT_EQ(a.bands.windows, static_cast<std::size_t>(std::count_if(
                                   a.windows.end.begin(), a.windows.end.end(), [&](double e) { return e > 0.12; })));
    EXPECT_GE(a.bands.windows, 3u);
    EXPECT_EQ(a.windows.w_sb, parallel.preparations[j].windows.w_sb);
    EXPECT_EQ(a.shear_stress, parallel.preparations[j].shear_stress);
    // Contact ages over the second half: older than 0.1 / gamma_dot, the one step within it; at
    // full adhesion most contacts last it.
    ASSERT_EQ(a.ages.older_fraction.size(), 1u);
    EXPECT_GT(a.ages.older_fraction[0], 0.6);
    EXPECT_LE(a.ages.older_fraction[0], 1);
    EXPECT_EQ(a.ages.older_fraction, parallel.preparations[j].ages.older_fraction);
    EXPECT_TRUE(std::isnan(a.ages.older_than_one()));
  }
  EXPECT_EQ(serial.tau_cohesionless, parallel.tau_cohesionless);
  EXPECT_GT(serial.tau_cohesionless, 0);
  // Without adhesion contacts are brief (0.13 older than 0.1/gamma_dot).
  ASSERT_EQ(serial.cohesionless_ages.older_fraction.size(), 1u);
  EXPECT_LT(serial.cohesionless_ages.older_fraction[0], 0.4);
  EXPECT_EQ(serial.cohesionless_ages.older_fraction, parallel.cohesionless_ages.older_fraction);
  // The two seeds are different cells.
  EXPECT_NE(serial.series[0].caked_fraction, serial.series[2].caked_fraction);

  // Pooled: one entry per gamma_dot t_c with both seeds' steady windows.
  ASSERT_EQ(serial.pooled.size(), 2u);
  for (std::size_t r = 0; r < 2; ++r) {
    const CakingPooled& pooled = serial.pooled[r];
    const CakingSeries& s1 = serial.series[r];
    const CakingSeries& s2 = serial.series[r + 2];
    EXPECT_EQ(pooled.rate_time, p.rate_times[r]);
    EXPECT_EQ(pooled.runs, 2u);
    EXPECT_EQ(pooled.bands.windows, s1.bands.windows + s2.bands.windows);
    EXPECT_GT(pooled.bands.windows, 0u);
    EXPECT_DOUBLE_EQ(pooled.caked_mean, 0.5 * (s1.final_caked_fraction + s2.final_caked_fraction));
    EXPECT_EQ(pooled.caked_min, std::min(s1.final_caked_fraction, s2.final_caked_fraction));
    EXPECT_EQ(pooled.caked_max, std::max(s1.final_caked_fraction, s2.final_caked_fraction));
  }
}

TEST(CakingStudy, ContactSurvivalReadsTheShareOlderThanOneOverGammaDot) {
  ContactSurvival s;
  for (int k = 0; k < 9; ++k) s.older_fraction.push_back(1 - 0.05 * k);
  EXPECT_TRUE(std::isnan(s.older_than_one()));  // the ages stop at 0.9 / gamma_dot
  s.older_fraction.push_back(0.37);
  s.older_fraction.push_back(0.2);
  EXPECT_DOUBLE_EQ(ContactSurvival::age_strain(9), 1.0);
  EXPECT_EQ(s.older_than_one(), 0.37);
}

TEST(CakingStudy, RejectsARepeatedSeed) {
  CakingStudyParams p;
  p.seeds = {3, 1, 3};
  const auto problems = p.validate();
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].find("seeds: 3 twice"), std::string::npos) << problems[0];
}

}  // namespace
}  // namespace vmst::instrument
