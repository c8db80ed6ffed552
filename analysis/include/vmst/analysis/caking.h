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
  double rms = 0;         // RMS residual of eq. 8 [1/time]
  double homogeneous_rms = 0;  // RMS residual of homogeneous shear, Gamma = gamma_dot [1/time]
  double delta_bic = 0;   // BIC(eq. 8) - BIC(homogeneous): negative favours the band
  bool is_homogeneous = false;  // see fit_band
};

// Least squares of eq. 8 over y_sb (a scan at a quarter slab, then refined) and w_sb (golden
// section on log w in [w_min, w_max]; w_max = 0: 10 L_y). The amplitude is not free: eq. 8
// fixes it by the imposed rate.
//
// Band or homogeneous flow: eq. 8 tends to homogeneous shear as w_sb -> infinity, so the two
// are nested models, compared by the Bayesian information criterion n ln(RSS/n) + k ln n on
// the n finite slab rates (k = 2 for eq. 8: y_sb and w_sb; k = 0 for Gamma = gamma_dot). A
// profile is homogeneous when the criterion does not favour eq. 8 (delta_bic >= 0) or when
// the fitted band is as wide as the cell (w_sb >= L_y: the rate varies by less than 12 %
// over the cell). A band found in noise must thus beat its two extra parameters.
BandFit fit_band(const ShearRateProfile& profile, double gamma_dot, double w_min = 0.25, double w_max = 0);

// The largest local inertial number of a fitted profile, Gamma_max <d> / sqrt(P / rho) with
// Gamma_max the peak of eq. 8 (gamma_dot for homogeneous flow): whether the band's own rate is
// still quasi-static (I < 1e-3) or dense-inertial.
double peak_inertial_number(const BandFit& fit, double height, double gamma_dot, double diameter, double pressure,
                            double density);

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
