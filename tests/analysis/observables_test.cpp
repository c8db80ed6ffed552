// The observables of the discrepancy workflow against synthetic sessions whose answers are known:
// a bed of spheres twisted through an erf band (analysis::synthetic) about a known axis, and
// sensor traces in closed form.
#include "vmst/analysis/observables.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "vmst/analysis/synthetic.h"

namespace vmst::analysis {
namespace {

namespace syn = synthetic;

constexpr double kVoxel = 2e-6;
constexpr double kDeg = std::numbers::pi / 180;

struct Bed {
  double radius = 40, height = 80, d = 10;  // [voxels]
  std::size_t n = 96, nz = 96;
};

// A session of two tomograms: the bed as packed, and twisted by `torsion` (voxel units about the
// volume's centre), linked by identity; one shear move between them with the given traces.
SessionView twisted_session(const syn::Torsion& torsion, double step, std::uint64_t seed) {
  const Bed bed;
  const std::vector<syn::Sphere> packed = syn::pack_cylinder(bed.radius, bed.height, bed.d, 0.45, seed);
  // Voxel (i, j, k) centred at origin + index * voxel: the bed's axis through the volume's centre.
  const double half = 0.5 * double(bed.n - 1), lift = 0.5 * double(bed.nz - 1) - 0.5 * bed.height;
  const std::array<double, 3> origin{-half * kVoxel, -half * kVoxel, -lift * kVoxel};
  SessionView view;
  ShearLog move;
  move.step = 0, move.from = 0, move.to = step;
  for (int i = 0; i <= 100; ++i) {
    const double t = 0.1 * i;
    move.torque.time.push_back(t), move.torque.value.push_back(2e-6 * t);
    move.axial_position.time.push_back(t), move.axial_position.value.push_back(1e-3 - 1e-7 * t);
    move.upper_angle.time.push_back(t), move.upper_angle.value.push_back(step * t / 10);
    move.lower_angle.time.push_back(t), move.lower_angle.value.push_back(0.1 * step * t / 10);
  }
  view.shears.push_back(move);
  for (int s = 0; s < 2; ++s) {
    std::vector<syn::Sphere> now = packed, shown = packed;
    for (std::size_t i = 0; i < packed.size(); ++i) {
      const auto q = s == 0 ? std::array<double, 3>{packed[i].x, packed[i].y, packed[i].z}
                            : torsion.apply(packed[i].x, packed[i].y, packed[i].z);
      now[i].x = q[0], now[i].y = q[1], now[i].z = q[2];
      shown[i] = now[i];
      shown[i].x += half, shown[i].y += half, shown[i].z += lift;
    }
    ScanView scan;
    scan.step = s;
    scan.angle = s * step;
    syn::Imaging imaging;
    imaging.background = 0, imaging.cnr = 0;
    scan.tomogram = syn::render(shown, {bed.n, bed.n, bed.nz}, kVoxel, imaging, origin);
    scan.particles = syn::to_table(now, kVoxel);
    scan.shear_before = s == 0 ? -1 : 0;
    if (s == 1) {
      scan.has_links = true;
      for (std::size_t i = 0; i < packed.size(); ++i) scan.links.target.push_back(static_cast<std::int64_t>(i));
      scan.links.linked = packed.size();
    }
    view.scans.push_back(std::move(scan));
  }
  return view;
}

ObservableParams params_for_bed() {
  const Bed bed;
  ObservableParams p;
  p.cell_radius = bed.radius * kVoxel;
  p.particle_diameter = bed.d * kVoxel;
  p.z_low = 0, p.z_high = bed.height * kVoxel;
  return p;
}

std::vector<double> values_of(const Observables& o, const std::string& group) {
  std::vector<double> v;
  for (std::size_t i = 0; i < o.size(); ++i)
    if (o.keys[i].group == group) v.push_back(o.values[i]);
  return v;
}

TEST(Observables, TheBandOfATwistedBedIsFoundPerRadialBin) {
  syn::Torsion torsion;
  torsion.dtheta = 3 * kDeg, torsion.z_sb = 30, torsion.w_sb = 12;
  const Observables o = compute_observables(twisted_session(torsion, 3 * kDeg, 3), params_for_bed());
  const auto z = values_of(o, "band_height"), w = values_of(o, "band_width");
  ASSERT_EQ(z.size(), 2u);
  for (std::size_t b = 0; b < 2; ++b) {
    EXPECT_NEAR(z[b], 30 * kVoxel, 0.1 * 10 * kVoxel) << b;  // a tenth of a diameter
    EXPECT_NEAR(w[b], 12 * kVoxel, 0.05 * 12 * kVoxel) << b;
  }
}

TEST(Observables, AnOffsetAxisShowsInTheFirstHarmonic) {
  syn::Torsion torsion;
  torsion.dtheta = 3 * kDeg, torsion.z_sb = 20, torsion.w_sb = 8;
  torsion.x0 = 4, torsion.y0 = -3;  // voxels
  const Observables o = compute_observables(twisted_session(torsion, 3 * kDeg, 5), params_for_bed());
  std::vector<double> h;  // the linked tomogram's harmonic
  for (std::size_t i = 0; i < o.size(); ++i)
    if (o.keys[i].group == "axis_harmonic" && o.keys[i].step == 1) h.push_back(o.values[i]);
  EXPECT_NEAR(h[0], 4 * kVoxel, 0.2 * kVoxel);
  EXPECT_NEAR(h[1], -3 * kVoxel, 0.2 * kVoxel);
  EXPECT_NEAR(h[2], 0, 0.2 * kVoxel);
  EXPECT_NEAR(h[3], 0, 0.2 * kVoxel);
}

// The capillary's wall, a ring off the volume's centre by (1.5, -1) voxels, from 1.06 to 1.12 of
// the cell radius (wholly inside the ring the centre is taken over, and inside the volume): its
// grey-weighted centre is the offset, to the voxel grid's discretisation.
TEST(Observables, TheWallsCentreShowsWhereTheCapillaryIsInTheTomogram) {
  SessionView view = twisted_session(syn::Torsion{}, 1 * kDeg, 11);
  const ObservableParams p = params_for_bed();
  const double dx = 1.5 * kVoxel, dy = -1 * kVoxel;
  for (ScanView& scan : view.scans) {
    Volume& t = scan.tomogram;
    for (std::size_t k = 0; k < t.dims[2]; ++k)
      for (std::size_t j = 0; j < t.dims[1]; ++j)
        for (std::size_t i = 0; i < t.dims[0]; ++i) {
          const double r = std::hypot(t.position(0, double(i)) - dx, t.position(1, double(j)) - dy);
          if (r >= 1.06 * p.cell_radius && r < 1.12 * p.cell_radius) t.data[t.index(i, j, k)] = 1;
        }
  }
  const Observables o = compute_observables(view, p);
  int found = 0;
  for (std::size_t i = 0; i < o.size(); ++i) {
    if (o.keys[i].group != "capillary_centre") continue;
    EXPECT_NEAR(o.values[i], o.keys[i].position == 0 ? dx : dy, 0.05 * kVoxel) << o.keys[i].step;
    ++found;
  }
  EXPECT_EQ(found, 4);  // x and y of both tomograms
}

// The wall's fine profile: a ring of grey value 1 from 1.0 to 1.05 of the cell radius (the bed's
// beads lie inside 1.0, air outside): the thin rings wholly inside the wall read 1 exactly (a ring
// averages the voxels whose centres it holds), those wholly outside it nearly 0.
TEST(Observables, TheWallProfileResolvesTheCapillaryWall) {
  SessionView view = twisted_session(syn::Torsion{}, 1 * kDeg, 11);
  const ObservableParams p = params_for_bed();
  for (ScanView& scan : view.scans) {
    Volume& t = scan.tomogram;
    for (std::size_t k = 0; k < t.dims[2]; ++k)
      for (std::size_t j = 0; j < t.dims[1]; ++j)
        for (std::size_t i = 0; i < t.dims[0]; ++i) {
          const double r = std::hypot(t.position(0, double(i)), t.position(1, double(j)));
          if (r >= p.cell_radius && r < 1.05 * p.cell_radius) t.data[t.index(i, j, k)] = 1;
        }
  }
  const Observables o = compute_observables(view, p);
  const double width = (p.wall_to - p.wall_from) * p.cell_radius / p.wall_bins;
  int inside = 0, outside = 0;
  for (std::size_t i = 0; i < o.size(); ++i) {
    if (o.keys[i].group != "wall_profile") continue;
    const double r0 = o.keys[i].position - 0.5 * width, r1 = o.keys[i].position + 0.5 * width;
    if (r0 >= p.cell_radius && r1 <= 1.05 * p.cell_radius) {
      EXPECT_EQ(o.values[i], 1.0) << r0;
      ++inside;
    }
    if (r0 >= 1.05 * p.cell_radius) {
      EXPECT_LT(o.values[i], 1e-3) << r0;  // the rendered beads' soft edges only
      ++outside;
    }
  }
  EXPECT_EQ(inside, 2 * 5);  // 5 rings of 0.01 R wholly inside the wall, in both tomograms
  EXPECT_EQ(outside, 2 * 7);
}

// The noise outside the capillary: white Gaussian noise of sd 0.3 on every voxel, over a
// structure that does not vary along the axis (the wall, a radial ramp in the air) is read as
// 0.3; the same noise averaged over pairs of vertical neighbours (as a blur correlates it) as
// 0.3 / 2 (the difference of two such means is half a difference of two samples).
TEST(Observables, TheNoiseOutsideTheCapillaryIsTheVoxelsNoiseWhateverDoesNotVaryAlongTheAxis) {
  const ObservableParams p = params_for_bed();
  constexpr double kSigma = 0.3;
  for (const bool smoothed : {false, true}) {
    SessionView view = twisted_session(syn::Torsion{}, 1 * kDeg, 11);
    std::mt19937_64 random(5);
    std::normal_distribution<double> noise(0, kSigma);
    for (ScanView& scan : view.scans) {
      Volume& t = scan.tomogram;
      std::vector<double> white(t.data.size());
      for (double& v : white) v = noise(random);
      for (std::size_t k = 0; k < t.dims[2]; ++k)
        for (std::size_t j = 0; j < t.dims[1]; ++j)
          for (std::size_t i = 0; i < t.dims[0]; ++i) {
            const double r = std::hypot(t.position(0, double(i)), t.position(1, double(j))) / p.cell_radius;
            const std::size_t at = t.index(i, j, k), above = t.index(i, j, std::min(k + 1, t.dims[2] - 1));
            const double structure = r < 1 ? t.data[at] : r < 1.05 ? 2.0 : 3.0 - r;
            t.data[at] = float(structure + (smoothed ? 0.5 * (white[at] + white[above]) : white[at]));
          }
    }
    const auto sigma = values_of(compute_observables(view, p), "grey_noise");
    ASSERT_EQ(sigma.size(), 2u);
    // ~80 000 pairs per tomogram: the estimate's relative error is about 0.3 %.
    for (const double s : sigma) EXPECT_NEAR(s, smoothed ? 0.5 * kSigma : kSigma, 0.02 * kSigma) << smoothed;
  }
}

TEST(Observables, PistonRotationsFromTheImagesAndTheSensors) {
  syn::Torsion torsion;
  torsion.dtheta = 2 * kDeg, torsion.z_sb = 40, torsion.w_sb = 6;  // the layers at the pistons: 0 and 2 deg
  const Observables o = compute_observables(twisted_session(torsion, 2 * kDeg, 7), params_for_bed());
  const auto r = values_of(o, "piston_rotation");
  ASSERT_EQ(r.size(), 4u);
  EXPECT_NEAR(r[0], 0, 0.05 * kDeg);
  EXPECT_NEAR(r[1], 2 * kDeg, 0.05 * kDeg);
  EXPECT_NEAR(r[2], 0.2 * kDeg, 1e-12);  // the lower sensor's traced 10 %
  EXPECT_NEAR(r[3], 2 * kDeg, 1e-12);
}

TEST(Observables, SensorTracesAreAveragedOverEqualPartsOfTheMove) {
  syn::Torsion torsion;
  torsion.dtheta = 1 * kDeg, torsion.z_sb = 40, torsion.w_sb = 6;
  const Observables o = compute_observables(twisted_session(torsion, 1 * kDeg, 9), params_for_bed());
  // torque = 2e-6 t over t in [0, 10] s in 4 parts of 2.5 s: means at the parts' centres (the
  // samples are 0.1 s apart, the last one falls into the last part).
  std::vector<double> torque, angle;
  for (std::size_t i = 0; i < o.size(); ++i)
    if (o.keys[i].group == "torque") torque.push_back(o.values[i]), angle.push_back(o.keys[i].position);
  ASSERT_EQ(torque.size(), 4u);
  const double expected[] = {2e-6 * 1.2, 2e-6 * 3.7, 2e-6 * 6.2, 2e-6 * 8.75};
  for (std::size_t b = 0; b < 4; ++b) {
    EXPECT_NEAR(torque[b], expected[b], 1e-12) << b;
    EXPECT_NEAR(angle[b], (b + 0.5) / 4 * kDeg, 1e-15) << b;
  }
}

TEST(Observables, GreyProfileAndDensitySeeTheBedAndTheEmptyRingAroundIt) {
  syn::Torsion torsion;
  torsion.dtheta = 1 * kDeg, torsion.z_sb = 40, torsion.w_sb = 6;
  const Observables o = compute_observables(twisted_session(torsion, 1 * kDeg, 11), params_for_bed());
  const auto grey = values_of(o, "grey_profile");
  ASSERT_EQ(grey.size(), 20u);  // 10 rings, 2 tomograms
  // Rings inside the bed hold beads (grey ~ the packing fraction, foreground 1), the two rings
  // beyond its radius (1.2 R in 10 rings) hold nothing.
  for (int b = 1; b < 7; ++b) EXPECT_GT(grey[static_cast<std::size_t>(b)], 0.25) << b;
  EXPECT_LT(grey[9], 1e-3);
  const auto phi = values_of(o, "density");
  ASSERT_EQ(phi.size(), 24u);  // 3 x 4, 2 tomograms
  // The inner bin of the second height against the solid fraction counted directly in its cell
  // (r < R/3, z in [H/4, H/2]): the coarse-graining (w = 14.9 um, 7.5 voxels) smooths over about
  // the cell's size, hence the tolerance.
  const Bed bed;
  const std::vector<syn::Sphere> packed = syn::pack_cylinder(bed.radius, bed.height, bed.d, 0.45, 11);
  double solid = 0;
  for (const syn::Sphere& s : packed)
    if (std::hypot(s.x, s.y) < bed.radius / 3 && s.z >= bed.height / 4 && s.z < bed.height / 2)
      solid += std::numbers::pi / 6 * std::pow(2 * s.r, 3);
  const double cell = std::numbers::pi * std::pow(bed.radius / 3, 2) * bed.height / 4;
  EXPECT_NEAR(phi[1 * 3 + 0], solid / cell, 0.1);
}

TEST(Observables, TheLayoutDependsOnTheSessionsShapeNotOnItsData) {
  syn::Torsion a, b;
  a.dtheta = 1 * kDeg, a.z_sb = 40, a.w_sb = 6;
  b.dtheta = 2 * kDeg, b.z_sb = 20, b.w_sb = 20, b.x0 = 3;
  const Observables x = compute_observables(twisted_session(a, 1 * kDeg, 13), params_for_bed());
  const Observables y = compute_observables(twisted_session(b, 2 * kDeg, 17), params_for_bed());
  ASSERT_EQ(x.size(), y.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    EXPECT_EQ(x.keys[i].group, y.keys[i].group) << i;
    EXPECT_EQ(x.keys[i].step, y.keys[i].step) << i;
  }
  EXPECT_NE(x.values, y.values);
}

}  // namespace
}  // namespace vmst::analysis
