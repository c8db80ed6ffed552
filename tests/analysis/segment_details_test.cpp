// Segmentation details: the ideal blurred-ball profile, hollow particles, the size filter,
// determinism over thread counts, the label volume, parameter validation.
#include <gtest/gtest.h>

#include <omp.h>

#include <numbers>

#include "vmst/analysis/segment.h"
#include "vmst/analysis/synthetic.h"
#include "vmst/analysis/truth.h"

namespace vmst::analysis {
namespace {

constexpr double kVoxel = 2.2e-6, kD = 14.0;

TEST(BlurredBall, ProfileConservesVolumeAndLimits) {
  // Blurring conserves mass: the profile integrates to the ball volume over all space.
  const double radius = 7.0, sigma = 1.3;
  double integral = 0;
  const double dr = 1e-3;
  for (double r = 0.5 * dr; r < 20; r += dr)
    integral += blurred_ball_profile(r, radius, sigma) * 4 * std::numbers::pi * r * r * dr;
  EXPECT_NEAR(integral, 4.0 / 3.0 * std::numbers::pi * radius * radius * radius, 1e-3);
  EXPECT_NEAR(
      blurred_ball_profile(0.0, radius, sigma),
      std::erf(radius / (std::sqrt(2.0) * sigma)) - std::sqrt(2.0 / std::numbers::pi) * radius / sigma *
                                                        std::exp(-radius * radius / (2 * sigma * sigma)),
      1e-6);
  // A large ball is a half-space at its surface: one half.
  EXPECT_NEAR(blurred_ball_profile(1000.0, 1000.0, 1.0), 0.5, 1e-3);
  EXPECT_EQ(blurred_ball_profile(6.0, radius, 0.0), 1.0);
}

SegmentParams params() {
  SegmentParams p;
  p.particle_diameter = kD * kVoxel;
  p.psf_sigma = kVoxel;
  return p;
}

TEST(Segment, HollowParticleIsOneParticle) {
  // Glass shells with an empty core of 60 % of the radius among solid spheres.
  auto s = synthetic::pack_box({96, 96, 96}, kD, 120, 3.0, 81);
  for (std::size_t i = 0; i < s.size(); i += 5) s[i].hollow = 0.6 * s[i].r;
  synthetic::Imaging im;
  im.cnr = 8;
  const Volume v = synthetic::render(s, {96, 96, 96}, kVoxel, im);
  const Segmentation seg = segment(v, params());
  const DetectionScore score =
      score_detection(synthetic::to_table(s, kVoxel), seg.particles, 0.5 * kD * kVoxel);
  EXPECT_EQ(score.matched, s.size());
  EXPECT_EQ(seg.particles.size(), s.size());
  for (int a = 0; a < 3; ++a) EXPECT_LE(score.rms[a] / kVoxel, 0.15);
  // Filled cores count as solid: the shells' equivalent diameter is near their outer one. The
  // blurred inner surface keeps part of the core out of the filled region: about -0.6 voxel
  // (measured), so the gate here is 1 voxel, against 0.2 for solid particles.
  for (std::size_t i = 0; i < s.size(); i += 5) {
    const std::int64_t row = [&] {
      for (std::size_t k = 0; k < score.truth_id.size(); ++k)
        if (score.truth_id[k] == std::int64_t(i)) return std::int64_t(k);
      return std::int64_t(-1);
    }();
    ASSERT_GE(row, 0);
    EXPECT_NEAR(2 * seg.particles.radius[std::size_t(row)] / kVoxel, kD, 1.0) << "shell " << i;
  }
}

TEST(Segment, SizeFilterRemovesArtefactsAndDeterministicOverThreads) {
  auto s = synthetic::pack_box({80, 80, 80}, kD, 60, 3.0, 91);
  // Two artefacts: a speck of 5 voxels diameter and a blob of 2.5 d (a fused clump). (A speck
  // of 3 voxels does not reach the threshold after the blur: it was never segmented, and the
  // small fragment this test counted was a piece of the split blob.)
  s.push_back({70.0, 70.0, 70.0, 2.5});
  s.push_back({20.0, 20.0, 20.0, 1.25 * kD});
  std::vector<synthetic::Sphere> clean;
  for (const auto& p : s) {
    bool near_blob = std::hypot(p.x - 20, p.y - 20, p.z - 20) < 1.25 * kD + 0.5 * kD + 1 && p.r < kD;
    bool near_speck = std::hypot(p.x - 70, p.y - 70, p.z - 70) < 0.5 * kD + 4 && p.r > 3;
    if (!near_blob && !near_speck) clean.push_back(p);
  }
  synthetic::Imaging im;
  const Volume v = synthetic::render(clean, {80, 80, 80}, kVoxel, im);
  SegmentParams p = params();
  p.keep_labels = true;
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const Segmentation one = segment(v, p);
  omp_set_num_threads(std::max(2, threads));
  const Segmentation two = segment(v, p);
  omp_set_num_threads(threads);
  EXPECT_EQ(one.removed_small, 1u);
  EXPECT_EQ(one.removed_large, 1u);
  EXPECT_EQ(one.particles.size(), clean.size() - 2);
  EXPECT_GT(one.removed_volume_fraction, 0.0);
  // Same labels and same particles for one and two threads.
  EXPECT_EQ(one.labels, two.labels);
  ASSERT_EQ(one.particles.size(), two.particles.size());
  for (std::size_t i = 0; i < one.particles.size(); ++i) {
    EXPECT_EQ(one.particles.id[i], two.particles.id[i]);
    EXPECT_NEAR(one.particles.x[i], two.particles.x[i], 1e-12);
  }
  // Every kept particle's label occupies exactly its voxel count; sphericity near 1.
  std::vector<std::int64_t> count(one.markers + 1, 0);
  double mean_sphericity = 0;
  for (auto l : one.labels) ++count[std::size_t(l)];
  for (std::size_t i = 0; i < one.particles.size(); ++i) {
    EXPECT_EQ(count[std::size_t(one.particles.id[i])], one.voxel_count[i]);
    EXPECT_NEAR(one.sphericity[i], 1.0, 0.12);
    mean_sphericity += one.sphericity[i] / double(one.particles.size());
  }
  EXPECT_NEAR(mean_sphericity, 1.0, 0.03);
}

TEST(Segment, LabelsAreTheSameForOneTwoAndThreeThreads) {
  // A dense, noisy packing large enough that the flood's fronts are shared out over the threads
  // (fronts above 4096 voxels), with hollow beads for the hole fill: ties at every neck, and
  // three threads on two cores interleave the claims differently on every run.
  auto s = synthetic::pack_box({128, 128, 128}, kD, 520, 3.0, 17);
  for (std::size_t i = 0; i < s.size(); i += 7) s[i].hollow = 0.5 * s[i].r;
  synthetic::Imaging im;
  im.cnr = 3;
  const Volume v = synthetic::render(s, {128, 128, 128}, kVoxel, im);
  SegmentParams p = params();
  p.keep_labels = true;
  const int threads = omp_get_max_threads();
  std::vector<Segmentation> runs;
  for (int t : {1, 2, 3}) {
    omp_set_num_threads(t);
    runs.push_back(segment(v, p));
  }
  omp_set_num_threads(threads);
  ASSERT_GT(runs[0].particles.size(), 500u);
  for (std::size_t r = 1; r < runs.size(); ++r) {
    EXPECT_EQ(runs[0].labels, runs[r].labels) << r + 1 << " threads";
    EXPECT_EQ(runs[0].voxel_count, runs[r].voxel_count) << r + 1 << " threads";
    ASSERT_EQ(runs[0].particles.size(), runs[r].particles.size());
    for (std::size_t i = 0; i < runs[0].particles.size(); ++i) {
      EXPECT_EQ(runs[0].particles.id[i], runs[r].particles.id[i]);
      // The per-label grey sums are merged in thread order: equal to rounding.
      EXPECT_NEAR(runs[0].particles.z[i], runs[r].particles.z[i], 1e-12);
    }
  }
}

TEST(Segment, RejectsBadParameters) {
  SegmentParams p = params();
  p.particle_diameter = -1;
  p.band_voxels = -1;
  EXPECT_EQ(p.validate().size(), 2u);
  Volume v = make_volume({8, 8, 8}, 0.0);
  EXPECT_THROW(segment(v, params()), std::invalid_argument);
}

}  // namespace
}  // namespace vmst::analysis
