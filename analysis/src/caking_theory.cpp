#include "vmst/analysis/caking_theory.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace vmst::analysis {

namespace {

constexpr double kSqrt2 = 1.41421356237309504880;
constexpr double kSqrtPi = 1.77245385090551602730;
constexpr double kSqrt2Pi = kSqrt2 * kSqrtPi;

// Gauss-Kronrod 7-15 (Kronrod exact to degree 22, the embedded Gauss rule to degree 13):
// positive nodes, the last one 0; Gauss nodes are the odd-indexed Kronrod nodes.
constexpr std::array<double, 8> kKronrodNodes = {
    0.991455371120812639206854697526329, 0.949107912342758524526189684047851,
    0.864864423359769072789712788640926, 0.741531185599394439863864773280788,
    0.586087235467691130294144845693013, 0.405845151377397166906606412076961,
    0.207784955007898467600689403773245, 0.0};
constexpr std::array<double, 8> kKronrodWeights = {
    0.022935322010529224963732008058970, 0.063092092629978553290700663189204,
    0.104790010322250183839876322541518, 0.140653259715525918745189590510238,
    0.169004726639267902826583426598550, 0.190350578064785409913256402421014,
    0.204432940075298892414161999234649, 0.209482141084727828012999174891714};
constexpr std::array<double, 4> kGaussWeights = {0.129484966168869693270611432679082,
                                                 0.279705391489276667901467771423780,
                                                 0.381830050505118944950369775488975,
                                                 0.417959183673469387755102040816327};

struct Panel {
  double kronrod = 0;
  double error = 0;
};

Panel gauss_kronrod(const std::function<double(double)>& f, double a, double b) {
  const double c = 0.5 * (a + b);
  const double h = 0.5 * (b - a);
  const double fc = f(c);
  double k = kKronrodWeights[7] * fc;
  double g = kGaussWeights[3] * fc;
  for (int i = 0; i < 7; ++i) {
    const double dx = h * kKronrodNodes[static_cast<std::size_t>(i)];
    const double sum = f(c - dx) + f(c + dx);
    k += kKronrodWeights[static_cast<std::size_t>(i)] * sum;
    if (i % 2 == 1) g += kGaussWeights[static_cast<std::size_t>(i / 2)] * sum;
  }
  return {k * h, std::abs((k - g) * h)};
}

// Adaptive bisection until the Kronrod-Gauss difference of a panel is below its share of
// the absolute tolerance (depth-limited; the error estimate is pessimistic for smooth f).
double integrate(const std::function<double(double)>& f, double a, double b, double abs_tol, int depth) {
  const Panel p = gauss_kronrod(f, a, b);
  if (p.error <= abs_tol || depth == 0) return p.kronrod;
  const double c = 0.5 * (a + b);
  return integrate(f, a, c, 0.5 * abs_tol, depth - 1) + integrate(f, c, b, 0.5 * abs_tol, depth - 1);
}

// Integral over [-L_y/2, L_y/2] split where the integrand changes: the band centre, a few
// widths out, and where G t_c = 1 (the accommodation front).
double integrate_over_cell(const std::function<double(double)>& f, const ShearBandGeometry& g, double w_sb,
                           double t_c, double rel_tol) {
  const double lo = -0.5 * g.l_y;
  const double hi = 0.5 * g.l_y;
  std::vector<double> cuts = {lo, hi, g.y_sb, g.y_sb - 8 * w_sb, g.y_sb + 8 * w_sb};
  const double g_max_t_c = band_shear_rate(g, w_sb, g.y_sb) * t_c;
  if (std::isfinite(g_max_t_c) && g_max_t_c > 1) {
    const double dy = w_sb * std::sqrt(2 * std::log(g_max_t_c));
    cuts.push_back(g.y_sb - dy);
    cuts.push_back(g.y_sb + dy);
  }
  std::vector<double> points;
  for (double y : cuts) points.push_back(std::clamp(y, lo, hi));
  std::sort(points.begin(), points.end());
  points.erase(std::unique(points.begin(), points.end()), points.end());

  // A first pass sets the scale of the absolute tolerance (the integrand is positive).
  double rough = 0;
  for (std::size_t i = 1; i < points.size(); ++i) rough += gauss_kronrod(f, points[i - 1], points[i]).kronrod;
  const double abs_tol = rel_tol * std::abs(rough) / static_cast<double>(points.size());
  double sum = 0;
  for (std::size_t i = 1; i < points.size(); ++i) sum += integrate(f, points[i - 1], points[i], abs_tol, 30);
  return sum;
}

// int_{-L/2}^{L/2} exp(-(y - y_sb)^2 / (2 s^2)) dy / (sqrt(2 pi) s)
double gaussian_mass(double l_y, double y_sb, double s) {
  return 0.5 * (std::erf((0.5 * l_y - y_sb) / (kSqrt2 * s)) + std::erf((0.5 * l_y + y_sb) / (kSqrt2 * s)));
}

void check_positive(std::vector<std::string>& out, const char* name, double v) {
  if (!(v > 0) || !std::isfinite(v)) out.push_back(std::string(name) + ": must be positive and finite");
}

}  // namespace

std::vector<std::string> CakingRheologyParams::validate() const {
  std::vector<std::string> out;
  if (!(tau_0 >= 0) || !std::isfinite(tau_0)) out.push_back("tau_0: must be >= 0 and finite");
  if (!(tau_0 + tau_1 >= 0) || !std::isfinite(tau_1)) out.push_back("tau_1: tau_0 + tau_1 must be >= 0");
  if (!(b_0 >= 0) || !std::isfinite(b_0)) out.push_back("b_0: must be >= 0 and finite");
  if (!(b_0 + b_1 >= 0) || !std::isfinite(b_1)) out.push_back("b_1: b_0 + b_1 must be >= 0");
  check_positive(out, "mass", mass);
  check_positive(out, "pressure", pressure);
  if (!(t_c >= 0)) out.push_back("t_c: must be >= 0 (infinity allowed)");
  return out;
}

