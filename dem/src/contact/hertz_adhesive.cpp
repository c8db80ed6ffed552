#include "vmst/dem/contact/hertz_adhesive.h"

#include "checks.h"

namespace vmst::dem::contact {

std::vector<std::string> HertzAdhesiveParams::validate() const {
  detail::Problems p;
  detail::require_positive(p, "e_el", e_el);
  detail::require_non_negative(p, "damping", damping);
  detail::require_non_negative(p, "f_adh", f_adh);
  return p;
}

HertzAdhesiveParams mix(const HertzAdhesiveParams& a, const HertzAdhesiveParams& b) {
  return {.e_el = detail::harmonic_mean(a.e_el, b.e_el),
          .damping = detail::arithmetic_mean(a.damping, b.damping),
          .f_adh = detail::geometric_mean(a.f_adh, b.f_adh)};
}

}  // namespace vmst::dem::contact
