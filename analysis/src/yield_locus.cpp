#include "vmst/analysis/yield_locus.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace vmst::analysis {

Flowability jenike_class(double ff_c) {
  if (!(ff_c >= 1)) return Flowability::not_flowing;
  if (ff_c < 2) return Flowability::very_cohesive;
  if (ff_c < 4) return Flowability::cohesive;
  if (ff_c < 10) return Flowability::easy_flowing;
  return Flowability::free_flowing;
}

std::string_view name(Flowability f) {
  switch (f) {
    case Flowability::not_flowing: return "not flowing";
    case Flowability::very_cohesive: return "very cohesive";
    case Flowability::cohesive: return "cohesive";
    case Flowability::easy_flowing: return "easy flowing";
    case Flowability::free_flowing: return "free flowing";
  }
  return "?";
}

YieldLocus yield_locus(StressPoint preshear, std::span<const StressPoint> failure) {
  YieldLocus y;
  const double n = static_cast<double>(failure.size());
  if (failure.size() < 2) return y;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const StressPoint& p : failure) sx += p.sigma, sy += p.tau, sxx += p.sigma * p.sigma, sxy += p.sigma * p.tau;
  const double det = n * sxx - sx * sx;
  if (!(det > 1e-12 * sxx * n)) return y;
  const double mu = (n * sxy - sx * sy) / det;
  const double c = (sy - mu * sx) / n;
  y.cohesion = c;
  y.friction_angle = std::atan(mu);
  const double root = std::sqrt(1 + mu * mu);
  // A circle centred at (s, 0) is tangent to tau = c + mu sigma when its radius is (mu s + c)/root.
  // A cohesion at round-off level of the stresses is none.
  const bool is_cohesive = c > 1e-12 * std::abs(preshear.sigma);
  y.sigma_c = is_cohesive ? 2 * c / (root - mu) : 0;
  // Through the preshear point: (sigma_pre - s)^2 + tau_pre^2 = ((mu s + c)/root)^2, a quadratic in s.
  const double a2 = 1 - mu * mu / (1 + mu * mu);
  const double a1 = -2 * preshear.sigma - 2 * mu * c / (1 + mu * mu);
  const double a0 = preshear.sigma * preshear.sigma + preshear.tau * preshear.tau - c * c / (1 + mu * mu);
  // The preshear point on the locus itself gives a double root: round-off may make it negative.
  double disc = a1 * a1 - 4 * a2 * a0;
  if (disc < -1e-9 * a1 * a1) return y;
  disc = std::max(disc, 0.0);
  const double s_plus = (-a1 + std::sqrt(disc)) / (2 * a2), s_minus = (-a1 - std::sqrt(disc)) / (2 * a2);
  // The normal to the locus through the preshear point meets the axis at sigma_pre + mu tau_pre.
  const double guess = preshear.sigma + mu * preshear.tau;
  const double s = std::abs(s_plus - guess) < std::abs(s_minus - guess) ? s_plus : s_minus;
  const double radius = (mu * s + c) / root;
  if (!(radius > 0) || !(s > 0)) return y;
  y.sigma_1 = s + radius;
  y.sigma_2 = s - radius;
  y.effective_angle = std::asin(std::min(1.0, radius / s));
  y.ff_c = y.sigma_c > 0 ? y.sigma_1 / y.sigma_c : std::numeric_limits<double>::infinity();
  y.flowability = jenike_class(y.ff_c);
  y.is_valid = true;
  return y;
}

}  // namespace vmst::analysis
