// Rotation axis, normalized angular displacement and the erf fit of the shear band (eq. 13)
// against synthetic torsion with known axis, z_sb and w_sb.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <stdexcept>
#include <utility>
#include <vector>

#include "vmst/analysis/kinematics.h"
#include "vmst/analysis/shear.h"
#include "vmst/analysis/synthetic.h"

namespace vmst::analysis {
namespace {

constexpr double kD = 14.0;  // particle diameter [voxels]; lengths in these tests are voxels

TEST(ErfFit, RecoversCentreAndWidthFromNoisyProfile) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 200);
  std::normal_distribution<double> noise(0, 0.05);
  const double z_sb = 87.3, w_sb = 28.0;
  std::vector<double> z, v;
  for (int i = 0; i < 3000; ++i) {
    z.push_back(u(rng));
    v.push_back(0.5 + 0.5 * std::erf((z.back() - z_sb) / w_sb) + noise(rng));
  }
  const ErfFit f = fit_erf(z, v);
  EXPECT_TRUE(f.converged);
  EXPECT_NEAR(f.z_sb, z_sb, 0.5);
  EXPECT_NEAR(f.w_sb, w_sb, 0.02 * w_sb);
  // The uncertainties are honest: the errors lie within 4 sigma, and sigma is not huge.
  EXPECT_LT(std::abs(f.z_sb - z_sb), 4 * f.sigma_z_sb);
  EXPECT_LT(std::abs(f.w_sb - w_sb), 4 * f.sigma_w_sb);
  EXPECT_LT(f.sigma_w_sb, 0.01 * w_sb);
  EXPECT_NEAR(f.rms, 0.05, 0.005);
}

// Pooled steps as the round trip pools them: a band near the lower face (z_sb = 0.6 d above
// it, the bed 10 d high), 0.5 deg steps whose v scatters by 0.4 and a 5 deg step ten times more
// precise, each bead weighted by (r step)^2 as normalized_angular_displacement gives it. The
// weighted fit recovers the band (measured: 8.38 / 35.11 against 8.40 / 35.00 voxels); the
// unweighted one is pulled by the noisy points (7.43 / 36.50), and on a real pour it slid down
// the valley where a band below the bed and a wide ramp fit them alike (the sanitizer build's
// round trip: -68 / 327 um from the tomograms against the truth's 26 / 74).
TEST(ErfFit, WeightsPoolStepsOfDifferentPrecisionAndKeepABandAtTheBoundary) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> height(0, 10 * kD), radius(kD, 8 * kD);
  std::normal_distribution<double> unit(0, 1);
  const double z_sb = 0.6 * kD, w_sb = 2.5 * kD;
  std::vector<double> z, v, weight;
  for (const auto& [step, count] : {std::pair{0.5, 1800}, std::pair{5.0, 600}}) {
    for (int i = 0; i < count; ++i) {
      const double r = radius(rng);
      z.push_back(height(rng));
      // A bead's position error of 0.1 voxel moves v by 0.1 / (r step).
      const double sd = 0.1 / (r * step * std::numbers::pi / 180);
      v.push_back(0.5 + 0.5 * std::erf((z.back() - z_sb) / w_sb) + sd * unit(rng));
      weight.push_back(std::pow(r * step * std::numbers::pi / 180, 2));
    }
  }
  const ErfFit weighted = fit_erf(z, v, weight), plain = fit_erf(z, v);
  EXPECT_NEAR(weighted.z_sb, z_sb, 0.15 * kD);
  EXPECT_NEAR(weighted.w_sb, w_sb, 0.1 * w_sb);
  EXPECT_LT(std::abs(weighted.z_sb - z_sb), 4 * weighted.sigma_z_sb);
  EXPECT_GT(std::abs(plain.z_sb - z_sb) + std::abs(plain.w_sb - w_sb), 2 * (std::abs(weighted.z_sb - z_sb) + std::abs(weighted.w_sb - w_sb)));
  std::printf("weighted z_sb %.2f w_sb %.2f, unweighted %.2f %.2f (true %.2f %.2f) [voxel]\n", weighted.z_sb,
              weighted.w_sb, plain.z_sb, plain.w_sb, z_sb, w_sb);
  // The radial profile fits each bin with the weights its points carry.
  AngularDisplacement d;
  d.z = z, d.v = v, d.weight = weight, d.r.assign(z.size(), 3 * kD);
  const ShearBandProfile profile = fit_shear_band(d, 10 * kD);
  ASSERT_EQ(profile.fit.size(), 1u);
  EXPECT_NEAR(profile.fit[0].z_sb, weighted.z_sb, 1e-9 * kD);
  EXPECT_NEAR(profile.fit[0].w_sb, weighted.w_sb, 1e-9 * kD);
  // The band fitted here is one; the quick reference run's first 0.5 deg step fitted a ramp wider
  // than its bed (z_sb -770 um, w_sb 1430 um over beads at 10-520 um), which is not.
  const auto [lowest, highest] = std::minmax_element(z.begin(), z.end());
  EXPECT_TRUE(is_band_in_bed(weighted, *lowest, *highest));
  ErfFit ramp{.z_sb = -770e-6, .w_sb = 1430e-6, .converged = true};
  EXPECT_FALSE(is_band_in_bed(ramp, 10e-6, 520e-6));
  ErfFit on_piston{.z_sb = -15e-6, .w_sb = 120e-6, .converged = true};  // centred below the lowest bead
  EXPECT_TRUE(is_band_in_bed(on_piston, 10e-6, 520e-6));
  ErfFit below{.z_sb = -200e-6, .w_sb = 120e-6, .converged = true};  // more than a width below
  EXPECT_FALSE(is_band_in_bed(below, 10e-6, 520e-6));
  on_piston.converged = false;
  EXPECT_FALSE(is_band_in_bed(on_piston, 10e-6, 520e-6));
  // Weights that are all equal change nothing; a wrong count of them is refused.
  EXPECT_NEAR(fit_erf(z, v, std::vector<double>(z.size(), 3.0)).z_sb, plain.z_sb, 1e-5 * kD);  // LM tolerance
  EXPECT_THROW(fit_erf(z, v, std::vector<double>(3, 1.0)), std::invalid_argument);
}

