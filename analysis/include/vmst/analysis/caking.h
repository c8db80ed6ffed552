// Measurements of the 2D caking study on plain data (chapter section 3, Figs. 7 and 8):
// the x-averaged velocity profile of a Lees-Edwards cell, the local shear rate from it, the
// fit of eq. 8 giving the band centre y_sb and width w_sb, and quantiles of a series.
// Any consistent units (the study uses P = <d> = rho = 1).
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace vmst::analysis {

// Mass-weighted mean v_x in `bins` slabs of equal height over [0, L_y), accumulated over
// snapshots. Positions are taken as fractions of each snapshot's own L_y, so the profile
// stays aligned while the barostat breathes.
class VelocityProfile {
 public:
  explicit VelocityProfile(std::size_t bins);

  // One snapshot: y in [0, height) (values outside are wrapped), v_x and masses.
  void add(std::span<const double> y, std::span<const double> vx, std::span<const double> mass, double height);
  void clear();

  std::size_t bins() const { return momentum_.size(); }
  std::size_t snapshots() const { return snapshots_; }
  double mean_height() const { return snapshots_ ? height_sum_ / static_cast<double>(snapshots_) : 0.0; }
  std::vector<double> velocity() const;  // per slab; NaN where no mass was seen

 private:
  std::vector<double> momentum_, mass_;
  double height_sum_ = 0;
  std::size_t snapshots_ = 0;
};

// Gamma(y) = d v_x / dy at the slab boundaries y_k = (k + 1) L_y / bins, the last one across
// the Lees-Edwards boundary where the images' velocity `velocity_jump` (gamma_dot L_y) adds,
// so that sum(rate) dy = velocity_jump.
struct ShearRateProfile {
  std::vector<double> y;     // [length], in (0, L_y]
  std::vector<double> rate;  // [1/time]
  double height = 0;         // L_y
};
ShearRateProfile shear_rate_profile(const VelocityProfile& profile, double velocity_jump);

// Eq. 8 on the periodic cell, (y - y_sb) taken as the nearest periodic distance:
//   G(y) = gamma_dot L_y / (sqrt(2 pi) w erf(L_y / (2 sqrt 2 w))) exp(-(y - y_sb)^2 / (2 w^2))
double band_profile(double y, double y_sb, double w_sb, double height, double gamma_dot);

struct BandFit {
  double y_sb = 0;        // [length], in [0, L_y)
  double w_sb = 0;        // [length]
  double rms = 0;         // RMS residual of the rate [1/time]
  bool is_homogeneous = false;  // the best width hit the upper bound (no band)
};

// Least squares of eq. 8 over y_sb (a scan at a quarter slab, then refined) and w_sb (golden
// section on log w in [w_min, w_max]; w_max = 0: 10 L_y). The amplitude is not free: eq. 8
// fixes it by the imposed rate.
BandFit fit_band(const ShearRateProfile& profile, double gamma_dot, double w_min = 0.25, double w_max = 0);

// y = amplitude exp(-rate x), least squares on ln y over the points with y > 0 (Fig. 7 left:
// the caked fraction over strain). r_squared is that of the log-linear fit (1: exactly
// exponential); `points` how many were used. Fewer than 3 usable points: all zero.
struct ExponentialDecay {
  double amplitude = 0;
  double rate = 0;       // [1/x]
  double r_squared = 0;
  std::size_t points = 0;
};
ExponentialDecay fit_exponential_decay(std::span<const double> x, std::span<const double> y);

// Linear-interpolated quantile q in [0, 1] of the values (empty: NaN).
double quantile(std::vector<double> values, double q);

}  // namespace vmst::analysis
