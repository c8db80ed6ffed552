#include "vmst/analysis/indentation_fit.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>


namespace vmst::analysis {

namespace {

struct LinearFit {
  std::array<double, 2> coef = {0, 0};
  std::array<double, 2> error = {0, 0};  // one standard error per coefficient
  double rms = 0;
};

// Least squares y = c_0 x_0 (+ c_1 x_1) by the normal equations (one or two columns: all the
// fits here need). Standard errors from sigma^2 (X^T X)^-1, with sigma^2 estimated from the
// residuals, or 1 when the rows are already weighted by known errors.
LinearFit least_squares(const std::vector<double>& x0, const std::vector<double>& x1, const std::vector<double>& y,
                        bool has_unit_variance = false) {
  const bool two = !x1.empty();
  double a00 = 0, a01 = 0, a11 = 0, b0 = 0, b1 = 0;
  for (std::size_t i = 0; i < y.size(); ++i) {
    a00 += x0[i] * x0[i];
    b0 += x0[i] * y[i];
    if (two) {
      a01 += x0[i] * x1[i];
      a11 += x1[i] * x1[i];
      b1 += x1[i] * y[i];
    }
  }
  LinearFit f;
  double inv00, inv11 = 0;
  if (two) {
    const double det = a00 * a11 - a01 * a01;
    f.coef = {(a11 * b0 - a01 * b1) / det, (a00 * b1 - a01 * b0) / det};
    inv00 = a11 / det;
    inv11 = a00 / det;
  } else {
    f.coef = {b0 / a00, 0};
    inv00 = 1 / a00;
  }
  double rss = 0;
  for (std::size_t i = 0; i < y.size(); ++i) {
    const double r = y[i] - f.coef[0] * x0[i] - (two ? f.coef[1] * x1[i] : 0);
    rss += r * r;
  }
  const auto n = static_cast<double>(y.size());
  const double p = two ? 2 : 1;
  f.rms = std::sqrt(rss / n);
  const double s2 = has_unit_variance ? 1.0 : n > p ? rss / (n - p) : 0;
  f.error = {std::sqrt(std::max(0.0, s2 * inv00)), std::sqrt(std::max(0.0, s2 * inv11))};
  return f;
}

void check_sizes(std::span<const double> displacement, std::span<const double> force) {
  if (displacement.size() != force.size())
    throw std::invalid_argument("indentation fit: displacement and force differ in length (" +
                                std::to_string(displacement.size()) + " vs " + std::to_string(force.size()) + ")");
}

// Samples on the virgin loading curve: beyond every earlier displacement.
std::vector<std::size_t> loading_samples(std::span<const double> displacement) {
  std::vector<std::size_t> out;
  double running_max = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < displacement.size(); ++i) {
    if (displacement[i] > running_max) {
      out.push_back(i);
      running_max = displacement[i];
    }
  }
  return out;
}

}  // namespace

HertzFit fit_hertz(std::span<const double> displacement, std::span<const double> force, double r_eff) {
  check_sizes(displacement, force);
  if (!(r_eff > 0)) throw std::invalid_argument("fit_hertz: r_eff must be positive");
  std::vector<std::size_t> idx;
  for (std::size_t i : loading_samples(displacement))
    if (displacement[i] > 0) idx.push_back(i);
  if (idx.size() < 3) throw std::invalid_argument("fit_hertz: fewer than 3 loading samples at positive overlap");
  // F = E (4/3 sqrt(r_eff) xi^1.5) + F_adh (-1): linear in (E_el, F_adh).
  std::vector<double> x0, x1, y;
  for (std::size_t i : idx) {
    const double xi = displacement[i];
    x0.push_back(4.0 / 3.0 * std::sqrt(r_eff) * xi * std::sqrt(xi));
    x1.push_back(-1);
    y.push_back(force[i]);
  }
  const LinearFit f = least_squares(x0, x1, y);
  HertzFit out;
  out.e_el = f.coef[0];
  out.e_el_error = f.error[0];
  out.f_adh = f.coef[1];
  out.f_adh_error = f.error[1];
  out.rms_residual = f.rms;
  out.points = static_cast<int>(idx.size());
  return out;
}

