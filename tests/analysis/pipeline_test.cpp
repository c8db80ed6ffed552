// End to end on rendered tomograms: segment two steps of a sheared cylindrical packing, link
// them with the image-based prior, fit the band and the density, compare with the truth, and
// draw the chapter's figures (written to $TMPDIR/vmst_figures for inspection).
#include <gtest/gtest.h>

#include <filesystem>

#include "vmst/analysis/density.h"
#include "vmst/analysis/figures.h"
#include "vmst/analysis/kinematics.h"
#include "vmst/analysis/segment.h"
#include "vmst/analysis/shear.h"
#include "vmst/analysis/synthetic.h"
#include "vmst/analysis/truth.h"

#include "temp_path.h"

namespace vmst::analysis {
namespace {

constexpr double kVoxel = 2.2e-6, kD = 14.0, kC = 63.5, kR = 60.0;

TEST(Pipeline, TomogramsToBandAndFigures) {
  const std::filesystem::path dir = vmst::test_support::temp_path("figures");
  std::filesystem::create_directories(dir);
  // Cylinder R = 60 voxels, height 70; a 5 deg step with the band at z = 35, w_sb = 10 voxels.
  auto s = synthetic::pack_cylinder(kR, 70, kD, 0.5, 101);
  for (auto& p : s) p.x += kC, p.y += kC, p.z += 3;
  synthetic::Torsion field{5 * kDegree, 38.0, 10.0, kC, kC, 0.0, 0.0};
  std::vector<synthetic::Sphere> moved = s;
  for (auto& p : moved) {
    const auto q = field.apply(p.x, p.y, p.z);
    p.x = q[0], p.y = q[1], p.z = q[2];
  }
  synthetic::Imaging im;
  im.seed = 1;
  const Volume a = synthetic::render(s, {128, 128, 76}, kVoxel, im);
  im.seed = 2;
  const Volume b = synthetic::render(moved, {128, 128, 76}, kVoxel, im);
  SegmentParams sp;
  sp.particle_diameter = kD * kVoxel;
  sp.psf_sigma = kVoxel;
  sp.keep_labels = true;
  const Segmentation sa = segment(a, sp), sb = segment(b, sp);
  const DetectionScore da = score_detection(synthetic::to_table(s, kVoxel), sa.particles, 0.5 * kD * kVoxel);
  const DetectionScore db =
      score_detection(synthetic::to_table(moved, kVoxel), sb.particles, 0.5 * kD * kVoxel);
  EXPECT_GE(da.recall, 0.999);
  EXPECT_GE(db.precision, 0.999);

  // Prior from the 2D local shear deformation of the two tomograms, then linking. (At this
  // small radius 5 deg moves the rim only 5 voxels, so linking without the prior works too;
  // track_test shows where it fails.)
  ShearDeformationParams shear;
  shear.applied_angle = 5 * kDegree;
  shear.radius = kR * kVoxel;
  shear.z_step = 3;
  const LocalShearDeformation deformation = local_shear_2d(a, b, shear);
  const Links with =
      link_frames(predict(sa.particles, deformation), sb.particles, LinkParams{0.5 * kD * kVoxel});
  const Links without = link_frames(sa.particles, sb.particles, LinkParams{0.5 * kD * kVoxel});
  const LinkScore ls = score_links(with, da.truth_id, db.truth_id),
                  ln = score_links(without, da.truth_id, db.truth_id);
  std::printf("tomograms -> links with image prior: efficiency %.4f purity %.4f; without: %.4f / %.4f\n",
              ls.efficiency, ls.purity, ln.efficiency, ln.purity);
  EXPECT_GE(ls.efficiency, 0.99);
  EXPECT_GE(ls.purity, 0.995);

  // Band from the tracks (pistons: 0 and 5 deg), per radial bin, against the truth.
  AxisFit axis;
  axis.x0 = kC * kVoxel, axis.y0 = kC * kVoxel;
  const AngularDisplacement ad =
      normalized_angular_displacement(sa.particles, sb.particles, with, axis, 0.0, 5 * kDegree);
  std::vector<double> z, v;
  for (std::size_t i = 0; i < ad.r.size(); ++i)
    if (ad.r[i] > 25 * kVoxel) z.push_back(ad.z[i]), v.push_back(ad.v[i]);
  const ErfFit fit = fit_erf(z, v);
  std::printf("band from tomograms: z_sb %.2f vx (true 38), w_sb %.2f vx (true 10)\n", fit.z_sb / kVoxel,
              fit.w_sb / kVoxel);
  EXPECT_NEAR(fit.z_sb / kVoxel, 38.0, 0.5);
  EXPECT_NEAR(fit.w_sb / kVoxel, 10.0, 0.2);

  // Figures. Fig. 10 left: velocity profiles with the erf fit, per radial bin.
  const ShearBandProfile band = fit_shear_band(ad, 20 * kVoxel);
  std::vector<Series> profiles;
  for (std::size_t k = 0; k < band.r.size(); ++k) {
    Series points{"r = " + std::to_string(int(band.r[k] * 1e6)) + " um", {}, {}, true, {}};
    for (std::size_t i = 0; i < ad.r.size(); ++i)
      if (std::abs(ad.r[i] - band.r[k]) < 10 * kVoxel)
        points.x.push_back(ad.z[i] * 1e3), points.y.push_back(ad.v[i]);
    Series curve{"", {}, {}, false, {}};
    for (double zz = 0; zz < 76 * kVoxel; zz += kVoxel)
      curve.x.push_back(zz * 1e3),
          curve.y.push_back(0.5 + 0.5 * std::erf((zz - band.fit[k].z_sb) / band.fit[k].w_sb));
    profiles.push_back(points);
    profiles.push_back(curve);
  }
  plot_lines((dir / "fig10_profiles.png").string(),
             Axes{"normalized angular displacement, 0 -> 5 deg", "z [mm]", "v [-]"}, profiles);
  // Fig. 9: number density n(r, z).
  DensityParams dp;
  dp.axis_x = dp.axis_y = kC * kVoxel;
  dp.r = linspace(0, kR * kVoxel, 40);
  dp.z = linspace(0, 76 * kVoxel, 50);
  const DensityField density = coarse_grain(sa.particles, dp);
  std::vector<double> per_mm3(density.number.size()), r_mm, z_mm;
  for (std::size_t i = 0; i < per_mm3.size(); ++i) per_mm3[i] = density.number[i] * 1e-9;
  for (double r : density.r) r_mm.push_back(r * 1e3);
  for (double zz : density.z) z_mm.push_back(zz * 1e3);
  plot_map((dir / "fig9_density.png").string(), Axes{"number density, w = 14.9 um", "r [mm]", "z [mm]"}, r_mm,
           z_mm, per_mm3, "n [1/mm^3]");
  // Fig. 4 right: 2D local shear deformation (angle per ring and slice).
  std::vector<double> ring_mm, slice_mm, degrees;
  for (double r : deformation.ring_radius) ring_mm.push_back(r * 1e3);
  for (double zz : deformation.z) slice_mm.push_back(zz * 1e3);
  for (double al : deformation.angle) degrees.push_back(al / kDegree);
  plot_map((dir / "fig4_local_shear_2d.png").string(), Axes{"2D local shear deformation", "r [mm]", "z [mm]"},
           ring_mm, slice_mm, degrees, "angle [deg]");
  // Fig. 5: a slice coloured by displacement.
  std::vector<double> displacement(std::size_t(sa.markers) + 1, std::nan(""));
  for (std::size_t i = 0; i < sa.particles.size(); ++i) {
    const std::int64_t j = with.target[i];
    if (j < 0) continue;
    displacement[std::size_t(sa.particles.id[i])] =
        1e6 * std::hypot(sb.particles.x[j] - sa.particles.x[i], sb.particles.y[j] - sa.particles.y[i]);
  }
  plot_slice_values((dir / "fig5_slice_displacement.png").string(),
                    Axes{"slice z = 60 voxels", "x [mm]", "y [mm]"}, a, sa.labels, 60, displacement,
                    "|d| [um]");
  for (const char* name :
       {"fig10_profiles.png", "fig9_density.png", "fig4_local_shear_2d.png", "fig5_slice_displacement.png"})
    EXPECT_TRUE(std::filesystem::file_size(dir / name) > 1000) << name;
}

}  // namespace
}  // namespace vmst::analysis
