// Gaussian coarse-graining: the phi-averaged field integrates to the particle count and the
// solid volume, and a uniform packing gives its packing fraction in the bulk.
#include <gtest/gtest.h>

#include <numbers>

#include "vmst/analysis/density.h"
#include "vmst/analysis/synthetic.h"

namespace vmst::analysis {
namespace {

TEST(Density, IntegratesToParticleCountAndVolume) {
  constexpr double kVoxel = 2.2e-6, kD = 14.0;
  const auto s = synthetic::pack_cylinder(6 * kD, 8 * kD, kD, 0.5, 51);
  const ParticleTable t = synthetic::to_table(s, kVoxel);
  DensityParams p;  // w = 14.9 um by default
  p.r = linspace(0.0, (6 * kD) * kVoxel + 8 * p.w, 160);
  p.z = linspace(-8 * p.w, 8 * kD * kVoxel + 8 * p.w, 200);
  const DensityField f = coarse_grain(t, p);
  EXPECT_NEAR(integrate_cylindrical(f, f.number), double(t.size()), 1e-3 * double(t.size()));
  double volume = 0;
  for (double r : t.radius) volume += 4.0 / 3.0 * std::numbers::pi * r * r * r;
  EXPECT_NEAR(integrate_cylindrical(f, f.packing), volume, 1e-3 * volume);
  // Inside the packing the field equals the packing fraction counted directly (particle
  // centres in a region of 4 d radius and 4 d height, times their volume, over its volume).
  const double r_max = 4 * kD * kVoxel, z_lo = 2 * kD * kVoxel, z_hi = 6 * kD * kVoxel;
  double sum = 0, weight = 0;
  int count = 0;
  for (std::size_t a = 0; a < f.z.size(); ++a)
    for (std::size_t b = 0; b < f.r.size(); ++b)
      if (f.r[b] < r_max && f.z[a] > z_lo && f.z[a] < z_hi)
        sum += f.packing[a * f.r.size() + b] * f.r[b], weight += f.r[b];  // volume average
  for (std::size_t i = 0; i < t.size(); ++i)
    if (std::hypot(t.x[i], t.y[i]) < r_max && t.z[i] > z_lo && t.z[i] < z_hi) ++count;
  const double region = std::numbers::pi * r_max * r_max * (z_hi - z_lo);
  const double counted = count * (std::numbers::pi / 6 * std::pow(kD * kVoxel, 3)) / region;
  EXPECT_NEAR(sum / weight, counted, 0.03) << "counted " << counted;
}

}  // namespace
}  // namespace vmst::analysis