std::vector<std::string> ShearBandGeometry::validate() const {
  std::vector<std::string> out;
  check_positive(out, "l_x", l_x);
  check_positive(out, "l_y", l_y);
  check_positive(out, "gamma_dot", gamma_dot);
  if (!(std::abs(y_sb) <= 0.5 * l_y)) out.push_back("y_sb: must lie in [-l_y/2, l_y/2]");
  return out;
}

double accommodated_fraction(double shear_rate, double t_c) {
  if (t_c == 0) return 1;
  if (!(shear_rate > 0)) return 1;  // a layer at rest ages fully
  return -std::expm1(-1 / (shear_rate * t_c));
}

double local_shear_stress(const CakingRheologyParams& p, double shear_rate) {
  const double a = accommodated_fraction(shear_rate, p.t_c);
  return p.tau_0 + p.tau_1 * a + (p.b_0 + p.b_1 * a) * std::sqrt(p.mass * p.pressure) * shear_rate;
}

double band_shear_rate(const ShearBandGeometry& g, double w_sb, double y) {
  const double amplitude = g.gamma_dot * g.l_y / (kSqrt2Pi * w_sb * std::erf(g.l_y / (2 * kSqrt2 * w_sb)));
  const double u = (y - g.y_sb) / w_sb;
  return amplitude * std::exp(-0.5 * u * u);
}

double dissipation_rate(const CakingRheologyParams& p, const ShearBandGeometry& g, double w_sb) {
  const auto integrand = [&](double y) {
    const double rate = band_shear_rate(g, w_sb, y);
    return local_shear_stress(p, rate) * rate;
  };
  return g.l_x * integrate_over_cell(integrand, g, w_sb, p.t_c, 1e-11);
}

double dissipation_rate_limit(const CakingRheologyParams& p, const ShearBandGeometry& g, double w_sb,
                              CakingLimit limit) {
  const bool adhesive = limit == CakingLimit::kAdhesionDominated;
  const double tau = adhesive ? p.tau_0 + p.tau_1 : p.tau_0;
  const double b = adhesive ? p.b_0 + p.b_1 : p.b_0;
  const double amplitude = g.gamma_dot * g.l_y / (kSqrt2Pi * w_sb * std::erf(g.l_y / (2 * kSqrt2 * w_sb)));
  // int G dy: a Gaussian of width w; int G^2 dy: one of width w / sqrt 2.
  const double int_g = amplitude * kSqrt2Pi * w_sb * gaussian_mass(g.l_y, g.y_sb, w_sb);
  const double s2 = w_sb / kSqrt2;
  const double int_g2 = amplitude * amplitude * kSqrt2Pi * s2 * gaussian_mass(g.l_y, g.y_sb, s2);
  return g.l_x * (tau * int_g + b * std::sqrt(p.mass * p.pressure) * int_g2);
}

double dissipation_rate_homogeneous(const CakingRheologyParams& p, const ShearBandGeometry& g) {
  return g.l_x * g.l_y * local_shear_stress(p, g.gamma_dot) * g.gamma_dot;
}

BandMinimum minimise_band_width(const std::function<double(double)>& e_of_w, const BandSearchOptions& opt) {
  const int n = std::max(opt.grid_points, 3);
  const double log_lo = std::log(opt.w_min);
  const double log_hi = std::log(opt.w_max);
  std::vector<double> log_w(static_cast<std::size_t>(n));
  std::vector<double> e(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    log_w[k] = log_lo + (log_hi - log_lo) * i / (n - 1);
    e[k] = e_of_w(std::exp(log_w[k]));
  }
  BandMinimum best;
  best.e_dis = e.back();
  double best_e = std::numeric_limits<double>::infinity();
  const double golden = 0.5 * (std::sqrt(5.0) - 1);
  for (std::size_t i = 1; i + 1 < e.size(); ++i) {
    if (!(e[i - 1] > e[i] && e[i] <= e[i + 1])) continue;
    // Golden section on log w inside the bracket [w_{i-1}, w_{i+1}].
    double a = log_w[i - 1];
    double b = log_w[i + 1];
    double x1 = b - golden * (b - a);
    double x2 = a + golden * (b - a);
    double f1 = e_of_w(std::exp(x1));
    double f2 = e_of_w(std::exp(x2));
    while (b - a > opt.tolerance) {
      if (f1 <= f2) {
        b = x2, x2 = x1, f2 = f1;
        x1 = b - golden * (b - a);
        f1 = e_of_w(std::exp(x1));
      } else {
        a = x1, x1 = x2, f1 = f2;
        x2 = a + golden * (b - a);
        f2 = e_of_w(std::exp(x2));
      }
    }
    const double w = std::exp(0.5 * (a + b));
    const double f = e_of_w(w);
    if (f < best_e) {
      best_e = f;
      best.has_finite_minimum = true;
      best.w_sb = w;
      best.e_dis = f;
    }
  }
  return best;
}

BandMinimum predicted_band_width(const CakingRheologyParams& p, const ShearBandGeometry& g,
                                 const BandSearchOptions& opt) {
  BandSearchOptions o = opt;
  if (o.w_max <= 0) o.w_max = 10 * g.l_y;
  BandMinimum m = minimise_band_width([&](double w) { return dissipation_rate(p, g, w); }, o);
  m.e_homogeneous = dissipation_rate_homogeneous(p, g);
  return m;
}

}  // namespace vmst::analysis
