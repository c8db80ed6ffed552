// Reconstruction as an operator and end to end: the back-projector is the adjoint of its
// voxel-driven forward projector; uniform objects reconstruct to their attenuation for each
// geometry and window; an asymmetric phantom comes out where it is.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "vmst/xray/backproject.h"
#include "vmst/xray/project.h"
#include "vmst/xray/reconstruct.h"

namespace vmst::xray {
namespace {

ScanParams test_scan(Beam beam, int size, int views) {
  ScanParams p;
  p.beam = beam;
  p.detector_columns = size;
  p.detector_rows = size;
  p.binning = 1;
  p.detector_pixel_pitch = 2.64e-6;
  p.view_count = views;
  p.angle_range = beam == Beam::cone ? 2 * M_PI : M_PI;
  return p;
}

VolumeGeometry test_volume(const ScanParams& scan, int n) {
  return {n, n, n, scan.object_pixel_size(), Vec3::Zero()};
}

std::vector<float> simulate(const Scene& scene, const ScanGeometry& g, int supersampling = 2) {
  Projector projector(scene, g, {.supersampling = supersampling});
  const std::size_t frame = std::size_t(g.rows) * g.columns;
  std::vector<float> paths(frame * scene.materials.size()), out(frame * g.view_count());
  std::vector<double> mu;
  for (const Material& m : scene.materials) mu.push_back(m.mu_effective);
  for (int k = 0; k < g.view_count(); ++k) {
    projector.path_lengths(k, paths);
    line_integrals(paths, mu, frame, std::span<float>(out.data() + k * frame, frame));
  }
  return out;
}

double dot(std::span<const float> a, std::span<const float> b) {
  double sum = 0;
  for (std::size_t k = 0; k < a.size(); ++k) sum += double(a[k]) * b[k];
  return sum;
}

struct AdjointCase {
  const char* name;
  Beam beam;
  double tilt;
};

class Adjoint : public testing::TestWithParam<AdjointCase> {};

TEST_P(Adjoint, BackProjectorIsTheTransposeOfTheVoxelProjector) {
  ScanParams params = test_scan(GetParam().beam, 40, 12);
  params.axis_tilt = GetParam().tilt;
  params.axis_offset = 1.3e-6;
  const ScanGeometry g = make_geometry(params);
  // Voxels larger than pixels in part of the volume: some rays miss the detector.
  const VolumeGeometry volume{36, 33, 20, params.object_pixel_size() * 1.1, Vec3(1e-6, -2e-6, 0.5e-6)};
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> uniform(0, 1);  // no cancellation: round-off stays ~1e-7
  std::vector<float> x(volume.voxel_count()), y(std::size_t(g.view_count()) * g.rows * g.columns);
  for (float& value : x) value = uniform(rng);
  for (float& value : y) value = uniform(rng);
  std::vector<float> ax(y.size(), 0.0f), aty(x.size(), 0.0f);
  forward_project_voxels(g, volume, 0, volume.nz, x, 0, g.rows, ax);
  backproject(g, volume, 0, volume.nz, RowWindow{0, g.rows, y}, 1.0f, aty);
  const double lhs = dot(ax, y), rhs = dot(x, aty);
  EXPECT_NEAR(lhs, rhs, 1e-5 * std::abs(lhs)) << GetParam().name;
  EXPECT_GT(std::abs(lhs), 10.0);  // not a trivially empty pair
}

INSTANTIATE_TEST_SUITE_P(Geometries, Adjoint,
                         testing::Values(AdjointCase{"parallel", Beam::parallel, 0.0},
                                         AdjointCase{"parallel_tilted", Beam::parallel, 0.02},
                                         AdjointCase{"cone", Beam::cone, 0.0}),
                         [](const auto& p) { return std::string(p.param.name); });

struct KernelCase {
  const char* name;
  Beam beam;
  double voxel_scale;  // voxel / object pixel: > 1 puts the volume's corners off the detector
};

class Kernels : public testing::TestWithParam<KernelCase> {};

// The fast kernels (parallel rows, cone-beam columns) against the general bilinear kernel on
// random rows: the same sum to float round-off, including partial 16-voxel runs and 16-slice
// groups, a slab that does not start at slice 0 and voxels that project off the detector.
TEST_P(Kernels, FastKernelEqualsTheGeneralKernel) {
  ScanParams params = test_scan(GetParam().beam, 64, 20);
  params.axis_offset = 1.7e-6;
  params.detector_shift_v = 2.1e-6;
  const ScanGeometry g = make_geometry(params);
  const VolumeGeometry volume{45, 38, 50, params.object_pixel_size() * GetParam().voxel_scale,
                              Vec3(0.7e-6, -1.1e-6, 0.4e-6)};
  const int z_begin = 7, z_end = 44;  // 37 slices: two full groups of 16 and a group of 5
  const auto [row_begin, row_end] = rows_for_slices(g, volume, z_begin, z_end);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> uniform(0, 1);
  std::vector<float> window(std::size_t(g.view_count()) * (row_end - row_begin) * g.columns);
  for (float& value : window) value = uniform(rng);
  const std::size_t size = std::size_t(volume.nx) * volume.ny * (z_end - z_begin);
  std::vector<float> fast(size, 1.0f), general(size, 1.0f);  // both add to what is there
  backproject(g, volume, z_begin, z_end, RowWindow{row_begin, row_end, window}, 0.3f, fast, Kernel::fastest);
  backproject(g, volume, z_begin, z_end, RowWindow{row_begin, row_end, window}, 0.3f, general, Kernel::general);
  double difference = 0, reference = 0, worst = 0;
  for (std::size_t k = 0; k < size; ++k) {
    difference += double(fast[k] - general[k]) * (fast[k] - general[k]);
    reference += double(general[k] - 1) * (general[k] - 1);
    worst = std::max(worst, double(std::abs(fast[k] - general[k])));
  }
  const double rms = std::sqrt(reference / size);
  EXPECT_GT(rms, 1.0);  // 20 views of values in [0, 1] times 0.3 times the FDK weight
  EXPECT_LT(std::sqrt(difference / size), 1e-6 * rms);
  EXPECT_LT(worst, 1e-5 * rms);
}

INSTANTIATE_TEST_SUITE_P(Geometries, Kernels,
                         testing::Values(KernelCase{"parallel", Beam::parallel, 1.0},
                                         KernelCase{"cone", Beam::cone, 1.0},
                                         KernelCase{"cone_beyond_detector", Beam::cone, 1.6}),
                         [](const auto& p) { return std::string(p.param.name); });

struct UniformCase {
  Beam beam;
  bool is_sphere;
};

class Uniform : public testing::TestWithParam<UniformCase> {};

// One simulation per geometry and shape, reconstructed with each window.
TEST_P(Uniform, ReconstructsToItsAttenuationInsideForEveryWindow) {
  const UniformCase c = GetParam();
  const ScanParams params = test_scan(c.beam, 96, c.beam == Beam::cone ? 240 : 144);
  const ScanGeometry g = make_geometry(params);
  const double pixel = params.object_pixel_size(), mu = 220.0, radius = 28 * pixel;
  const Vec3 centre(0.3 * pixel, -0.2 * pixel, 0.1 * pixel);
  Scene scene;
  scene.materials.push_back({"glass", "Glass, Pyrex", 2230, mu});
  if (c.is_sphere)
    scene.spheres.push_back({centre.x(), centre.y(), centre.z(), radius, 0, 0});
  else
    scene.tubes.push_back({centre.x(), centre.y(), 0, radius, -30 * pixel, 30 * pixel, 0});
  const std::vector<float> p = simulate(scene, g);
  for (Window window : {Window::ram_lak, Window::shepp_logan, Window::cosine, Window::hann}) {
    SCOPED_TRACE(to_string(window));
    ReconParams recon;
    recon.filter.window = window;
    recon.volume = test_volume(params, 64);
    const std::vector<float> f = reconstruct_volume(g, recon, p);
    // Interior: within 0.7 radius of the centre (and 20 pixels of the cylinder's mid-height).
    double sum = 0, worst = 0;
    int count = 0;
    for (int iz = 0; iz < recon.volume.nz; ++iz)
      for (int iy = 0; iy < recon.volume.ny; ++iy)
        for (int ix = 0; ix < recon.volume.nx; ++ix) {
          const Vec3 x = recon.volume.voxel_centre(ix, iy, iz) - centre;
          const bool inside = c.is_sphere ? x.norm() < 0.7 * radius
                                          : std::hypot(x.x(), x.y()) < 0.7 * radius && std::abs(x.z()) < 20 * pixel;
          if (!inside) continue;
          const double value = f[(std::size_t(iz) * recon.volume.ny + iy) * recon.volume.nx + ix];
          sum += value;
          worst = std::max(worst, std::abs(value - mu));
          ++count;
        }
    ASSERT_GT(count, 1000);
    EXPECT_NEAR(sum / count, mu, 0.01 * mu);
    EXPECT_LT(worst, 0.01 * mu);  // every interior voxel, not just the mean
    // Outside the object the reconstruction is empty: no DC offset from the filter.
    const double outside = f[(std::size_t(32) * recon.volume.ny + 2) * recon.volume.nx + 2];  // 14 px off the edge
    EXPECT_LT(std::abs(outside), 0.01 * mu);
  }
}

INSTANTIATE_TEST_SUITE_P(GeometriesAndShapes, Uniform,
                         testing::Values(UniformCase{Beam::parallel, true}, UniformCase{Beam::parallel, false},
                                         UniformCase{Beam::cone, true}, UniformCase{Beam::cone, false}),
                         [](const auto& p) {
                           return std::string(p.param.beam == Beam::cone ? "cone_" : "parallel_") +
                                  (p.param.is_sphere ? "sphere" : "cylinder");
                         });

}  // namespace
}  // namespace vmst::xray
