// Segmentation of what real tomograms of the cell hold beyond the beads: the capillary wall the
// beads touch (the container), and beads smaller than the nominal diameter next to larger ones
// (the mask of the smallest). Each test also shows the failure the parameter prevents.
#include <gtest/gtest.h>

#include <random>

#include "vmst/analysis/segment.h"
#include "vmst/analysis/synthetic.h"
#include "vmst/analysis/truth.h"

namespace vmst::analysis {
namespace {

constexpr double kVoxel = 2.2e-6, kD = 14.0;

// Beads (contrast 1 over background 0) in a capillary of inner radius `inner` voxels whose wall
// (2.5 voxels thick) attenuates 0.6 of a bead, as borosilicate against soda-lime glass; blurred
// by 1 voxel and given noise at a contrast-to-noise ratio of 8.
struct Capillary {
  std::vector<synthetic::Sphere> spheres;
  Volume volume;
  double centre = 0, inner = 0;  // [voxels]
};

Capillary capillary_packing() {
  Capillary c;
  const std::size_t n = 96, nz = 64;
  c.centre = 0.5 * double(n - 1), c.inner = 40;
  c.spheres = synthetic::pack_cylinder(c.inner, double(nz), kD, 0.5, 17);
  for (auto& s : c.spheres) s.x += c.centre, s.y += c.centre;
  synthetic::Imaging sharp;
  sharp.background = 0, sharp.foreground = 1, sharp.psf_sigma = 0, sharp.cnr = 0;
  c.volume = synthetic::render(c.spheres, {n, n, nz}, kVoxel, sharp);
  constexpr int kSub = 6;
  for (std::size_t j = 0; j < n; ++j)
    for (std::size_t i = 0; i < n; ++i) {
      int inside = 0;
      for (int a = 0; a < kSub; ++a)
        for (int b = 0; b < kSub; ++b) {
          const double r = std::hypot(double(i) + (a + 0.5) / kSub - 0.5 - c.centre,
                                      double(j) + (b + 0.5) / kSub - 0.5 - c.centre);
          inside += r >= c.inner && r < c.inner + 2.5;
        }
      for (std::size_t k = 0; k < nz; ++k) c.volume.data[c.volume.index(i, j, k)] += 0.6f * float(inside) / (kSub * kSub);
    }
  gaussian_blur(c.volume, 1.0);
  std::mt19937_64 rng(5);
  std::normal_distribution<float> noise(0.0f, 1.0f / 8.0f);
  for (auto& x : c.volume.data) x += noise(rng);
  return c;
}

SegmentParams params() {
  SegmentParams p;
  p.particle_diameter = kD * kVoxel;
  p.psf_sigma = kVoxel;
  return p;
}

TEST(SegmentContainer, BeadsTouchingTheWallAreFoundWholeAndCentred) {
  const Capillary c = capillary_packing();
  const ParticleTable truth = synthetic::to_table(c.spheres, kVoxel);
  std::size_t at_wall = 0;
  for (const auto& s : c.spheres) at_wall += std::hypot(s.x - c.centre, s.y - c.centre) + s.r > c.inner - 0.5;
  ASSERT_GT(at_wall, c.spheres.size() / 4);  // the case at issue: many beads touch the wall

  SegmentParams p = params();
  p.container_radius = c.inner * kVoxel;
  p.container_x = p.container_y = c.centre * kVoxel;
  const DetectionScore with = score_detection(truth, segment(c.volume, p).particles, 0.5 * kD * kVoxel);
  EXPECT_EQ(with.matched, truth.size());
  EXPECT_EQ(with.found, truth.size());
  for (int a = 0; a < 3; ++a) {
    EXPECT_LE(with.rms[a] / kVoxel, 0.15) << "axis " << a;
    EXPECT_LE(std::abs(with.bias[a]) / kVoxel, 0.05) << "axis " << a;
  }
  EXPECT_LE(std::abs(with.diameter_bias) / kVoxel, 0.2);

  // Without the container the wall binarizes with the beads it touches.
  const DetectionScore without = score_detection(truth, segment(c.volume, params()).particles, 0.5 * kD * kVoxel);
  std::printf("with the container: recall %.4f precision %.4f rms %.3f %.3f %.3f vx; without: recall %.4f "
              "precision %.4f rms %.3f %.3f %.3f vx\n",
              with.recall, with.precision, with.rms[0] / kVoxel, with.rms[1] / kVoxel, with.rms[2] / kVoxel,
              without.recall, without.precision, without.rms[0] / kVoxel, without.rms[1] / kVoxel,
              without.rms[2] / kVoxel);
  EXPECT_TRUE(without.recall < 0.99 || without.precision < 0.99 || without.rms[0] > 0.3 * kVoxel);
}

TEST(SegmentContainer, MaskOfTheSmallestBeadsKeepsThemApartFromLargerNeighbours) {
  // One bead in three is 10 voxels across among beads of 14, packed in contact.
  constexpr double kSmall = 10.0;
  auto s = synthetic::pack_box({80, 80, 80}, kD, 190, 2.0, 23);
  for (std::size_t i = 0; i < s.size(); i += 3) s[i].r = 0.5 * kSmall;
  synthetic::relax(s, kD, 0.005, [](synthetic::Sphere& q) {
    q.x = std::clamp(q.x, q.r + 1, 79 - q.r - 1);
    q.y = std::clamp(q.y, q.r + 1, 79 - q.r - 1);
    q.z = std::clamp(q.z, q.r + 1, 79 - q.r - 1);
  });
  synthetic::Imaging im;
  im.cnr = 8;
  const Volume v = synthetic::render(s, {80, 80, 80}, kVoxel, im);
  const ParticleTable truth = synthetic::to_table(s, kVoxel);

  SegmentParams p = params();
  p.mask_diameter = kSmall * kVoxel;
  const DetectionScore small_mask = score_detection(truth, segment(v, p).particles, 0.5 * kSmall * kVoxel);
  EXPECT_EQ(small_mask.matched, truth.size());
  EXPECT_EQ(small_mask.found, truth.size());
  for (int a = 0; a < 3; ++a) EXPECT_LE(small_mask.rms[a] / kVoxel, 0.15) << "axis " << a;

  // The nominal mask is wider than the small beads: some merge into a larger neighbour.
  const DetectionScore nominal = score_detection(truth, segment(v, params()).particles, 0.5 * kSmall * kVoxel);
  std::printf("mask of the smallest: recall %.4f precision %.4f; nominal mask: recall %.4f precision %.4f\n",
              small_mask.recall, small_mask.precision, nominal.recall, nominal.precision);
  EXPECT_LT(nominal.recall, 0.99);
}

TEST(SegmentContainer, PolydisperseBeadsAreFoundOnceEach) {
  // Diameters 8-19 voxels (17.5-42.5 um at 2.2 um, the DEM's range for x10/x50/x90 =
  // 20/30/40 um), mask of the smallest: the largest beads are far wider than the mask, and
  // their flat correlation must still give one marker each.
  auto s = synthetic::pack_box({96, 96, 96}, kD, 200, 2.0, 31);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> diameter(8.0, 19.0);
  for (auto& q : s) q.r = 0.5 * diameter(rng);
  synthetic::relax(s, 19.0, 0.005, [](synthetic::Sphere& q) {
    q.x = std::clamp(q.x, q.r + 1, 95 - q.r - 1);
    q.y = std::clamp(q.y, q.r + 1, 95 - q.r - 1);
    q.z = std::clamp(q.z, q.r + 1, 95 - q.r - 1);
  });
  synthetic::Imaging im;
  im.cnr = 8;
  const Volume v = synthetic::render(s, {96, 96, 96}, kVoxel, im);
  SegmentParams p = params();
  p.mask_diameter = 8.0 * kVoxel;
  p.min_diameter = 0.4;
  const DetectionScore score = score_detection(synthetic::to_table(s, kVoxel), segment(v, p).particles, 4.0 * kVoxel);
  std::printf("polydisperse: truth %zu found %zu matched %zu rms %.3f %.3f %.3f vx\n", score.truth, score.found,
              score.matched, score.rms[0] / kVoxel, score.rms[1] / kVoxel, score.rms[2] / kVoxel);
  // Every bead once. The hard one is a bead of 8 voxels in contact with one of 18.8: a bump on
  // the larger bead's flank with no correlation maximum of its own, found by its maximum of the
  // distance map (before the map's maxima were candidates it flooded into its neighbour: 199
  // of 200). Before the inscribed-ball rule a large bead peaked twice and was split (centre
  // RMS 0.18).
  EXPECT_EQ(score.matched, s.size());
  EXPECT_EQ(score.found, s.size());
  for (int a = 0; a < 3; ++a) EXPECT_LE(score.rms[a] / kVoxel, 0.15) << "axis " << a;
}

TEST(SegmentContainer, LargestBeadsAreNotSplitByTheSmallMask) {
  // Beads of 19 voxels (42.5 um) with the mask of the smallest bead of the range (8 voxels) at
  // contrast-to-noise 3: the mask fits anywhere inside a bead, so the correlation is a noisy
  // plateau with maxima all over it. A maximum joined to a stronger one by a chord that stays
  // inside the particle is the same particle; without that rule beads were split in two (the
  // false positives and the worst centre errors of short.yaml's quick preset).
  constexpr double kLarge = 19.0;
  auto s = synthetic::pack_box({96, 96, 96}, kLarge, 70, 2.0, 41);
  synthetic::Imaging im;
  im.cnr = 3;
  im.psf_sigma = 0.8;
  const Volume v = synthetic::render(s, {96, 96, 96}, kVoxel, im);
  SegmentParams p = params();
  p.particle_diameter = 14.0 * kVoxel;
  p.mask_diameter = 8.0 * kVoxel;
  p.psf_sigma = 0.8 * kVoxel;
  p.min_diameter = 0.4;
  const DetectionScore score = score_detection(synthetic::to_table(s, kVoxel), segment(v, p).particles, 4.0 * kVoxel);
  std::printf("largest beads: truth %zu found %zu matched %zu rms %.3f %.3f %.3f vx\n", score.truth, score.found,
              score.matched, score.rms[0] / kVoxel, score.rms[1] / kVoxel, score.rms[2] / kVoxel);
  EXPECT_EQ(score.matched, s.size());
  EXPECT_EQ(score.found, s.size());
  for (int a = 0; a < 3; ++a) EXPECT_LE(score.rms[a] / kVoxel, 0.15) << "axis " << a;
}

TEST(SegmentContainer, RejectsBadMaskAndContainer) {
  SegmentParams p = params();
  p.mask_diameter = -1e-6;
  p.container_radius = -1;
  EXPECT_EQ(p.validate().size(), 2u);
  p = params();
  p.foreground = 1.0;  // a foreground without a background
  EXPECT_EQ(p.validate().size(), 1u);
  p.background = 0.0;
  EXPECT_TRUE(p.validate().empty());
}

}  // namespace
}  // namespace vmst::analysis
