#include "vmst/analysis/kinematics.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <stdexcept>

namespace vmst::analysis {

AxisFit fit_axis(std::span<const StepPairs> steps, double bin_height, double min_chord) {
  if (!(bin_height > 0)) throw std::invalid_argument("fit_axis: bin_height must be > 0 [m]");
  // Per bin: normal equations of d . c = (|p2|^2 - |p1|^2) / 2; globally the same with
  // c = c0 + t z, four unknowns.
  struct Bin {
    Eigen::Matrix2d m = Eigen::Matrix2d::Zero();
    Eigen::Vector2d v = Eigen::Vector2d::Zero();
    double weight = 0;
  };
  std::map<long, Bin> bins;
  Eigen::Matrix4d a = Eigen::Matrix4d::Zero();
  Eigen::Vector4d rhs = Eigen::Vector4d::Zero();
  for (const auto& step : steps)
    for (std::size_t i = 0; i < step.links->target.size(); ++i) {
      const std::int64_t j = step.links->target[i];
      if (j < 0) continue;
      const double x1 = step.a->x[i], y1 = step.a->y[i], x2 = step.b->x[std::size_t(j)],
                   y2 = step.b->y[std::size_t(j)];
      const double dx = x2 - x1, dy = y2 - y1;
      if (std::hypot(dx, dy) < min_chord) continue;
      const double zm = 0.5 * (step.a->z[i] + step.b->z[std::size_t(j)]);
      const double q = 0.5 * (x2 * x2 + y2 * y2 - x1 * x1 - y1 * y1);
      Bin& bin = bins[long(std::floor(zm / bin_height))];
      const Eigen::Vector2d d(dx, dy);
      bin.m += d * d.transpose();
      bin.v += d * q;
      bin.weight += dx * dx + dy * dy;
      const Eigen::Vector4d g(dx, dy, dx * zm, dy * zm);
      a += g * g.transpose();
      rhs += g * q;
    }
  AxisFit fit;
  for (const auto& [index, bin] : bins) {
    if (std::abs(bin.m.determinant()) <= 1e-12 * bin.m.squaredNorm()) continue;
    const Eigen::Vector2d c = bin.m.ldlt().solve(bin.v);
    fit.z.push_back((double(index) + 0.5) * bin_height);
    fit.x.push_back(c.x());
    fit.y.push_back(c.y());
    fit.weight.push_back(bin.weight);
  }
  const Eigen::Vector4d s = a.ldlt().solve(rhs);
  fit.x0 = s[0], fit.y0 = s[1], fit.tx = s[2], fit.ty = s[3];
  return fit;
}

AngularDisplacement normalized_angular_displacement(const ParticleTable& a, const ParticleTable& b,
                                                    const Links& links, const AxisFit& axis, double lower,
                                                    double upper) {
  if (upper == lower)
    throw std::invalid_argument("angular displacement: upper and lower piston rotations are equal");
  AngularDisplacement d;
  for (std::size_t i = 0; i < links.target.size(); ++i) {
    const std::int64_t j = links.target[i];
    if (j < 0) continue;
    const double zm = 0.5 * (a.z[i] + b.z[std::size_t(j)]);
    const auto c = axis.centre(zm);
    const double x1 = a.x[i] - c[0], y1 = a.y[i] - c[1];
    const double x2 = b.x[std::size_t(j)] - c[0], y2 = b.y[std::size_t(j)] - c[1];
    const double dphi = std::atan2(x1 * y2 - y1 * x2, x1 * x2 + y1 * y2);
    d.r.push_back(0.5 * (std::hypot(x1, y1) + std::hypot(x2, y2)));
    d.z.push_back(zm);
    d.v.push_back((dphi - lower) / (upper - lower));
    d.weight.push_back(std::pow(d.r.back() * (upper - lower), 2));
    d.row.push_back(std::int64_t(i));
  }
  return d;
}

bool is_band_in_bed(const ErfFit& fit, double z_low, double z_high) {
  return fit.converged && fit.w_sb < z_high - z_low && fit.z_sb > z_low - fit.w_sb && fit.z_sb < z_high + fit.w_sb;
}

ErfFit fit_erf(std::span<const double> z, std::span<const double> v, std::span<const double> weight) {
  ErfFit fit;
  fit.n = z.size();
  if (z.size() < 3 || z.size() != v.size()) return fit;
  if (!weight.empty() && weight.size() != z.size())
    throw std::invalid_argument("fit_erf: one weight per point, or none");
  const auto w = [&](std::size_t i) { return weight.empty() ? 1.0 : weight[i]; };
  // Start: centre and spread of the points in the transition (0.16 < v < 0.84 is z_sb -+ w_sb).
  double lo = z[0], hi = z[0], sum = 0, sum2 = 0;
  std::size_t count = 0;
  for (std::size_t i = 0; i < z.size(); ++i) {
    lo = std::min(lo, z[i]), hi = std::max(hi, z[i]);
    if (v[i] > 0.16 && v[i] < 0.84) sum += z[i], sum2 += z[i] * z[i], ++count;
  }
  double p[2] = {count ? sum / double(count) : 0.5 * (lo + hi), (hi - lo) / 10};
  if (count > 2)
    p[1] =
        std::max(p[1] * 0.05, std::sqrt(std::max(0.0, sum2 / double(count) - p[0] * p[0])) * std::sqrt(3.0));
  // Sum of squared residuals r = v - f and, on request, the normal equations J^T J, J^T r
  // with J = df/dp (accumulated directly: two parameters, any number of points).
  auto evaluate = [&](const double* q, Eigen::Matrix2d* jtj, Eigen::Vector2d* jtr) {
    double ssr = 0;
    if (jtj) jtj->setZero(), jtr->setZero();
    for (std::size_t i = 0; i < z.size(); ++i) {
      const double u = (z[i] - q[0]) / q[1];
      const double r = v[i] - (0.5 + 0.5 * std::erf(u));
      ssr += w(i) * r * r;
      if (jtj) {
        const double g = std::exp(-u * u) / std::sqrt(std::numbers::pi) / q[1];
        const Eigen::Vector2d j(-g, -g * u);  // d f / d z_sb, d f / d w_sb
        *jtj += w(i) * j * j.transpose();
        *jtr += w(i) * j * r;
      }
    }
    return ssr;
  };
  Eigen::Matrix2d jtj;
  Eigen::Vector2d jtr;
  double ssr = evaluate(p, &jtj, &jtr), lambda = 1e-3;
  for (int it = 0; it < 200; ++it) {
    Eigen::Matrix2d damped = jtj;
    damped.diagonal() *= 1 + lambda;
    const Eigen::Vector2d step = damped.ldlt().solve(jtr);  // Gauss-Newton on |r - J step|^2
    const double q[2] = {p[0] + step[0], std::max(p[1] + step[1], 1e-3 * std::abs(p[1]))};
    const double trial = evaluate(q, nullptr, nullptr);
    if (trial < ssr) {
      const bool small =
          std::abs(step[0]) < 1e-10 * (std::abs(p[0]) + p[1]) && std::abs(step[1]) < 1e-10 * p[1];
      p[0] = q[0], p[1] = q[1];
      ssr = evaluate(p, &jtj, &jtr);
      lambda = std::max(1e-12, lambda / 10);
      if (small || ssr == 0) {
        fit.converged = true;
        break;
      }
    } else {
      lambda *= 10;
      if (lambda > 1e12) {
        fit.converged = true;  // no step lowers the residual any more: at the minimum
        break;
      }
    }
  }
  fit.z_sb = p[0], fit.w_sb = p[1];
  const double dof = std::max<double>(1.0, double(z.size()) - 2.0);
  // Weights are relative inverse variances: the residual scatter sets their scale, and the RMS
  // is of the weight-normalized residuals, as unweighted.
  double weight_sum = 0;
  for (std::size_t i = 0; i < z.size(); ++i) weight_sum += w(i);
  fit.rms = std::sqrt(ssr / weight_sum);
  const Eigen::Matrix2d cov = jtj.inverse() * (ssr / dof);
  fit.sigma_z_sb = std::sqrt(std::max(0.0, cov(0, 0)));
  fit.sigma_w_sb = std::sqrt(std::max(0.0, cov(1, 1)));
  return fit;
}

ShearBandProfile fit_shear_band(const AngularDisplacement& d, double bin_width, std::size_t min_points) {
  if (!(bin_width > 0)) throw std::invalid_argument("fit_shear_band: bin_width must be > 0 [m]");
  struct Points {
    std::vector<double> z, v, weight;
  };
  std::map<long, Points> bins;
  const bool is_weighted = d.weight.size() == d.r.size();
  for (std::size_t i = 0; i < d.r.size(); ++i) {
    Points& points = bins[long(std::floor(d.r[i] / bin_width))];
    points.z.push_back(d.z[i]);
    points.v.push_back(d.v[i]);
    if (is_weighted) points.weight.push_back(d.weight[i]);
  }
  ShearBandProfile out;
  for (const auto& [bin, points] : bins) {
    if (points.z.size() < min_points) continue;
    out.r.push_back((double(bin) + 0.5) * bin_width);
    out.fit.push_back(fit_erf(points.z, points.v, points.weight));
  }
  return out;
}

}  // namespace vmst::analysis
