// Beads between the vanes of a piston. A vane is a plate standing on the piston face into the
// sample; brighter than the threshold it would be segmented as beads, fainter it is background
// in the binary but not the pores' grey, and its blur pulls the grey-weighted centre of a bead
// beside it towards it. Giving the vanes sets their voxels aside as the piston's are. The vanes'
// outline (inner end, tip, a pointed tip) is the DEM cell's: beads in front of a tip and beside
// its point are sample.
#include <gtest/gtest.h>

#include <limits>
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

// A vane's outline in its frame [voxels] (as SegmentParams describes it): plates from the axis
// on, or a vane from `inner` to `tip` whose half width narrows to zero over the last `point`.
struct Outline {
  double inner = 0, tip = std::numeric_limits<double>::infinity(), point = 0;
};
constexpr Outline kPointed{.inner = kThickness, .tip = 26.0, .point = 0.5 * kThickness};

// Is the point (x, y, z) [voxels] in the piston body or on a vane?
bool is_piston(double x, double y, double z, const Outline& o) {
  if (z < kFace) return true;
  if (z > kFace + kHeight) return false;
  for (int k = 0; k < kVanes; ++k) {
    const double phi = kAngle + 2 * std::numbers::pi * k / kVanes;
    const double u = x - kAxis, w = y - kAxis;
    const double along = std::cos(phi) * u + std::sin(phi) * w, across = -std::sin(phi) * u + std::cos(phi) * w;
    const double half = o.point > 0 ? 0.5 * kThickness * std::min(1.0, (o.tip - along) / o.point) : 0.5 * kThickness;
    if (along >= o.inner && along <= o.tip && std::abs(across) <= half) return true;
  }
  return false;
}

struct VaneBed {
  std::vector<synthetic::Sphere> spheres;
  std::vector<std::array<double, 2>> normal;  // per sphere beside a vane: unit normal from the vane in x, y; else 0
  Volume volume;
};

// Beads resting on the face, each 0.4 voxel from a vane, and a second layer above the vanes'
// tops. Plates: three per vane beside it, on both sides. A pointed outline: one beside each
// vane's body, and in front of the tip's edge (even vanes) or beside a face of its point (odd).
VaneBed vane_bed(double piston, const Outline& outline) {
  VaneBed b;
  const double z_rest = kFace + 0.5 * kD + 0.01, half = 0.5 * kThickness;
  const bool is_pointed = outline.point > 0;
  for (int vane = 0; vane < kVanes; ++vane) {
    const double phi = kAngle + 2 * std::numbers::pi * vane / kVanes, c = std::cos(phi), s = std::sin(phi);
    // At (along, across) in the vane's frame, pushed off the surface point by n (vane frame).
    auto add = [&](double along, double across, double n_along, double n_across) {
      const double reach = 0.5 * kD + 0.4;
      const double nx = c * n_along - s * n_across, ny = s * n_along + c * n_across;
      b.spheres.push_back({kAxis + c * along - s * across + nx * reach, kAxis + s * along + c * across + ny * reach,
                           z_rest, 0.5 * kD});
      b.normal.push_back({nx, ny});
    };
    if (!is_pointed) {
      for (const auto& [along, side] : {std::pair{12.3, 1.0}, std::pair{33.0, 1.0}, std::pair{26.0, -1.0}})
        add(along, side * half, 0, side);
      continue;
    }
    add(14.0, -half, 0, -1);
    const double edge = std::hypot(half, outline.point);  // the point's face normal is (half, point) / edge
    if (vane % 2 == 0)
      add(outline.tip, 0, 1, 0);
    else
      add(outline.tip - 0.5 * outline.point, 0.5 * half, half / edge, outline.point / edge);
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
                                  double(k) - 0.375 + 0.25 * e, outline);
        float& v = b.volume.data[b.volume.index(i, j, k)];
        v = std::min(1.0f, v + float(piston * inside / 64.0));
      }
  gaussian_blur(b.volume, 1.0);
  std::mt19937_64 rng(23);
  std::normal_distribution<float> noise(0.0f, 1.0f / 8.0f);
  for (auto& x : b.volume.data) x += noise(rng);
  return b;
}

SegmentParams params(bool with_vanes, const Outline& outline = {}) {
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
    p.vane_inner_radius = outline.inner * kVoxel, p.vane_tip_radius = outline.tip * kVoxel;
    p.vane_point_length = outline.point * kVoxel;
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
    const VaneBed b = vane_bed(piston, {});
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
  const VaneBed b = vane_bed(0.8, {});
  const Outcome without = outcome(b, params(false));
  EXPECT_LT(without.score.precision, 0.999);
}

TEST(SegmentVanes, BeadsAtAPointedTipAreFoundAndCentredWithTheOutlineGiven) {
  // The DEM cell's vanes stop short of the wall in an edge: a mask of plates out to the wall
  // (what the scene drew before session 6) sets aside part of the beads in front of the tips.
  for (double piston : {0.3, 0.8}) {
    const VaneBed b = vane_bed(piston, kPointed);
    const Outcome with = outcome(b, params(true, kPointed));
    const Outcome plates = outcome(b, params(true));
    std::printf("pointed vanes, grey %.1f: found %zu of %zu (precision %.3f) with the outline, %zu matched with "
                "plates to the wall; error towards the vane %.3f vx (rms %.3f) with the outline, %.3f (rms %.3f) "
                "with plates\n",
                piston, with.score.found, b.spheres.size(), with.score.precision, plates.score.matched,
                with.towards_vane, with.rms_across, plates.towards_vane, plates.rms_across);
    EXPECT_EQ(with.score.matched, b.spheres.size()) << "vane grey " << piston;
    EXPECT_EQ(with.score.found, b.spheres.size()) << "vane grey " << piston;
    EXPECT_LE(std::abs(with.towards_vane), 0.05) << "vane grey " << piston;
    EXPECT_LE(with.rms_across, 0.15) << "vane grey " << piston;
    EXPECT_LE(std::abs(with.others_z), 0.05) << "vane grey " << piston;
    // The failure the outline prevents: plates out to the wall cut into the beads in front of
    // the tips and push their centres off (measured: rms 0.29-0.32 voxel).
    EXPECT_GT(plates.rms_across, 0.2) << "vane grey " << piston;
  }
}

TEST(SegmentVanes, RejectsVanesWithoutSize) {
  SegmentParams p = params(true);
  p.vane_height = 0;
  EXPECT_EQ(p.validate().size(), 1u);
  p = params(true);
  p.vane_count = -1;
  EXPECT_EQ(p.validate().size(), 1u);
  p = params(true, kPointed);
  p.vane_point_length = p.vane_tip_radius;  // longer than the vane
  EXPECT_EQ(p.validate().size(), 1u);
}

}  // namespace
}  // namespace vmst::analysis
