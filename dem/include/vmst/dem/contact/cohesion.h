// The rule shared by the two cohesive laws with a tensile threshold (models 2 and 3): a contact
// formed at xi > 0 lasts, also at negative overlap, until its normal force drops below
// -F_adh (chapter eq. 4 and section 2.3.1). While the spheres still overlap the bond cannot
// open; there the tension is capped at F_adh instead (the bond yields), which also makes a
// non-adhesive contact (F_adh = 0) non-attractive.
#pragma once

#include <cmath>

#include "vmst/dem/contact/contact.h"

namespace vmst::dem::contact {

inline NormalForce cohesive_limit(double f_n, double f_adh, double xi) {
  if (f_n >= -f_adh) return {f_n, f_adh, true};
  if (xi > 0) return {-f_adh, f_adh, true};
  return {0, 0, false};
}

// exp(-t_k / t_c), the part of the age law still to come; t_c = 0 is the limit of instant
// ageing (the fully accommodated bulk), t_c = infinity no ageing at all.
class AgeDecay {
 public:
  AgeDecay() = default;
  explicit AgeDecay(double t_c) : is_instant_(t_c == 0), inv_t_c_(t_c > 0 ? 1 / t_c : 0), t_c_(t_c) {}
  double operator()(double age) const { return is_instant_ ? 0.0 : std::exp(-age * inv_t_c_); }

  // A contact is "caked" once it has lasted longer than t_c (chapter section 3).
  bool has_caked(double age) const { return age > t_c_; }

 private:
  bool is_instant_ = false;
  double inv_t_c_ = 0;
  double t_c_ = 0;
};

}  // namespace vmst::dem::contact
