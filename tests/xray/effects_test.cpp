// Materials, detector effects and the artefacts they must produce: noise that scales as
// 1/sqrt(photons), rings from gain errors, doubled edges from a centre-of-rotation offset (and
// the estimator that finds it), cupping from beam hardening.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <numeric>

#include "vmst/xray/acquire.h"
#include "vmst/xray/reconstruct.h"

namespace vmst::xray {
namespace {

// A detector that only counts: every effect off, unit gain, no offset.
DetectorParams ideal_detector(double photons) {
  DetectorParams d;
  d.photons = photons;
  d.poisson.enabled = false;
  d.blur.enabled = false;
  d.gain_error.enabled = false;
  d.readout = {.gain = 1, .dark_offset = 0, .read_noise = 0};
  d.flat_count = 1;
  d.dark_count = 1;
  return d;
}

CtParams parallel_ct(int columns, int rows, int views, double range, double pitch = 2.64e-6) {
  CtParams ct;
  ct.scan.beam = Beam::parallel;
  ct.scan.detector_columns = columns;
  ct.scan.detector_rows = rows;
  ct.scan.binning = 1;
  ct.scan.detector_pixel_pitch = pitch;
  ct.scan.view_count = views;
  ct.scan.angle_range = range;
  ct.project.supersampling = 2;
  ct.detector = ideal_detector(1e4);
  return ct;
}

Scene cylinder(double radius, double mu, double height) {
  Scene scene;
  scene.materials.push_back({"glass", "Glass, Pyrex", 2230, mu});
  scene.tubes.push_back({0, 0, 0, radius, -height, height, 0});
  return scene;
}

std::vector<float> reconstruct(const CtParams& ct, const Radiographs& r, int n, int nz,
                               const ScanParams* assumed = nullptr) {
  ReconParams recon;
  recon.volume = {n, n, nz, ct.scan.object_pixel_size(), Vec3::Zero()};
  return reconstruct_volume(make_geometry(assumed ? *assumed : ct.scan), recon, corrected_line_integrals(r));
}

// Mean and standard deviation of the voxels of slice iz with radius in [r_lo, r_hi) pixels.
std::pair<double, double> annulus(const std::vector<float>& f, int n, int iz, double r_lo, double r_hi) {
  double sum = 0, sum2 = 0;
  int count = 0;
  for (int iy = 0; iy < n; ++iy)
    for (int ix = 0; ix < n; ++ix) {
      const double r = std::hypot(ix - 0.5 * (n - 1), iy - 0.5 * (n - 1));
      if (r < r_lo || r >= r_hi) continue;
      const double v = f[(std::size_t(iz) * n + iy) * n + ix];
      sum += v, sum2 += v * v, ++count;
    }
  const double mean = sum / count;
  return {mean, std::sqrt(std::max(0.0, sum2 / count - mean * mean))};
}

TEST(Materials, XraylibGivesTheTabulatedAttenuation) {
  // NIST XCOM values at 27.5 keV (reference/xray.md 4.1), in 1/m.
  EXPECT_NEAR(attenuation(borosilicate(), 27.5), 220, 2.2);
  EXPECT_NEAR(attenuation(potassium_chloride(), 27.5), 747, 7.5);
  EXPECT_NEAR(attenuation(peek(), 27.5), 40.9, 0.41);
  EXPECT_NEAR(attenuation(soda_lime_glass(), 27.5), 365, 3.7);
  EXPECT_GT(attenuation(borosilicate(), 20), attenuation(borosilicate(), 30));
  // (A name xraylib rejects without leaking: its parser leaks on some bad formulas.)
  EXPECT_THROW(attenuation({"nonsense", "nonsense", 1000, 0}, 27.5), std::invalid_argument);
}

TEST(Materials, FilteredTubeSpectrumHasTheExpectedMeanEnergy) {
  const Spectrum s = tube_spectrum({});
  EXPECT_NEAR(std::accumulate(s.weight.begin(), s.weight.end(), 0.0), 1.0, 1e-12);
  // 50 kV, 0.25 mm Be, 2 mm Al, 50 mm air, 20 um CsI: 32.0 keV detected mean (reference 4.2).
  EXPECT_NEAR(s.mean_energy_keV(), 32.0, 1.0);
  SpectrumParams soft;
  soft.aluminium_filter = 0;
  EXPECT_LT(tube_spectrum(soft).mean_energy_keV(), s.mean_energy_keV() - 5);
}

// A narrowed spectrum has its mean at the centre and the stated fraction of the tube's variance;
// narrowed to nothing it is the monochromatic beam at the centre, so a beam-hardening strength
// is continuous at its off value.
TEST(Materials, ANarrowedSpectrumKeepsItsCentreAndScalesItsVariance) {
  const auto variance = [](const Spectrum& s) {
    double v = 0;
    for (std::size_t k = 0; k < s.weight.size(); ++k) v += s.weight[k] * std::pow(s.energy_keV[k] - s.mean_energy_keV(), 2);
    return v;
  };
  const Spectrum tube = tube_spectrum({});
  for (double fraction : {0.0, 0.25, 1.0}) {
    SpectrumParams narrowed;
    narrowed.variance_fraction = fraction;
    narrowed.centre_keV = 27.5;
    const Spectrum s = tube_spectrum(narrowed);
    EXPECT_NEAR(s.mean_energy_keV(), 27.5, 1e-9) << fraction;
    EXPECT_NEAR(variance(s), fraction * variance(tube), 1e-9 * variance(tube)) << fraction;
  }
  const Material glass = soda_lime_glass();
  BeamParams mono, poly;
  poly.spectral = Spectral::polychromatic;
  poly.spectrum.variance_fraction = 0;
  poly.spectrum.centre_keV = mono.effective_energy_keV;
  const float path = 1e-3f;
  const double t_mono = make_attenuation_table({glass}, mono).transmission(&path, 1);
  EXPECT_NEAR(make_attenuation_table({glass}, poly).transmission(&path, 1), t_mono, 1e-12);
  // Hardening: the attenuation per length falls along the path, and more for a wider spectrum.
  const auto drop = [&](double fraction) {
    poly.spectrum.variance_fraction = fraction;
    const AttenuationTable table = make_attenuation_table({glass}, poly);
    const float thin = 0.1e-3f, thick = 2e-3f;
    return -std::log(table.transmission(&thin, 1)) / thin + std::log(table.transmission(&thick, 1)) / thick;
  };
  EXPECT_GT(drop(0.25), 0);
  EXPECT_GT(drop(1.0), 2 * drop(0.25));
  SpectrumParams bad;
  bad.variance_fraction = 1.5;
  EXPECT_FALSE(bad.validate().empty());
}

TEST(Detector, NoiselessChainReturnsTheLineIntegralAndSeedsReproduce) {
  CtParams ct = parallel_ct(32, 4, 4, M_PI);
  ct.detector.readout = {.gain = 7, .dark_offset = 120, .read_noise = 0};
  const Scene scene = cylinder(10 * 2.64e-6, 3000, 1e-3);
  const Radiographs r = acquire(scene, ct);
  const std::vector<float> p = corrected_line_integrals(r);
  // Central column: chord 2 R through the axis (column 15.5 falls between 15 and 16).
  const double s = 0.5 * 2.64e-6, expected = 3000 * 2 * std::sqrt(std::pow(10 * 2.64e-6, 2) - s * s);
  EXPECT_NEAR(p[32 + 16], expected, 2e-3 * expected);  // supersampling averages the chord over the pixel

  ct.detector.poisson.enabled = true;
  ct.detector.blur.enabled = true;
  ct.detector.gain_error.enabled = true;
  ct.detector.readout.read_noise = 3;
  const Radiographs a = acquire(scene, ct), b = acquire(scene, ct);
  EXPECT_EQ(a.projections, b.projections);
  ct.detector.seed = 2;
  EXPECT_NE(a.projections, acquire(scene, ct).projections);
}

// Photon noise is drawn row by row in parallel: the frame does not depend on the thread count,
// each pixel is Poisson (mean = variance = photons) and rows are independent streams.
TEST(Detector, PoissonNoiseIsPerPixelAndTheSameForAnyThreadCount) {
  DetectorParams params = ideal_detector(400);
  params.poisson.enabled = true;
  const int rows = 64, columns = 128;
  const std::size_t pixels = std::size_t(rows) * columns;
  const Detector detector(params, rows, columns);
  const std::vector<float> open(pixels, 1.0f);
  std::vector<float> one(pixels), two(pixels);
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  detector.expose(3, open, one);
  omp_set_num_threads(2);
  detector.expose(3, open, two);
  EXPECT_EQ(one, two);
  double mean = 0, variance = 0, covariance = 0;
  for (float c : one) mean += c / double(pixels);
  for (float c : one) variance += (c - mean) * (c - mean) / double(pixels - 1);
  for (int j = 0; j + 1 < rows; ++j)
    for (int i = 0; i < columns; ++i)
      covariance += (one[j * columns + i] - mean) * (one[(j + 1) * columns + i] - mean);
  covariance /= double(pixels - columns);
  EXPECT_NEAR(mean, 400, 4 * std::sqrt(400.0 / pixels));           // 4 standard errors
  EXPECT_NEAR(variance, 400, 4 * 400 * std::sqrt(2.0 / pixels));   // 4 standard errors of a variance
  EXPECT_LT(std::abs(covariance / variance), 4 / std::sqrt(double(pixels - columns)));  // rows uncorrelated
  // Read noise, blur and gain errors on as well: still independent of the thread count.
  params.readout.read_noise = 3;
  params.blur.enabled = true;
  params.gain_error.enabled = true;
  const Detector full(params, rows, columns);
  omp_set_num_threads(1);
  full.expose(5, open, one);
  omp_set_num_threads(2);
  full.expose(5, open, two);
  omp_set_num_threads(threads);
  EXPECT_EQ(one, two);
  EXPECT_NE(one, std::vector<float>(pixels, one[0]));
}

TEST(Detector, BlurKeepsTheSignalAndSpreadsAnEdge) {
  DetectorParams params = ideal_detector(1000);
  params.blur.enabled = true;
  params.blur.sigma = 1.5;
  const Detector detector(params, 16, 64);
  std::vector<float> transmission(16 * 64, 1.0f), counts(transmission.size());
  for (int j = 0; j < 16; ++j)
    for (int i = 32; i < 64; ++i) transmission[j * 64 + i] = 0.5f;
  detector.expose(0, transmission, counts);
  double sum = 0;
  for (int i = 0; i < 64; ++i) sum += counts[8 * 64 + i];
  EXPECT_NEAR(sum, 1000 * (32 + 16), 1e-2);
  // Last bright pixel: loses half the kernel weight that reaches across the edge.
  double across = 0, total = 0;
  for (int k = -6; k <= 6; ++k) {
    const double w = std::exp(-0.5 * k * k / (1.5 * 1.5));
    total += w;
    if (k >= 1) across += w;
  }
  EXPECT_NEAR(counts[8 * 64 + 31], 1000 * (1 - 0.5 * across / total), 1e-2);
  EXPECT_LT(counts[8 * 64 + 31], 999.0);
}

TEST(Noise, ReconstructionNoiseScalesAsOneOverSqrtPhotons) {
  double sigma[2];
  for (int k = 0; k < 2; ++k) {
    CtParams ct = parallel_ct(64, 4, 180, M_PI);
    ct.detector.photons = k == 0 ? 1000 : 4000;
    ct.detector.poisson.enabled = true;
    ct.detector.flat_count = 50;
    const Scene scene = cylinder(24 * 2.64e-6, 2000, 1e-3);
    const std::vector<float> f = reconstruct(ct, acquire(scene, ct), 64, 4);
    double variance = 0;
    for (int iz = 0; iz < 4; ++iz) variance += std::pow(annulus(f, 64, iz, 0, 15).second, 2) / 4;
    sigma[k] = std::sqrt(variance);
  }
  EXPECT_NEAR(sigma[0] / sigma[1], 2.0, 0.2);
}

TEST(Rings, GainErrorsProduceRingsAboutTheAxis) {
  CtParams ct = parallel_ct(64, 2, 360, 2 * M_PI);
  const Scene air;  // no materials: the open beam
  const std::vector<float> clean = reconstruct(ct, acquire(air, ct), 64, 2);
  for (float v : clean) ASSERT_LT(std::abs(v), 1e-3);
  ct.detector.gain_error.enabled = true;
  ct.detector.gain_error.sigma = 0.01;
  const std::vector<float> f = reconstruct(ct, acquire(air, ct), 64, 2);
  // Rings: the image is far from flat but unchanged by a quarter turn about the axis (a
  // quarter turn maps voxel centres onto voxel centres at the same radius).
  std::vector<double> values, turned;
  for (int iy = 0; iy < 64; ++iy)
    for (int ix = 0; ix < 64; ++ix)
      if (std::hypot(ix - 31.5, iy - 31.5) <= 28) {
        values.push_back(f[(64 + iy) * 64 + ix]);
        turned.push_back(f[(64 + (63 - ix)) * 64 + iy]);
      }
  const double mean = std::accumulate(values.begin(), values.end(), 0.0) / values.size();
  double variance = 0, asymmetry = 0;
  for (std::size_t k = 0; k < values.size(); ++k) {
    variance += (values[k] - mean) * (values[k] - mean) / values.size();
    asymmetry += (values[k] - turned[k]) * (values[k] - turned[k]) / values.size();
  }
  EXPECT_GT(std::sqrt(variance), 10.0);  // 1/m: a visible artefact, for glass at 220 /m
  EXPECT_LT(std::sqrt(asymmetry), 0.1 * std::sqrt(variance)) << std::sqrt(asymmetry) << " vs " << std::sqrt(variance);
}

class AxisOffset : public testing::TestWithParam<Beam> {};

TEST_P(AxisOffset, IsFoundWithinAQuarterPixel) {
  CtParams ct = parallel_ct(96, 8, 360, 2 * M_PI);
  ct.scan.beam = GetParam();
  const double pixel = ct.scan.object_pixel_size();
  ct.scan.axis_offset = 3.3 * pixel;
  Scene scene;
  scene.materials.push_back({"glass", "Glass, Pyrex", 2230, 2000});
  scene.spheres.push_back({10 * pixel, 5 * pixel, 0, 8 * pixel, 0, 0});
  scene.spheres.push_back({-14 * pixel, -3 * pixel, 1 * pixel, 6 * pixel, 0, 0});
  const Radiographs r = acquire(scene, ct);
  const double column = estimate_axis_column(make_geometry(ct.scan), corrected_line_integrals(r));
  EXPECT_NEAR(column, 47.5 + 3.3, 0.25);
}

INSTANTIATE_TEST_SUITE_P(Beams, AxisOffset, testing::Values(Beam::parallel, Beam::cone));

// Falling edges of a profile: positions of local minima of the gradient below half its minimum.
std::vector<int> falling_edges(const std::vector<double>& profile) {
  std::vector<double> g(profile.size() - 1);
  for (std::size_t k = 0; k + 1 < profile.size(); ++k) g[k] = profile[k + 1] - profile[k];
  const double lowest = *std::min_element(g.begin(), g.end());
  std::vector<int> edges;
  for (std::size_t k = 1; k + 1 < g.size(); ++k)
    if (g[k] < 0.5 * lowest && g[k] <= g[k - 1] && g[k] <= g[k + 1]) edges.push_back(int(k));
  return edges;
}

TEST(AxisOffset, IgnoredItDoublesTheEdges) {
  CtParams ct = parallel_ct(96, 2, 360, 2 * M_PI);
  const double pixel = ct.scan.object_pixel_size(), delta = 4;
  ct.scan.axis_offset = delta * pixel;
  const Scene scene = cylinder(25 * pixel, 2000, 1e-3);
  const Radiographs r = acquire(scene, ct);
  ScanParams ideal = ct.scan;
  ideal.axis_offset = 0;
  auto profile = [](const std::vector<float>& f) {
    std::vector<double> p;
    for (int ix = 48; ix < 80; ++ix) p.push_back(0.5 * (f[(64 + 31) * 64 + ix] + f[(64 + 32) * 64 + ix]));
    return p;
  };
  // Right geometry: one edge near the radius. Axis offset ignored: two, 2 delta apart.
  const std::vector<int> right = falling_edges(profile(reconstruct(ct, r, 64, 2)));
  const std::vector<int> wrong = falling_edges(profile(reconstruct(ct, r, 64, 2, &ideal)));
  ASSERT_EQ(right.size(), 1u);
  ASSERT_EQ(wrong.size(), 2u);
  EXPECT_NEAR(wrong[1] - wrong[0], 2 * delta, 1.5);
  EXPECT_NEAR(0.5 * (wrong[0] + wrong[1]), right[0], 1.0);
}

TEST(BeamHardening, CupsAUniformCylinderOnlyInPolychromaticMode) {
  double cupping[2];
  for (int k = 0; k < 2; ++k) {
    CtParams ct = parallel_ct(128, 2, 180, M_PI, 20e-6);
    ct.beam.spectral = k == 0 ? Spectral::monochromatic : Spectral::polychromatic;
    ct.beam.spectrum.aluminium_filter = 0.5e-3;
    Scene scene = cylinder(1e-3, 0, 1e-3);  // mu from xraylib, per energy
    const std::vector<float> f = reconstruct(ct, acquire(scene, ct), 128, 2);
    const double centre = annulus(f, 128, 1, 0, 12).first, rim = annulus(f, 128, 1, 35, 45).first;
    cupping[k] = (rim - centre) / rim;
    if (k == 0) {
      EXPECT_NEAR(centre, 220, 2.2);  // 27.5 keV borosilicate
    }
  }
  EXPECT_LT(std::abs(cupping[0]), 0.005);
  EXPECT_GT(cupping[1], 0.03);
}

}  // namespace
}  // namespace vmst::xray
