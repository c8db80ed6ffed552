// The ramp filter of filtered back-projection, applied along detector rows with FFTW.
// The response is the FFT of the band-limited spatial-domain ramp kernel (Kak & Slaney eq. 61:
// h[0] = 1/4, h[odd k] = -1/(pi k)^2, in pixel units), not a sampled |f| with H(0) = 0, which
// would shift the whole image by a constant. Rows are padded to a power of two >= 2 columns by
// replicating their edge values, so a row that does not fall to zero at the field-of-view edge
// does not ring there. A filter is a value: a window and a cutoff.
#pragma once

#include <span>
#include <string>
#include <vector>

namespace vmst::xray {

enum class Window { ram_lak, shepp_logan, cosine, hann };

struct FilterParams {
  Window window = Window::ram_lak;
  double cutoff = 1.0;  // fraction of the Nyquist frequency where the window reaches zero
  std::vector<std::string> validate() const;
};

const char* to_string(Window window);

class RampFilter {
 public:
  // Filters rows of `columns` samples. Plans are made here (not thread-safe); apply() is.
  RampFilter(int columns, const FilterParams& params);
  ~RampFilter();
  RampFilter(const RampFilter&) = delete;
  RampFilter& operator=(const RampFilter&) = delete;

  int columns() const { return columns_; }
  int padded_length() const { return padded_; }
  // Frequency response at bins 0 .. padded/2 (dimensionless, includes the window).
  const std::vector<float>& response() const { return response_; }

  // Scratch for one thread.
  class Workspace {
   public:
    explicit Workspace(const RampFilter& filter);
    ~Workspace();
    Workspace(const Workspace&) = delete;
    Workspace& operator=(const Workspace&) = delete;

   private:
    friend class RampFilter;
    float* real_;
    void* spectrum_;
  };

  // Replaces a row of line integrals by its ramp-filtered values in pixel units (convolution
  // with h, so divide by the sample spacing to get 1/length).
  void apply(std::span<float> row, Workspace& workspace) const;

 private:
  int columns_, padded_;
  std::vector<float> response_;
  void* forward_;   // fftwf_plan
  void* backward_;  // fftwf_plan
};

}  // namespace vmst::xray
