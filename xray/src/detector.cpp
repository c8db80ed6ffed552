#include "vmst/xray/detector.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace vmst::xray {

namespace {

std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// Separable convolution with edge replication, in place; rows, then columns, in parallel.
void blur(std::span<float> image, int rows, int columns, const std::vector<float>& kernel) {
  const int half = static_cast<int>(kernel.size()) / 2;
#pragma omp parallel
  {
    std::vector<float> line(std::max(rows, columns));
#pragma omp for schedule(static)
    for (int j = 0; j < rows; ++j) {
      float* row = image.data() + std::size_t(j) * columns;
      for (int i = 0; i < columns; ++i) {
        float sum = 0;
        for (int k = -half; k <= half; ++k) sum += kernel[k + half] * row[std::clamp(i + k, 0, columns - 1)];
        line[i] = sum;
      }
      std::copy(line.begin(), line.begin() + columns, row);
    }
#pragma omp for schedule(static)
    for (int i = 0; i < columns; ++i) {
      for (int j = 0; j < rows; ++j) {
        float sum = 0;
        for (int k = -half; k <= half; ++k)
          sum += kernel[k + half] * image[std::size_t(std::clamp(j + k, 0, rows - 1)) * columns + i];
        line[j] = sum;
      }
      for (int j = 0; j < rows; ++j) image[std::size_t(j) * columns + i] = line[j];
    }
  }
}

}  // namespace

std::vector<std::string> DetectorParams::validate() const {
  std::vector<std::string> problems;
  if (!(photons > 0)) problems.push_back("detector: photons must be > 0");
  if (flat_count < 1) problems.push_back("detector: flat_count must be >= 1");
  if (dark_count < 1) problems.push_back("detector: dark_count must be >= 1");
  if (!(readout.gain > 0)) problems.push_back("detector: readout.gain must be > 0");
  if (readout.dark_offset < 0) problems.push_back("detector: readout.dark_offset must be >= 0");
  if (readout.read_noise < 0) problems.push_back("detector: readout.read_noise must be >= 0");
  if (blur.enabled && !(blur.sigma > 0 && blur.sigma < 20)) problems.push_back("detector: blur.sigma must lie in (0, 20)");
  if (gain_error.enabled && !(gain_error.sigma >= 0 && gain_error.sigma < 0.5))
    problems.push_back("detector: gain_error.sigma must lie in [0, 0.5)");
  return problems;
}

Detector::Detector(const DetectorParams& params, int rows, int columns)
    : params_(params), rows_(rows), columns_(columns), gain_error_(std::size_t(rows) * columns, 0.0f) {
  if (auto problems = params.validate(); !problems.empty()) throw std::invalid_argument(problems.front());
  if (params.gain_error.enabled) {
    std::mt19937_64 rng(splitmix(params.seed ^ 0x6761696eull));
    std::normal_distribution<float> normal(0.0f, float(params.gain_error.sigma));
    for (float& e : gain_error_) e = normal(rng);
  }
  if (params.blur.enabled) {
    const int half = static_cast<int>(std::ceil(4 * params.blur.sigma));
    double sum = 0;
    for (int k = -half; k <= half; ++k) {
      blur_kernel_.push_back(float(std::exp(-0.5 * k * k / (params.blur.sigma * params.blur.sigma))));
      sum += blur_kernel_.back();
    }
    for (float& w : blur_kernel_) w = float(w / sum);
  }
}

void Detector::acquire(Frame kind, int index, std::span<const float> transmission, bool has_gain_error,
                       std::span<float> counts) const {
  const std::size_t pixels = std::size_t(rows_) * columns_;
  if (counts.size() < pixels || (!transmission.empty() && transmission.size() < pixels))
    throw std::invalid_argument("Detector: frame size does not match the detector");
  // One stream per (frame, row, stage): the frame is the same for any thread count.
  const std::uint64_t frame_key = splitmix(params_.seed ^ splitmix((std::uint64_t(kind) << 40) ^ std::uint64_t(index)));
  auto row_stream = [frame_key](int row, std::uint64_t stage) {
    return std::mt19937_64(splitmix(frame_key ^ splitmix((stage << 32) ^ std::uint64_t(row))));
  };
  // Quanta, with Poisson noise.
#pragma omp parallel for schedule(static)
  for (int j = 0; j < rows_; ++j) {
    std::mt19937_64 rng = row_stream(j, 1);
    for (std::size_t p = std::size_t(j) * columns_; p < std::size_t(j + 1) * columns_; ++p) {
      const double expected =
          kind == Frame::dark ? 0.0 : params_.photons * (transmission.empty() ? 1.0 : transmission[p]);
      if (params_.poisson.enabled && expected > 0) {
        std::poisson_distribution<long> poisson(expected);
        counts[p] = float(poisson(rng));
      } else {
        counts[p] = float(expected);
      }
    }
  }
  if (params_.blur.enabled && kind != Frame::dark) blur(counts.first(pixels), rows_, columns_, blur_kernel_);
  const float gain = float(params_.readout.gain);
#pragma omp parallel for schedule(static)
  for (int j = 0; j < rows_; ++j) {
    std::mt19937_64 rng = row_stream(j, 2);
    std::normal_distribution<float> read(0.0f, float(params_.readout.read_noise));
    for (std::size_t p = std::size_t(j) * columns_; p < std::size_t(j + 1) * columns_; ++p) {
      const float g = has_gain_error ? gain * (1 + gain_error_[p]) : gain;
      counts[p] = counts[p] * g + float(params_.readout.dark_offset) + (params_.readout.read_noise > 0 ? read(rng) : 0.0f);
    }
  }
}

void Detector::expose(int view, std::span<const float> transmission, std::span<float> counts) const {
  acquire(Frame::projection, view, transmission, params_.gain_error.enabled, counts);
}

void Detector::flat(int index, std::span<float> counts) const { acquire(Frame::flat, index, {}, false, counts); }

void Detector::dark(int index, std::span<float> counts) const { acquire(Frame::dark, index, {}, false, counts); }

void flat_dark_correct(std::span<const float> counts, std::span<const float> mean_flat,
                       std::span<const float> mean_dark, std::span<float> line_integrals) {
  constexpr float kMinimumRatio = 1e-6f;  // a starved pixel gives p = 13.8, not infinity
  for (std::size_t p = 0; p < counts.size(); ++p) {
    const float open = mean_flat[p] - mean_dark[p];
    const float ratio = open > 0 ? (counts[p] - mean_dark[p]) / open : 1.0f;
    line_integrals[p] = -std::log(std::max(ratio, kMinimumRatio));
  }
}

}  // namespace vmst::xray
