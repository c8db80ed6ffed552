#include "vmst/dem/contact/friction.h"

#include "checks.h"

namespace vmst::dem::contact {

std::vector<std::string> FrictionParams::validate() const {
  detail::Problems p;
  detail::require_positive(p, "k_t", k_t);
  detail::require_non_negative(p, "gamma_t_ratio", gamma_t_ratio);
  detail::require_non_negative(p, "mu", mu);
  detail::require_positive(p, "k_r", k_r);
  detail::require_non_negative(p, "gamma_r_ratio", gamma_r_ratio);
  detail::require_non_negative(p, "mu_r", mu_r);
  detail::require_non_negative(p, "mu_r_load", mu_r_load);
  detail::require_positive(p, "k_o", k_o);
  detail::require_non_negative(p, "gamma_o_ratio", gamma_o_ratio);
  detail::require_non_negative(p, "mu_o", mu_o);
  return p;
}

FrictionParams glass_bead_friction(double e_el, double x50, double mu) {
  const double k = 2.0 / 7.0 * (4.0 / 3.0 * e_el * x50 / 2);
  return {.k_t = k, .gamma_t_ratio = 2, .mu = mu, .k_r = k, .gamma_r_ratio = 2, .mu_r = 0, .mu_r_load = 1,
          .k_o = k, .gamma_o_ratio = 2, .mu_o = mu};
}

FrictionParams caking_2d_friction(double k_n) {
  const double k = k_n / 2;
  return {.k_t = k, .gamma_t_ratio = 2, .mu = 0.5, .k_r = k, .gamma_r_ratio = 2, .mu_r = 0.1, .mu_r_load = 0,
          .k_o = k, .gamma_o_ratio = 2, .mu_o = 0.5};
}

FrictionParams mix(const FrictionParams& a, const FrictionParams& b) {
  using detail::arithmetic_mean;
  using detail::harmonic_mean;
  return {.k_t = harmonic_mean(a.k_t, b.k_t),
          .gamma_t_ratio = arithmetic_mean(a.gamma_t_ratio, b.gamma_t_ratio),
          .mu = arithmetic_mean(a.mu, b.mu),
          .k_r = harmonic_mean(a.k_r, b.k_r),
          .gamma_r_ratio = arithmetic_mean(a.gamma_r_ratio, b.gamma_r_ratio),
          .mu_r = arithmetic_mean(a.mu_r, b.mu_r),
          .mu_r_load = arithmetic_mean(a.mu_r_load, b.mu_r_load),
          .k_o = harmonic_mean(a.k_o, b.k_o),
          .gamma_o_ratio = arithmetic_mean(a.gamma_o_ratio, b.gamma_o_ratio),
          .mu_o = arithmetic_mean(a.mu_o, b.mu_o)};
}

}  // namespace vmst::dem::contact
