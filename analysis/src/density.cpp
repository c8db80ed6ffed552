#include "vmst/analysis/density.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace vmst::analysis {
namespace {

// I0(x) exp(-x), finite for every x >= 0.
double bessel_i0_scaled(double x) {
  if (x < 30.0) return std::cyl_bessel_i(0.0, x) * std::exp(-x);
  const double t = 1.0 / x;  // asymptotic series, relative error < 1e-9 here
  return (1.0 + t / 8.0 + 9.0 * t * t / 128.0 + 225.0 * t * t * t / 3072.0) /
         std::sqrt(2.0 * std::numbers::pi * x);
}

}  // namespace

std::vector<std::string> DensityParams::validate() const {
  std::vector<std::string> p;
  if (!(w > 0)) p.push_back("density: w must be > 0 [m]");
  if (r.empty() || z.empty()) p.push_back("density: empty grid");
  if (!std::is_sorted(r.begin(), r.end()) || (!r.empty() && r.front() < 0))
    p.push_back("density: r must be ascending and >= 0");
  if (!std::is_sorted(z.begin(), z.end())) p.push_back("density: z must be ascending");
  return p;
}

std::vector<double> linspace(double from, double to, std::size_t count) {
  std::vector<double> g(count);
  for (std::size_t i = 0; i < count; ++i)
    g[i] = count > 1 ? from + (to - from) * double(i) / double(count - 1) : from;
  return g;
}

DensityField coarse_grain(const ParticleTable& particles, const DensityParams& params) {
  if (auto p = params.validate(); !p.empty()) throw std::invalid_argument(p.front());
  DensityField f{params.r, params.z, {}, {}};
  const std::size_t nr = f.r.size(), nz = f.z.size();
  f.number.assign(nr * nz, 0.0);
  f.packing.assign(nr * nz, 0.0);
  const double w = params.w, w2 = w * w, cut = 6.0 * w;
  const double norm = 1.0 / (std::sqrt(2.0 * std::numbers::pi) * w * 2.0 * std::numbers::pi * w2);
#pragma omp parallel
  {
    std::vector<double> number(nr * nz, 0.0), packing(nr * nz, 0.0), gz(nz), gr(nr);
#pragma omp for schedule(static) nowait
    for (std::size_t i = 0; i < particles.size(); ++i) {
      const double ri = std::hypot(particles.x[i] - params.axis_x, particles.y[i] - params.axis_y),
                   zi = particles.z[i];
      const double vi = 4.0 / 3.0 * std::numbers::pi * std::pow(particles.radius[i], 3);
      const std::size_t z0 = std::size_t(std::lower_bound(f.z.begin(), f.z.end(), zi - cut) - f.z.begin());
      const std::size_t z1 = std::size_t(std::upper_bound(f.z.begin(), f.z.end(), zi + cut) - f.z.begin());
      const std::size_t r0 = std::size_t(std::lower_bound(f.r.begin(), f.r.end(), ri - cut) - f.r.begin());
      const std::size_t r1 = std::size_t(std::upper_bound(f.r.begin(), f.r.end(), ri + cut) - f.r.begin());
      for (std::size_t a = z0; a < z1; ++a) gz[a] = std::exp(-(f.z[a] - zi) * (f.z[a] - zi) / (2 * w2));
      for (std::size_t b = r0; b < r1; ++b)
        gr[b] = std::exp(-(f.r[b] - ri) * (f.r[b] - ri) / (2 * w2)) * bessel_i0_scaled(f.r[b] * ri / w2);
      for (std::size_t a = z0; a < z1; ++a)
        for (std::size_t b = r0; b < r1; ++b) {
          const double k = norm * gz[a] * gr[b];
          number[a * nr + b] += k;
          packing[a * nr + b] += k * vi;
        }
    }
#pragma omp critical
    for (std::size_t q = 0; q < nr * nz; ++q) f.number[q] += number[q], f.packing[q] += packing[q];
  }
  return f;
}

double integrate_cylindrical(const DensityField& field, std::span<const double> values) {
  const std::size_t nr = field.r.size(), nz = field.z.size();
  auto weights = [](const std::vector<double>& g) {
    std::vector<double> w(g.size(), 0.0);
    for (std::size_t i = 0; i + 1 < g.size(); ++i) {
      const double h = g[i + 1] - g[i];
      w[i] += 0.5 * h, w[i + 1] += 0.5 * h;
    }
    return w;
  };
  const auto wr = weights(field.r), wz = weights(field.z);
  double total = 0;
  for (std::size_t a = 0; a < nz; ++a)
    for (std::size_t b = 0; b < nr; ++b)
      total += values[a * nr + b] * 2.0 * std::numbers::pi * field.r[b] * wr[b] * wz[a];
  return total;
}

}  // namespace vmst::analysis
