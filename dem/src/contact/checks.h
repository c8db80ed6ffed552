// Small helpers for validate(): each appends "field: what is wrong" to a problem list.
#pragma once

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

namespace vmst::dem::contact::detail {

using Problems = std::vector<std::string>;

inline void fail(Problems& out, const char* field, const char* what, double value) {
  std::ostringstream s;
  s << field << ": " << what << " (got " << value << ")";
  out.push_back(s.str());
}

inline void require_positive(Problems& out, const char* field, double value) {
  if (!(value > 0) || std::isinf(value)) fail(out, field, "must be positive and finite", value);
}

inline void require_non_negative(Problems& out, const char* field, double value) {
  if (!(value >= 0) || std::isinf(value)) fail(out, field, "must be >= 0 and finite", value);
}

// Times may be infinite (a process that never happens).
inline void require_time(Problems& out, const char* field, double value) {
  if (!(value >= 0)) fail(out, field, "must be >= 0 (infinity allowed)", value);
}

// Prefixes every problem from `inner` with `prefix` + "." and appends it to `out`.
inline void nest(Problems& out, const std::string& prefix, const Problems& inner) {
  for (const auto& p : inner) out.push_back(prefix + "." + p);
}

// Mixing rules for two materials.
inline double harmonic_mean(double a, double b) { return a + b > 0 ? 2 * a * b / (a + b) : 0; }
inline double arithmetic_mean(double a, double b) { return 0.5 * (a + b); }
inline double geometric_mean(double a, double b) { return std::sqrt(a * b); }

}  // namespace vmst::dem::contact::detail
