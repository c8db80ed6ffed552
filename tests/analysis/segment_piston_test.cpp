// Beads resting on a piston face. The piston (PEEK) is fainter than the beads, so it is
// background in the binary, but its grey is not the pores' (air): in the grey tail around each
// bead and in the blur at the face it adds weight below the beads resting on it, and their
// grey-weighted centres sink. Giving the faces as the sample's z range sets the pistons aside
// as the container's outside is.
#include <gtest/gtest.h>

#include <random>

#include "vmst/analysis/filter.h"
#include "vmst/analysis/segment.h"
#include "vmst/analysis/synthetic.h"
#include "vmst/analysis/truth.h"

namespace vmst::analysis {
namespace {

constexpr double kVoxel = 2.2e-6, kD = 14.0;

// A piston face at z = 8 voxels (its body below), of grey `piston` (beads 1, air 0): a layer of
// beads resting on it and a second layer on top of the first, blurred by 1 voxel, noise at a
// contrast-to-noise ratio of 8.
struct PistonBed {
  std::vector<synthetic::Sphere> spheres;
  Volume volume;
  std::size_t resting = 0;  // the first `resting` spheres touch the face
};

constexpr double kFace = 8.0;  // [voxels]

PistonBed piston_bed(double piston) {
  PistonBed b;
  const std::size_t n = 72, nz = 48;
  for (int layer = 0; layer < 2; ++layer)
    for (int a = 0; a < 4; ++a)
      for (int c = 0; c < 4; ++c) {
        // Off the voxel grid by fractions, so the sub-voxel errors do not cancel by symmetry.
        const double x = 10.3 + 16.0 * a + (layer ? 8.0 : 0.0), y = 10.7 + 16.0 * c + (layer ? 8.0 : 0.0);
        if (x > double(n) - 9 || y > double(n) - 9) continue;
        const double z = layer ? kFace + 0.5 * kD + 11.0 : kFace + 0.5 * kD + 0.01;
        b.spheres.push_back({x, y, z, 0.5 * kD});
      }
  for (const auto& s : b.spheres) b.resting += s.z < kFace + 0.5 * kD + 1;
  synthetic::Imaging sharp;
  sharp.background = 0, sharp.foreground = 1, sharp.psf_sigma = 0, sharp.cnr = 0;
  b.volume = synthetic::render(b.spheres, {n, n, nz}, kVoxel, sharp);
  for (std::size_t k = 0; k < nz; ++k) {
    // Partial volume of the slab z < kFace in the voxel [k - 0.5, k + 0.5).
    const float occ = float(std::clamp(kFace - (double(k) - 0.5), 0.0, 1.0));
    for (std::size_t j = 0; j < n; ++j)
      for (std::size_t i = 0; i < n; ++i) {
        float& v = b.volume.data[b.volume.index(i, j, k)];
        v = std::min(1.0f, v + float(piston) * occ);
      }
  }
  gaussian_blur(b.volume, 1.0);
  std::mt19937_64 rng(11);
  std::normal_distribution<float> noise(0.0f, 1.0f / 8.0f);
  for (auto& x : b.volume.data) x += noise(rng);
  return b;
}

// Mean z error [voxels] of the resting beads and of the others, and how many were matched.
struct Bias {
  double resting = 0, others = 0;
  std::size_t matched = 0, found = 0;
};

Bias z_bias(const PistonBed& b, const SegmentParams& p) {
  const Segmentation seg = segment(b.volume, p);
  const ParticleTable truth = synthetic::to_table(b.spheres, kVoxel);
  const DetectionScore score = score_detection(truth, seg.particles, 0.5 * kD * kVoxel);
  Bias bias;
  bias.matched = score.matched, bias.found = score.found;
  std::size_t rest = 0, other = 0;
  for (std::size_t f = 0; f < seg.particles.size(); ++f) {
    const std::int64_t t = score.truth_id[f];
    if (t < 0) continue;
    const double dz = seg.particles.z[f] / kVoxel - b.spheres[std::size_t(t)].z;
    if (std::size_t(t) < b.resting)
      bias.resting += dz, ++rest;
    else
      bias.others += dz, ++other;
  }
  bias.resting /= double(std::max<std::size_t>(1, rest));
  bias.others /= double(std::max<std::size_t>(1, other));
  return bias;
}

SegmentParams params() {
  SegmentParams p;
  p.particle_diameter = kD * kVoxel;
  p.psf_sigma = kVoxel;
  p.background = 0;  // tomograms in attenuation units: the pores hold air
  return p;
}

TEST(SegmentPiston, BeadsRestingOnThePistonAreCentredWhenTheFaceIsGiven) {
  for (double piston : {0.1, 0.3}) {
    const PistonBed b = piston_bed(piston);
    ASSERT_GE(b.resting, 16u);
    const Bias without = z_bias(b, params());
    SegmentParams p = params();
    p.sample_z_min = kFace * kVoxel;
    const Bias with = z_bias(b, p);
    std::printf("piston grey %.1f: resting beads' z bias %.3f vx without the face, %.3f vx with it (others %.3f, "
                "%.3f)\n",
                piston, without.resting, with.resting, without.others, with.others);
    EXPECT_EQ(with.matched, b.spheres.size());
    EXPECT_EQ(with.found, b.spheres.size());
    EXPECT_LE(std::abs(with.resting), 0.03) << "piston grey " << piston;
    EXPECT_LE(std::abs(with.others), 0.03) << "piston grey " << piston;
    // The failure the face prevents: the resting beads sink.
    EXPECT_LT(without.resting, -0.05) << "piston grey " << piston;
  }
}

TEST(SegmentPiston, RejectsAnEmptySampleRange) {
  SegmentParams p = params();
  p.sample_z_min = 2e-5;
  p.sample_z_max = 1e-5;
  EXPECT_EQ(p.validate().size(), 1u);
}

}  // namespace
}  // namespace vmst::analysis
