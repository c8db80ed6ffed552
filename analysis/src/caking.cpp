#include "vmst/analysis/caking.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace vmst::analysis {

VelocityProfile::VelocityProfile(std::size_t bins) : momentum_(std::max<std::size_t>(bins, 1), 0.0), mass_(momentum_.size(), 0.0) {}

void VelocityProfile::add(std::span<const double> y, std::span<const double> vx, std::span<const double> mass,
                          double height) {
  const std::size_t n = std::min({y.size(), vx.size(), mass.size()});
  const double per_bin = static_cast<double>(bins()) / height;
  for (std::size_t i = 0; i < n; ++i) {
    const double yy = y[i] - height * std::floor(y[i] / height);
    const auto b = std::min(bins() - 1, static_cast<std::size_t>(yy * per_bin));
    momentum_[b] += mass[i] * vx[i];
    mass_[b] += mass[i];
  }
  height_sum_ += height;
  ++snapshots_;
}

void VelocityProfile::clear() {
  std::fill(momentum_.begin(), momentum_.end(), 0.0);
  std::fill(mass_.begin(), mass_.end(), 0.0);
  height_sum_ = 0;
  snapshots_ = 0;
}

std::vector<double> VelocityProfile::velocity() const {
  std::vector<double> v(bins());
  for (std::size_t b = 0; b < bins(); ++b)
    v[b] = mass_[b] > 0 ? momentum_[b] / mass_[b] : std::numeric_limits<double>::quiet_NaN();
  return v;
}

ShearRateProfile shear_rate_profile(const VelocityProfile& profile, double velocity_jump) {
  ShearRateProfile out;
  out.height = profile.mean_height();
  const std::size_t n = profile.bins();
  const double dy = out.height / static_cast<double>(n);
  const std::vector<double> v = profile.velocity();
  for (std::size_t k = 0; k < n; ++k) {
    const bool is_across = k + 1 == n;
    const double upper = is_across ? v[0] + velocity_jump : v[k + 1];
    out.y.push_back(static_cast<double>(k + 1) * dy);
    out.rate.push_back((upper - v[k]) / dy);
  }
  return out;
}

double band_profile(double y, double y_sb, double w_sb, double height, double gamma_dot) {
  double s = y - y_sb;
  s -= height * std::round(s / height);
  const double norm = std::sqrt(2 * std::numbers::pi) * w_sb * std::erf(height / (2 * std::numbers::sqrt2 * w_sb));
  return gamma_dot * height / norm * std::exp(-s * s / (2 * w_sb * w_sb));
}

namespace {

double squared_residual(const ShearRateProfile& p, double y_sb, double w, double gamma_dot) {
  double sum = 0;
  for (std::size_t k = 0; k < p.y.size(); ++k) {
    if (!std::isfinite(p.rate[k])) continue;
    const double r = p.rate[k] - band_profile(p.y[k], y_sb, w, p.height, gamma_dot);
    sum += r * r;
  }
  return sum;
}

// Golden section on log w; returns the best w and its residual.
std::pair<double, double> best_width(const ShearRateProfile& p, double y_sb, double gamma_dot, double w_min, double w_max) {
  const double phi = 0.5 * (std::sqrt(5.0) - 1);
  double a = std::log(w_min), b = std::log(w_max);
  double c = b - phi * (b - a), d = a + phi * (b - a);
  double fc = squared_residual(p, y_sb, std::exp(c), gamma_dot), fd = squared_residual(p, y_sb, std::exp(d), gamma_dot);
  for (int it = 0; it < 60 && b - a > 1e-7; ++it) {
    if (fc <= fd) {
      b = d, d = c, fd = fc;
      c = b - phi * (b - a);
      fc = squared_residual(p, y_sb, std::exp(c), gamma_dot);
    } else {
      a = c, c = d, fc = fd;
      d = a + phi * (b - a);
      fd = squared_residual(p, y_sb, std::exp(d), gamma_dot);
    }
  }
  const double w = std::exp(0.5 * (a + b));
  return {w, squared_residual(p, y_sb, w, gamma_dot)};
}

}  // namespace

BandFit fit_band(const ShearRateProfile& p, double gamma_dot, double w_min, double w_max) {
  BandFit fit;
  if (p.y.empty() || !(p.height > 0)) return fit;
  if (w_max <= 0) w_max = 10 * p.height;
  const double dy = p.height / static_cast<double>(p.y.size());
  double best = std::numeric_limits<double>::infinity();
  // Scan y_sb at a quarter slab, then refine around the best by a finer scan.
  auto scan = [&](double from, double to, double step) {
    for (double y = from; y < to; y += step) {
      const auto [w, r] = best_width(p, y, gamma_dot, w_min, w_max);
      if (r < best) best = r, fit.y_sb = y, fit.w_sb = w;
    }
  };
  scan(0, p.height, 0.25 * dy);
  const double centre = fit.y_sb;
  scan(centre - 0.25 * dy, centre + 0.25 * dy, 0.025 * dy);
  fit.y_sb -= p.height * std::floor(fit.y_sb / p.height);
  double homogeneous = 0;
  std::size_t used = 0;
  for (double r : p.rate)
    if (std::isfinite(r)) homogeneous += (r - gamma_dot) * (r - gamma_dot), ++used;
  if (used == 0) return fit;
  const double n = static_cast<double>(used);
  fit.rms = std::sqrt(best / n);
  fit.homogeneous_rms = std::sqrt(homogeneous / n);
  // A floor far below any measured noise keeps ln(RSS) finite for exact profiles.
  const double floor = n * 1e-24 * gamma_dot * gamma_dot;
  fit.delta_bic = n * std::log((best + floor) / (homogeneous + floor)) + 2 * std::log(n);
  fit.is_homogeneous = fit.w_sb > 0.99 * w_max || fit.w_sb >= p.height || fit.delta_bic >= 0;
  return fit;
}

double peak_inertial_number(const BandFit& fit, double height, double gamma_dot, double diameter, double pressure,
                            double density) {
  const double peak = fit.is_homogeneous ? gamma_dot : band_profile(fit.y_sb, fit.y_sb, fit.w_sb, height, gamma_dot);
  return peak * diameter / std::sqrt(pressure / density);
}

ExponentialDecay fit_exponential_decay(std::span<const double> x, std::span<const double> y) {
  ExponentialDecay fit;
  double n = 0, sx = 0, sy = 0;
  const std::size_t count = std::min(x.size(), y.size());
  for (std::size_t k = 0; k < count; ++k)
    if (y[k] > 0) n += 1, sx += x[k], sy += std::log(y[k]);
  if (n < 3) return fit;
  const double mx = sx / n, my = sy / n;
  double sxx = 0, sxy = 0, syy = 0;
  for (std::size_t k = 0; k < count; ++k)
    if (y[k] > 0) {
      const double dx = x[k] - mx, dy = std::log(y[k]) - my;
      sxx += dx * dx, sxy += dx * dy, syy += dy * dy;
    }
  if (!(sxx > 0)) return fit;
  const double slope = sxy / sxx;
  fit.rate = -slope;
  fit.amplitude = std::exp(my - slope * mx);
  fit.r_squared = syy > 0 ? sxy * sxy / (sxx * syy) : 1.0;
  fit.points = static_cast<std::size_t>(n);
  return fit;
}

double quantile(std::vector<double> values, double q) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values.begin(), values.end());
  const double at = std::clamp(q, 0.0, 1.0) * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(at));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (at - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

}  // namespace vmst::analysis