// Frames of a packing turned by `field`, detections with localisation noise 0.01 d.
struct Pair {
  ParticleTable a, b;
};
Pair turned(const synthetic::Torsion& field, std::uint64_t seed) {
  const auto s = synthetic::pack_cylinder(8 * kD, 10 * kD, kD, 0.5, seed);
  std::mt19937_64 rng(seed + 1);
  std::normal_distribution<double> loc(0, 0.01 * kD);
  Pair p;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double x = s[i].x + field.x0, y = s[i].y + field.y0, z = s[i].z;
    const auto q = field.apply(x, y, z);
    for (ParticleTable* t : {&p.a, &p.b})
      t->id.push_back(std::int64_t(i)), t->radius.push_back(0.5 * kD), t->material.push_back(0);
    p.a.x.push_back(x + loc(rng)), p.a.y.push_back(y + loc(rng)), p.a.z.push_back(z + loc(rng));
    p.b.x.push_back(q[0] + loc(rng)), p.b.y.push_back(q[1] + loc(rng)), p.b.z.push_back(q[2] + loc(rng));
  }
  return p;
}

LocalShearDeformation rigid_prior(double angle, double height) {
  LocalShearDeformation prior;
  prior.ring_edges = {0.0, 20 * kD};
  prior.ring_radius = {10 * kD};
  prior.z = {0.0, height};
  prior.angle = {angle, angle};
  prior.shift = {0.0, 0.0};
  prior.correlation = {1.0, 1.0};
  return prior;
}

