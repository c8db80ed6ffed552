// Segmentation of rendered, blurred, noisy packings against their ground truth (issue 5):
// ~14 voxels per diameter, CNR 3 and 8, loose and dense packings.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "vmst/analysis/segment.h"
#include "vmst/analysis/synthetic.h"
#include "vmst/analysis/truth.h"

namespace vmst::analysis {
namespace {

constexpr double kVoxel = 2.2e-6;   // [m]
constexpr double kDiameter = 14.0;  // [voxels]

SegmentParams params_for(double psf_voxels) {
  SegmentParams p;
  p.particle_diameter = kDiameter * kVoxel;
  p.psf_sigma = psf_voxels * kVoxel;
  return p;
}

struct Case {
  const char* name;
  double phi;
  double cnr;
  std::uint64_t seed;
};

class SegmentPacking : public ::testing::TestWithParam<Case> {};

TEST_P(SegmentPacking, MeetsDetectionAndCentreThresholds) {
  const Case c = GetParam();
  const std::array<std::size_t, 3> dims{128, 128, 128};
  const double margin = 3.0;
  const double usable = (dims[0] - 1 - 2 * margin);
  const int count = int(c.phi * usable * usable * usable / (std::numbers::pi / 6 * std::pow(kDiameter, 3)));
  const auto spheres = synthetic::pack_box({128, 128, 128}, kDiameter, count, margin, c.seed);
  synthetic::Imaging im;
  im.cnr = c.cnr;
  im.seed = c.seed + 100;
  const Volume v = synthetic::render(spheres, dims, kVoxel, im);
  const ParticleTable truth = synthetic::to_table(spheres, kVoxel);

  const Segmentation seg = segment(v, params_for(im.psf_sigma));
  const DetectionScore s = score_detection(truth, seg.particles, 0.5 * kDiameter * kVoxel);
  RecordProperty("particles", int(truth.size()));
  std::printf(
      "%s: N=%zu found=%zu recall=%.5f precision=%.5f rms=(%.3f %.3f %.3f) bias=(%.4f %.4f %.4f) vx "
      "d_bias=%.3f vx V_bias=%.4f bg=%.4f fg=%.4f thr=%.4f\n",
      c.name, s.truth, s.found, s.recall, s.precision, s.rms[0] / kVoxel, s.rms[1] / kVoxel,
      s.rms[2] / kVoxel, s.bias[0] / kVoxel, s.bias[1] / kVoxel, s.bias[2] / kVoxel, s.diameter_bias / kVoxel,
      s.volume_bias, seg.background, seg.foreground, seg.threshold);
  EXPECT_GE(s.recall, 0.999);
  EXPECT_GE(s.precision, 0.999);
  for (int a = 0; a < 3; ++a) {
    EXPECT_LE(s.rms[a] / kVoxel, 0.15) << "axis " << a;
    EXPECT_LE(std::abs(s.bias[a]) / kVoxel, 0.02) << "axis " << a;
  }
  EXPECT_LE(std::abs(s.diameter_bias) / kVoxel, 0.2);
}

INSTANTIATE_TEST_SUITE_P(Packings, SegmentPacking,
                         ::testing::Values(Case{"loose_cnr8", 0.30, 8.0, 11},
                                           Case{"loose_cnr3", 0.30, 3.0, 12},
                                           Case{"dense_cnr8", 0.50, 8.0, 13},
                                           Case{"dense_cnr3", 0.50, 3.0, 14}),
                         [](const ::testing::TestParamInfo<Case>& p) { return std::string(p.param.name); });

}  // namespace
}  // namespace vmst::analysis
