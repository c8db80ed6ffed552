#include "vmst/dem/contact/elastoplastic_cement.h"

#include "checks.h"

namespace vmst::dem::contact {

std::vector<std::string> ElastoplasticCementParams::validate() const {
  detail::Problems p;
  detail::require_positive(p, "e_el", e_el);
  detail::require_positive(p, "c_el", c_el);
  detail::require_positive(p, "sigma_pl", sigma_pl);
  detail::require_positive(p, "c_pl", c_pl);
  detail::require_non_negative(p, "damping", damping);
  detail::require_non_negative(p, "sigma_adh", sigma_adh);
  detail::require_non_negative(p, "chi_adh", chi_adh);
  detail::require_non_negative(p, "sigma_cem", sigma_cem);
  detail::require_non_negative(p, "chi_cem", chi_cem);
  detail::require_time(p, "t_c", t_c);
  return p;
}

ElastoplasticCementParams mix(const ElastoplasticCementParams& a, const ElastoplasticCementParams& b) {
  using detail::arithmetic_mean;
  using detail::geometric_mean;
  using detail::harmonic_mean;
  return {.e_el = harmonic_mean(a.e_el, b.e_el),
          .c_el = arithmetic_mean(a.c_el, b.c_el),
          .sigma_pl = harmonic_mean(a.sigma_pl, b.sigma_pl),
          .c_pl = arithmetic_mean(a.c_pl, b.c_pl),
          .damping = arithmetic_mean(a.damping, b.damping),
          .sigma_adh = geometric_mean(a.sigma_adh, b.sigma_adh),
          .chi_adh = arithmetic_mean(a.chi_adh, b.chi_adh),
          .sigma_cem = geometric_mean(a.sigma_cem, b.sigma_cem),
          .chi_cem = arithmetic_mean(a.chi_cem, b.chi_cem),
          .t_c = arithmetic_mean(a.t_c, b.t_c)};
}

}  // namespace vmst::dem::contact
