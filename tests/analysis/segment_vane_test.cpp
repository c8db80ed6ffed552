// Beads between the vanes of a piston. A vane is a plate standing on the piston face into the
// sample; brighter than the threshold it would be segmented as beads, fainter it is background
// in the binary but not the pores' grey, and its blur pulls the grey-weighted centre of a bead
// beside it towards it. Giving the vanes sets their voxels aside as the piston's are.
#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include "vmst/analysis/filter.h"
#include "vmst/analysis/segment.h"
#include "vmst/analysis/synthetic.h"
#include "vmst/analysis/truth.h"

namespace vmst::analysis {
namespace {

constexpr double kVoxel = 2.2e-6, kD = 14.0;
constexpr std::size_t kN = 96, kNz = 44;
constexpr double kFace = 6.0;                          // lower piston face [voxels]
constexpr double kAxis = 47.6;                         // vane axis x = y [voxels]
constexpr int kVanes = 4;
constexpr double kHeight = 11.0, kThickness = 5.0;     // [voxels]
constexpr double kAngle = 0.3;                         // first vane from +x [rad]

// Is the point (x, y, z) [voxels] in the piston body or on a vane?
bool is_piston(double x, double y, double z) {
  if (z < kFace) return true;
  if (z > kFace + kHeight) return false;
  for (int k = 0; k < kVanes; ++k) {
    const double phi = kAngle + 2 * std::numbers::pi * k / kVanes;
    const double u = x - kAxis, w = y - kAxis;
    const double along = std::cos(phi) * u + std::sin(phi) * w, across = -std::sin(phi) * u + std::cos(phi) * w;
    if (along >= 0 && std::abs(across) <= 0.5 * kThickness) return true;
  }
  return false;
}

struct VaneBed {
  std::vector<synthetic::Sphere> spheres;
  std::vector<std::array<double, 2>> normal;  // per sphere beside a vane: unit normal from the vane in x, y; else 0
  Volume volume;
};

// Beads resting on the face, each beside a vane at 0.4 voxel from its side (three per vane, on
// both sides), and a second layer above the vanes' tops.
VaneBed vane_bed(double piston) {
  VaneBed b;
  const double z_rest = kFace + 0.5 * kD + 0.01;
  for (int vane = 0; vane < kVanes; ++vane) {
    const double phi = kAngle + 2 * std::numbers::pi * vane / kVanes;
    for (const auto& [along, side] : {std::pair{12.3, 1}, std::pair{33.0, 1}, std::pair{26.0, -1}}) {
        const double off = side * (0.5 * kThickness + 0.5 * kD + 0.4);
        const double nx = -std::sin(phi) * side, ny = std::cos(phi) * side;
        b.spheres.push_back({kAxis + std::cos(phi) * along + nx * std::abs(off),
                             kAxis + std::sin(phi) * along + ny * std::abs(off), z_rest, 0.5 * kD});
        b.normal.push_back({nx, ny});
      }
  }
  for (double x : {20.3, 47.1, 74.2})
    for (double y : {21.8, 48.4, 73.9}) {
      b.spheres.push_back({x, y, kFace + kHeight + 0.5 * kD + 3.3, 0.5 * kD});
      b.normal.push_back({0, 0});
    }
  for (std::size_t i = 0; i < b.spheres.size(); ++i)  // the layout itself: beads apart
    for (std::size_t j = 0; j < i; ++j) {
      const auto &p = b.spheres[i], &q = b.spheres[j];
      EXPECT_GE(std::hypot(p.x - q.x, p.y - q.y, p.z - q.z), kD) << i << " " << j;
    }
  synthetic::Imaging sharp;
  sharp.background = 0, sharp.foreground = 1, sharp.psf_sigma = 0, sharp.cnr = 0;
  b.volume = synthetic::render(b.spheres, {kN, kN, kNz}, kVoxel, sharp);
  // The piston's partial volume, 4 x 4 x 4 samples per voxel.
  for (std::size_t k = 0; k < std::size_t(kFace + kHeight) + 2; ++k)
    for (std::size_t j = 0; j < kN; ++j)
      for (std::size_t i = 0; i < kN; ++i) {
        int inside = 0;
        for (int a = 0; a < 4; ++a)
          for (int c = 0; c < 4; ++c)
            for (int e = 0; e < 4; ++e)
              inside += is_piston(double(i) - 0.375 + 0.25 * a, double(j) - 0.375 + 0.25 * c,
                                  double(k) - 0.375 + 0.25 * e);
        float& v = b.volume.data[b.volume.index(i, j, k)];
        v = std::min(1.0f, v + float(piston * inside / 64.0));
      }
  gaussian_blur(b.volume, 1.0);
  std::mt19937_64 rng(23);
  std::normal_distribution<float> noise(0.0f, 1.0f / 8.0f);
  for (auto& x : b.volume.data) x += noise(rng);
  return b;
}

SegmentParams params(bool with_vanes) {
  SegmentParams p;
  p.particle_diameter = kD * kVoxel;
  p.psf_sigma = kVoxel;
  p.background = 0;
  p.sample_z_min = kFace * kVoxel;
  p.container_x = p.container_y = kAxis * kVoxel;
  if (with_vanes) {
    p.vane_count = kVanes;
    p.vane_height = kHeight * kVoxel, p.vane_thickness = kThickness * kVoxel;
    p.lower_vane_angle = kAngle;
  }
  return p;
}

struct Outcome {
  DetectionScore score;
  double towards_vane = 0;  // mean centre error along the normal from the vane [voxels]
  double rms_across = 0;    // RMS of that error [voxels]
  double others_z = 0;      // mean z error of the beads above the vanes [voxels]
};

Outcome outcome(const VaneBed& b, const SegmentParams& p) {
  const Segmentation seg = segment(b.volume, p);
  Outcome o;
  o.score = score_detection(synthetic::to_table(b.spheres, kVoxel), seg.particles, 0.5 * kD * kVoxel);
  std::size_t beside = 0, above = 0;
  for (std::size_t f = 0; f < seg.particles.size(); ++f) {
    const std::int64_t t = o.score.truth_id[f];
    if (t < 0) continue;
    const auto& s = b.spheres[std::size_t(t)];
    const auto& n = b.normal[std::size_t(t)];
    if (n[0] == 0 && n[1] == 0) {
      o.others_z += seg.particles.z[f] / kVoxel - s.z, ++above;
      continue;
    }
    const double e = (seg.particles.x[f] / kVoxel - s.x) * n[0] + (seg.particles.y[f] / kVoxel - s.y) * n[1];
    o.towards_vane += e, o.rms_across += e * e, ++beside;
  }
  o.towards_vane /= double(std::max<std::size_t>(1, beside));
  o.rms_across = std::sqrt(o.rms_across / double(std::max<std::size_t>(1, beside)));
  o.others_z /= double(std::max<std::size_t>(1, above));
  return o;
}

TEST(SegmentVanes, NoParticleOnAVaneAndBeadsBesideOneAreCentred) {
  // PEEK-like vanes (fainter than the threshold) and bright ones (above it, e.g. metal).
  for (double piston : {0.3, 0.8}) {
    const VaneBed b = vane_bed(piston);
    const Outcome with = outcome(b, params(true));
    const Outcome without = outcome(b, params(false));
    std::printf("vane grey %.1f: found %zu of %zu (precision %.3f) with the vanes given, %zu without (precision "
                "%.3f); error towards the vane %.3f vx (rms %.3f) with, %.3f without; beads above z %.3f\n",
                piston, with.score.found, b.spheres.size(), with.score.precision, without.score.found,
                without.score.precision, with.towards_vane, with.rms_across, without.towards_vane, with.others_z);
    EXPECT_EQ(with.score.matched, b.spheres.size()) << "vane grey " << piston;
    EXPECT_EQ(with.score.found, b.spheres.size()) << "vane grey " << piston;  // no false particle
    EXPECT_LE(std::abs(with.towards_vane), 0.05) << "vane grey " << piston;
    EXPECT_LE(with.rms_across, 0.15) << "vane grey " << piston;
    EXPECT_LE(std::abs(with.others_z), 0.05) << "vane grey " << piston;
    // The failure the vanes prevent: beads beside one are pulled towards it.
    EXPECT_LT(without.towards_vane, -0.1) << "vane grey " << piston;
  }
}

TEST(SegmentVanes, BrightVanesAreFalseParticlesWhenNotGiven) {
  // The failure the vane mask prevents: without it, vanes above the threshold are foreground.
  const VaneBed b = vane_bed(0.8);
  const Outcome without = outcome(b, params(false));
  EXPECT_LT(without.score.precision, 0.999);
}

TEST(SegmentVanes, RejectsVanesWithoutSize) {
  SegmentParams p = params(true);
  p.vane_height = 0;
  EXPECT_EQ(p.validate().size(), 1u);
  p = params(true);
  p.vane_count = -1;
  EXPECT_EQ(p.validate().size(), 1u);
}

}  // namespace
}  // namespace vmst::analysis
