// The detector of the virtual micro-CT: turns transmissions into counts (ADU) with flat and
// dark fields, Poisson photon noise, a Gaussian blur and per-pixel gain errors. Each effect has
// its own parameters and an off switch that makes it the identity. Random numbers come from one
// stream per detector row and stage (photon noise, read noise) seeded from (seed, frame kind,
// frame index, row): rows are drawn in parallel and the same seed gives the same frames for
// any thread count.
//
// Order, as in a scintillator camera: expected quanta = photons * transmission; Poisson noise
// on the quanta; blur (light spread in the scintillator and optics); gain (ADU per quantum, with
// the gain error); dark offset and read noise.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace vmst::xray {

struct PoissonNoiseParams {
  bool enabled = true;
};

struct BlurParams {
  bool enabled = true;
  double sigma = 0.8;  // Gaussian PSF standard deviation [detector pixels]
};

// Residual per-pixel gain mismatch that flat-fielding does not remove (it produces rings).
// Flats see the nominal gain, projections gain * (1 + error), error ~ N(0, sigma) per pixel.
struct GainErrorParams {
  bool enabled = false;
  double sigma = 0.002;  // relative
};

struct ReadoutParams {
  double gain = 10;          // ADU per detected quantum
  double dark_offset = 100;  // ADU
  double read_noise = 3;     // ADU rms; 0: none
};

struct DetectorParams {
  double photons = 5e3;  // detected quanta per pixel per frame in the open beam
  int flat_count = 20;   // image_key 1 frames per scan
  int dark_count = 10;   // image_key 2 frames per scan
  ReadoutParams readout;
  PoissonNoiseParams poisson;
  BlurParams blur;
  GainErrorParams gain_error;
  std::uint64_t seed = 1;
  std::vector<std::string> validate() const;
};

class Detector {
 public:
  Detector(const DetectorParams& params, int rows, int columns);

  int rows() const { return rows_; }
  int columns() const { return columns_; }
  const DetectorParams& params() const { return params_; }

  // Counts [ADU] of projection `view` from its transmission map (rows x columns).
  void expose(int view, std::span<const float> transmission, std::span<float> counts) const;
  void flat(int index, std::span<float> counts) const;  // open beam, nominal gain
  void dark(int index, std::span<float> counts) const;  // no beam

 private:
  enum class Frame : std::uint64_t { projection = 1, flat = 2, dark = 3 };
  void acquire(Frame kind, int index, std::span<const float> transmission, bool has_gain_error,
               std::span<float> counts) const;

  DetectorParams params_;
  int rows_, columns_;
  std::vector<float> gain_error_;   // per pixel, 0 when off
  std::vector<float> blur_kernel_;  // normalized 1D Gaussian, odd length
};

// Flat/dark correction and -log: p = -ln((I - D) / (F - D)) with F, D the means of the flat and
// dark frames; clamped so that a starved pixel stays finite.
void flat_dark_correct(std::span<const float> counts, std::span<const float> mean_flat,
                       std::span<const float> mean_dark, std::span<float> line_integrals);

}  // namespace vmst::xray
