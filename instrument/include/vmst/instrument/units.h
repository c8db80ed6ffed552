// Quantities with units at the edge of vmst: "0.5 kPa", "30 um", "0.1 deg/s", "15 min".
// Everything user-facing goes through parse_quantity() once; inside, values are plain SI
// doubles (m, s, kg, N, Pa, rad). A missing unit, an unknown unit or a unit of the wrong
// dimension is an error whose message says what was expected.
#pragma once

#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

namespace vmst::instrument {

enum class Dimension {
  dimensionless,     // plain numbers ("3", "0.25"); a unit is refused
  length,            // m
  time,              // s
  angle,             // rad
  angular_velocity,  // rad/s
  velocity,          // m/s
  stress,            // Pa
  stress_rate,       // Pa/s
  force,             // N
  torque,            // N m
  density,           // kg/m^3
  stiffness,         // N/m
  voltage,           // V
};

// "a stress", "an angle": for messages.
std::string_view dimension_name(Dimension dimension);
// The units accepted for a dimension, e.g. "Pa, kPa, MPa, GPa".
std::string accepted_units(Dimension dimension);

class UnitError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Parses "<number> <unit>" (space optional) into SI. Throws UnitError naming the text, the
// expected dimension and the accepted units.
double parse_quantity(std::string_view text, Dimension expected);

// Formats an SI value in a readable unit of its dimension, e.g. 500 Pa -> "0.5 kPa".
std::string format_quantity(double value, Dimension dimension);

}  // namespace vmst::instrument