ElastoplasticFit fit_elastoplastic(std::span<const double> displacement, std::span<const double> force,
                                   const ElastoplasticGeometry& geometry) {
  check_sizes(displacement, force);
  if (!(geometry.r_eff > 0) || !(geometry.c_pl > 0) || !(geometry.c_el > 0))
    throw std::invalid_argument("fit_elastoplastic: r_eff, c_pl and c_el must be positive");

  // Split into the virgin curve and elastic branches keyed by their running maximum.
  std::vector<std::size_t> load;
  std::map<double, std::vector<std::size_t>> branch_samples;
  double running_max = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < displacement.size(); ++i) {
    if (displacement[i] > running_max) {
      running_max = displacement[i];
      load.push_back(i);
      branch_samples[running_max].push_back(i);  // the turning point lies on both
    } else if (displacement[i] < running_max) {
      branch_samples[running_max].push_back(i);
    }
  }
  if (load.size() < 3) throw std::invalid_argument("fit_elastoplastic: fewer than 3 loading samples");

  // Loading: F = k_1 xi through the origin, k_1 = sigma_pl c_pl r_eff.
  ElastoplasticFit out;
  {
    std::vector<double> x, y;
    for (std::size_t i : load) {
      x.push_back(displacement[i]);
      y.push_back(force[i]);
    }
    const LinearFit f = least_squares(x, {}, y);
    const double scale = geometry.c_pl * geometry.r_eff;
    out.sigma_pl = f.coef[0] / scale;
    out.sigma_pl_error = f.error[0] / scale;
  }

  // Each elastic branch with at least two samples besides its turning point: F = k_2 xi + c.
  for (const auto& [xi_max, samples] : branch_samples) {
    if (samples.size() < 4) continue;
    std::vector<double> x0, x1, y;
    for (std::size_t i : samples) {
      x0.push_back(displacement[i]);
      x1.push_back(1);
      y.push_back(force[i]);
    }
    const LinearFit f = least_squares(x0, x1, y);
    ElasticBranch b;
    b.xi_max = xi_max;
    b.stiffness = f.coef[0];
    b.stiffness_error = f.error[0];
    b.xi_plastic = -f.coef[1] / f.coef[0];
    b.points = static_cast<int>(samples.size());
    out.branches.push_back(b);
  }
  if (out.branches.empty()) throw std::invalid_argument("fit_elastoplastic: no unloading branch with 3 samples");

  // k_2 = E_el c_el sqrt(r_eff xi_max), weighted by the branches' errors; with perfect data
  // (zero errors) every branch weighs the same.
  bool has_errors = true;
  for (const auto& b : out.branches) has_errors = has_errors && b.stiffness_error > 0;
  double sxx = 0, sxy = 0;
  for (const auto& b : out.branches) {
    const double w = has_errors ? 1 / (b.stiffness_error * b.stiffness_error) : 1;
    const double x = geometry.c_el * std::sqrt(geometry.r_eff * b.xi_max);
    sxx += w * x * x;
    sxy += w * x * b.stiffness;
  }
  out.e_el = sxy / sxx;
  out.e_el_error = has_errors ? 1 / std::sqrt(sxx) : 0;

  // Exponent of k_2 ~ xi_max^n in log-log, weighted by the relative errors.
  out.stiffness_exponent = std::numeric_limits<double>::quiet_NaN();
  out.stiffness_exponent_error = std::numeric_limits<double>::quiet_NaN();
  if (out.branches.size() >= 2) {
    std::vector<double> x0, x1, y;
    for (const auto& b : out.branches) {
      const double w = has_errors ? b.stiffness / b.stiffness_error : 1;  // 1 / error of log k_2
      x0.push_back(w * std::log(b.xi_max));
      x1.push_back(w);
      y.push_back(w * std::log(b.stiffness));
    }
    const LinearFit f = least_squares(x0, x1, y, has_errors);
    out.stiffness_exponent = f.coef[0];
    out.stiffness_exponent_error = f.error[0];
  }
  return out;
}

}  // namespace vmst::analysis
