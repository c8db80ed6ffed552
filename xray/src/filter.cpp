#include "vmst/xray/filter.h"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace vmst::xray {

std::vector<std::string> FilterParams::validate() const {
  std::vector<std::string> problems;
  if (!(cutoff > 0 && cutoff <= 1)) problems.push_back("filter: cutoff must lie in (0, 1]");
  return problems;
}

const char* to_string(Window window) {
  switch (window) {
    case Window::ram_lak: return "ram-lak";
    case Window::shepp_logan: return "shepp-logan";
    case Window::cosine: return "cosine";
    case Window::hann: return "hann";
  }
  return "?";
}

namespace {

// Window value at x = frequency / cutoff frequency, x in [0, 1].
double window_value(Window window, double x) {
  switch (window) {
    case Window::ram_lak: return 1.0;
    case Window::shepp_logan: return x == 0 ? 1.0 : std::sin(0.5 * M_PI * x) / (0.5 * M_PI * x);
    case Window::cosine: return std::cos(0.5 * M_PI * x);
    case Window::hann: return 0.5 * (1 + std::cos(M_PI * x));
  }
  return 1.0;
}

}  // namespace

RampFilter::RampFilter(int columns, const FilterParams& params) : columns_(columns) {
  if (auto problems = params.validate(); !problems.empty()) throw std::invalid_argument(problems.front());
  if (columns < 1) throw std::invalid_argument("filter: columns must be >= 1");
  padded_ = 64;
  while (padded_ < 2 * columns) padded_ *= 2;
  // Spatial kernel, circularly wrapped, transformed once in double.
  std::vector<double> kernel(padded_, 0.0);
  kernel[0] = 0.25;
  for (int k = 1; k <= padded_ / 2; k += 2) {
    const double h = -1.0 / (M_PI * M_PI * k * k);
    kernel[k] = h;
    if (padded_ - k != k) kernel[padded_ - k] = h;
  }
  std::vector<fftw_complex> spectrum(padded_ / 2 + 1);
  fftw_plan plan = fftw_plan_dft_r2c_1d(padded_, kernel.data(), spectrum.data(), FFTW_ESTIMATE);
  fftw_execute(plan);
  fftw_destroy_plan(plan);
  response_.resize(padded_ / 2 + 1);
  for (int k = 0; k <= padded_ / 2; ++k) {
    const double x = (double(k) / padded_) / (0.5 * params.cutoff);
    const double w = x <= 1 ? window_value(params.window, x) : 0.0;
    response_[k] = float(spectrum[k][0] * w / padded_);  // FFTW round trips scale by padded
  }
  // Plans on scratch arrays; apply() runs them on each workspace's arrays (same alignment).
  float* real = fftwf_alloc_real(padded_);
  fftwf_complex* complex = fftwf_alloc_complex(padded_ / 2 + 1);
  forward_ = fftwf_plan_dft_r2c_1d(padded_, real, complex, FFTW_ESTIMATE);
  backward_ = fftwf_plan_dft_c2r_1d(padded_, complex, real, FFTW_ESTIMATE);
  fftwf_free(real);
  fftwf_free(complex);
}

RampFilter::~RampFilter() {
  fftwf_destroy_plan(static_cast<fftwf_plan>(forward_));
  fftwf_destroy_plan(static_cast<fftwf_plan>(backward_));
}

RampFilter::Workspace::Workspace(const RampFilter& filter)
    : real_(fftwf_alloc_real(filter.padded_)), spectrum_(fftwf_alloc_complex(filter.padded_ / 2 + 1)) {}

RampFilter::Workspace::~Workspace() {
  fftwf_free(real_);
  fftwf_free(spectrum_);
}

void RampFilter::apply(std::span<float> row, Workspace& w) const {
  const int n = columns_;
  std::copy(row.begin(), row.begin() + n, w.real_);
  // Edge padding: the right half of the pad repeats the last sample, the left half (which
  // wraps around to precede sample 0) repeats the first.
  const int pad = padded_ - n, right = pad / 2;
  std::fill(w.real_ + n, w.real_ + n + right, row[n - 1]);
  std::fill(w.real_ + n + right, w.real_ + padded_, row[0]);
  auto* spectrum = static_cast<fftwf_complex*>(w.spectrum_);
  fftwf_execute_dft_r2c(static_cast<fftwf_plan>(forward_), w.real_, spectrum);
  for (int k = 0; k <= padded_ / 2; ++k) {
    spectrum[k][0] *= response_[k];
    spectrum[k][1] *= response_[k];
  }
  fftwf_execute_dft_c2r(static_cast<fftwf_plan>(backward_), spectrum, w.real_);
  std::copy(w.real_, w.real_ + n, row.begin());
}

}  // namespace vmst::xray