TEST(Axis, RecoversOffsetAndTiltWithinOneVoxel) {
  // A rigid 5 deg turn (v = 1 everywhere) about an offset, tilted axis; linked with a prior
  // that turns about the image axis (0, 0), as the image-based deformation would.
  synthetic::Torsion field{5 * kDegree, -1e9, 1.0, 3.3, -2.1, 0.01, -0.006};
  const Pair p = turned(field, 31);
  const Links links = link_frames(predict(p.a, rigid_prior(5 * kDegree, 10 * kD)), p.b, LinkParams{0.5 * kD});
  ASSERT_GT(links.efficiency(), 0.99);
  const StepPairs steps[] = {{&p.a, &p.b, &links}};
  const AxisFit axis = fit_axis(steps, kD, 0.05);
  for (double z : {0.0, 10 * kD}) {
    const auto c = axis.centre(z);
    std::printf("axis at z=%.0f vx: error (%.3f, %.3f) vx\n", z, c[0] - field.x0 - field.tx * z,
                c[1] - field.y0 - field.ty * z);
    EXPECT_NEAR(c[0], field.x0 + field.tx * z, 1.0) << "z " << z;
    EXPECT_NEAR(c[1], field.y0 + field.ty * z, 1.0) << "z " << z;
  }
  ASSERT_GE(axis.z.size(), 8u);  // the per-height centres follow the tilted axis too
  for (std::size_t k = 0; k < axis.z.size(); ++k) {
    EXPECT_NEAR(axis.x[k], field.x0 + field.tx * axis.z[k], 1.0);
    EXPECT_NEAR(axis.y[k], field.y0 + field.ty * axis.z[k], 1.0);
  }
}

TEST(ShearBand, ErfFitOfTrackedDisplacementsRecoversTheBand) {
  const double z_sb = 4.3 * kD, w_sb = 2.0 * kD;
  synthetic::Torsion field{5 * kDegree, z_sb, w_sb, 0.0, 0.0, 0.0, 0.0};
  const Pair p = turned(field, 41);
  // Link with the exact prior, then normalize between the pistons (0 and 5 deg).
  LocalShearDeformation prior;
  prior.ring_edges = {0.0, 20 * kD};
  prior.ring_radius = {10 * kD};
  for (double z = 0; z <= 10 * kD; z += 0.25 * kD) {
    prior.z.push_back(z);
    prior.angle.push_back(5 * kDegree * field.v(z));
    prior.shift.push_back(0.0);
    prior.correlation.push_back(1.0);
  }
  const Links links = link_frames(predict(p.a, prior), p.b, LinkParams{0.5 * kD});
  ASSERT_GT(links.efficiency(), 0.99);
  AxisFit axis;  // the true axis: this test is about the band
  const AngularDisplacement d = normalized_angular_displacement(p.a, p.b, links, axis, 0.0, 5 * kDegree);
  // Outer half of the cell: displacements are well resolved there.
  std::vector<double> z, v;
  for (std::size_t i = 0; i < d.r.size(); ++i)
    if (d.r[i] > 4 * kD) z.push_back(d.z[i]), v.push_back(d.v[i]);
  const ErfFit f = fit_erf(z, v);
  std::printf("band from tracks: z_sb error %.3f vx (sigma %.3f), w_sb error %.2f %% (sigma %.2f %%)\n",
              f.z_sb - z_sb, f.sigma_z_sb, 100 * (f.w_sb / w_sb - 1), 100 * f.sigma_w_sb / w_sb);
  EXPECT_NEAR(f.z_sb, z_sb, 0.5);
  EXPECT_NEAR(f.w_sb, w_sb, 0.02 * w_sb);
  const ShearBandProfile band = fit_shear_band(d, 2 * kD);
  ASSERT_GE(band.r.size(), 3u);
  for (std::size_t k = 0; k < band.r.size(); ++k) {
    if (band.r[k] < 4 * kD) continue;
    EXPECT_NEAR(band.fit[k].z_sb, z_sb, 0.5) << "r " << band.r[k];
    EXPECT_NEAR(band.fit[k].w_sb, w_sb, 0.02 * w_sb) << "r " << band.r[k];
  }
}

}  // namespace
}  // namespace vmst::analysis
