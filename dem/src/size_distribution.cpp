#include "vmst/dem/size_distribution.h"

#include <algorithm>
#include <cmath>

namespace vmst::dem {
namespace {

// Inverse of the standard normal CDF (Acklam's rational approximation, refined by one
// Halley step to full double precision).
double inverse_normal_cdf(double p) {
  static constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                                 1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                                 6.680131188771972e+01,  -1.328068155288572e+01};
  static constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                                 -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                                 3.754408661907416e+00};
  constexpr double p_low = 0.02425;
  double x = 0;
  if (p < p_low) {
    const double q = std::sqrt(-2 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else if (p <= 1 - p_low) {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  } else {
    const double q = std::sqrt(-2 * std::log(1 - p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  const double e = 0.5 * std::erfc(-x / std::sqrt(2.0)) - p;
  const double u = e * std::sqrt(2 * M_PI) * std::exp(x * x / 2);
  return x - u / (1 + x * u / 2);
}

double normal_cdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

}  // namespace

std::vector<std::string> SizeDistribution::validate() const {
  std::vector<std::string> problems;
  auto positive = [&](double value, const char* name) {
    if (!(value > 0) || !std::isfinite(value)) problems.push_back(std::string(name) + " must be positive and finite");
  };
  switch (kind) {
    case Kind::uniform:
      positive(d_min, "d_min");
      positive(d_max, "d_max");
      if (d_max < d_min) problems.push_back("d_max must not be below d_min");
      break;
    case Kind::lognormal:
      positive(median, "median");
      if (!(geometric_sd > 1)) problems.push_back("geometric_sd must be > 1");
      if (d_min < 0 || d_max < 0) problems.push_back("d_min and d_max must not be negative");
      if (d_max > 0 && d_max <= d_min) problems.push_back("d_max must exceed d_min");
      if (d_max > 0 && (median < d_min || median > d_max))
        problems.push_back("median must lie within [d_min, d_max]");
      break;
    case Kind::tabulated: {
      if (table_diameter.size() < 2) problems.push_back("table_diameter needs at least two entries");
      if (table_diameter.size() != table_cumulative.size())
        problems.push_back("table_diameter and table_cumulative must have the same length");
      for (std::size_t k = 0; k < table_diameter.size(); ++k) {
        if (!(table_diameter[k] > 0)) problems.push_back("table_diameter[" + std::to_string(k) + "] must be positive");
        if (k > 0 && !(table_diameter[k] > table_diameter[k - 1]))
          problems.push_back("table_diameter must be strictly ascending at " + std::to_string(k));
      }
      for (std::size_t k = 0; k < table_cumulative.size(); ++k)
        if (k > 0 && !(table_cumulative[k] >= table_cumulative[k - 1]))
          problems.push_back("table_cumulative must be ascending at " + std::to_string(k));
      if (!table_cumulative.empty() && (table_cumulative.front() != 0 || table_cumulative.back() != 1))
        problems.push_back("table_cumulative must start at 0 and end at 1");
      if (d_min < 0 || d_max < 0) problems.push_back("d_min and d_max must not be negative");
      if (d_max > 0 && d_max <= d_min) problems.push_back("d_max must exceed d_min");
      if (problems.empty() && !(table_cdf(d_max > 0 ? d_max : table_diameter.back()) > table_cdf(d_min)))
        problems.push_back("d_min and d_max leave no part of the table to draw from");
      break;
    }
  }
  return problems;
}

double SizeDistribution::diameter_at(double u) const {
  switch (kind) {
    case Kind::uniform:
      return d_min + u * (d_max - d_min);
    case Kind::lognormal: {
      // Sample within the truncation by mapping u onto the CDF range [F(d_min), F(d_max)].
      const double s = std::log(geometric_sd);
      const double lo = d_min > 0 ? normal_cdf(std::log(d_min / median) / s) : 0.0;
      const double hi = d_max > 0 ? normal_cdf(std::log(d_max / median) / s) : 1.0;
      const double p = std::clamp(lo + u * (hi - lo), 1e-300, 1 - 1e-16);
      return median * std::exp(s * inverse_normal_cdf(p));
    }
    case Kind::tabulated: {
      // Truncated as the lognormal is: u mapped onto the CDF range [F(d_min), F(d_max)], then
      // the piecewise-linear inverse; the clamp only removes round-off at the cut.
      const double lo = d_min > 0 ? table_cdf(d_min) : 0.0;
      const double hi = d_max > 0 ? table_cdf(d_max) : 1.0;
      const double p = lo + u * (hi - lo);
      const auto it = std::upper_bound(table_cumulative.begin(), table_cumulative.end(), p);
      const std::size_t k = std::clamp<std::size_t>(it - table_cumulative.begin(), 1, table_cumulative.size() - 1);
      const double c0 = table_cumulative[k - 1], c1 = table_cumulative[k];
      const double t = c1 > c0 ? (p - c0) / (c1 - c0) : 0.0;
      const double d = table_diameter[k - 1] + t * (table_diameter[k] - table_diameter[k - 1]);
      return std::clamp(d, smallest(), largest());
    }
  }
  return 0;
}

double SizeDistribution::table_cdf(double d) const {
  if (d <= table_diameter.front()) return 0.0;
  for (std::size_t k = 1; k < table_diameter.size(); ++k)
    if (d <= table_diameter[k]) {
      const double a = table_diameter[k - 1], b = table_diameter[k];
      return table_cumulative[k - 1] + (d - a) / (b - a) * (table_cumulative[k] - table_cumulative[k - 1]);
    }
  return 1.0;
}

double SizeDistribution::largest() const {
  switch (kind) {
    case Kind::uniform: return d_max;
    case Kind::lognormal: return d_max > 0 ? d_max : diameter_at(1 - 1e-9);
    case Kind::tabulated: return d_max > 0 ? std::min(d_max, table_diameter.back()) : table_diameter.back();
  }
  return 0;
}

double SizeDistribution::smallest() const {
  switch (kind) {
    case Kind::uniform: return d_min;
    case Kind::lognormal: return d_min > 0 ? d_min : diameter_at(1e-9);
    case Kind::tabulated: return std::max(d_min, table_diameter.front());
  }
  return 0;
}

SizeDistribution SizeDistribution::from_x10_x50_x90(double x10, double x50, double x90) {
  SizeDistribution result;
  result.kind = Kind::tabulated;
  result.d_min = result.d_max = 0;  // the whole table: no truncation
  const double x0 = std::max(x10 - (x50 - x10) * 0.1 / 0.4, 0.05 * x10);
  const double x100 = x90 + (x90 - x50) * 0.1 / 0.4;
  result.table_diameter = {x0, x10, x50, x90, x100};
  result.table_cumulative = {0.0, 0.1, 0.5, 0.9, 1.0};
  return result;
}

std::vector<double> sample_diameters(const SizeDistribution& distribution, std::size_t n, std::uint64_t seed) {
  std::mt19937_64 generator(seed);
  std::vector<double> diameters(n);
  // Draw u from 53 random bits ourselves: std::uniform_real_distribution is not specified
  // bit-for-bit across standard libraries.
  for (auto& d : diameters) {
    const double u = static_cast<double>(generator() >> 11) * 0x1.0p-53;
    d = distribution.diameter_at(u);
  }
  return diameters;
}

}  // namespace vmst::dem
