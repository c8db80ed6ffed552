#include "vmst/instrument/units.h"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <numbers>

namespace vmst::instrument {
namespace {

struct Unit {
  std::string_view symbol;
  Dimension dimension;
  double to_si;
};

constexpr double kDeg = std::numbers::pi / 180.0;

// The one table of accepted units. The first unit of each dimension is its SI unit;
// the others follow from small to large.
constexpr std::array kUnits = {
    Unit{"m", Dimension::length, 1.0},
    Unit{"nm", Dimension::length, 1e-9},
    Unit{"um", Dimension::length, 1e-6},
    Unit{"µm", Dimension::length, 1e-6},
    Unit{"mm", Dimension::length, 1e-3},
    Unit{"cm", Dimension::length, 1e-2},
    Unit{"s", Dimension::time, 1.0},
    Unit{"ms", Dimension::time, 1e-3},
    Unit{"min", Dimension::time, 60.0},
    Unit{"h", Dimension::time, 3600.0},
    Unit{"rad", Dimension::angle, 1.0},
    Unit{"mrad", Dimension::angle, 1e-3},
    Unit{"deg", Dimension::angle, kDeg},
    Unit{"°", Dimension::angle, kDeg},
    Unit{"rad/s", Dimension::angular_velocity, 1.0},
    Unit{"deg/s", Dimension::angular_velocity, kDeg},
    Unit{"deg/min", Dimension::angular_velocity, kDeg / 60.0},
    Unit{"m/s", Dimension::velocity, 1.0},
    Unit{"um/s", Dimension::velocity, 1e-6},
    Unit{"mm/s", Dimension::velocity, 1e-3},
    Unit{"um/min", Dimension::velocity, 1e-6 / 60.0},
    Unit{"Pa", Dimension::stress, 1.0},
    Unit{"kPa", Dimension::stress, 1e3},
    Unit{"MPa", Dimension::stress, 1e6},
    Unit{"GPa", Dimension::stress, 1e9},
    Unit{"Pa/s", Dimension::stress_rate, 1.0},
    Unit{"kPa/s", Dimension::stress_rate, 1e3},
    Unit{"kPa/min", Dimension::stress_rate, 1e3 / 60.0},
    Unit{"N", Dimension::force, 1.0},
    Unit{"uN", Dimension::force, 1e-6},
    Unit{"mN", Dimension::force, 1e-3},
    Unit{"N m", Dimension::torque, 1.0},
    Unit{"N*m", Dimension::torque, 1.0},
    Unit{"uN m", Dimension::torque, 1e-6},
    Unit{"mN m", Dimension::torque, 1e-3},
    Unit{"kg/m^3", Dimension::density, 1.0},
    Unit{"g/cm^3", Dimension::density, 1e3},
    Unit{"N/m", Dimension::stiffness, 1.0},
    Unit{"kN/m", Dimension::stiffness, 1e3},
    Unit{"V", Dimension::voltage, 1.0},
    Unit{"kV", Dimension::voltage, 1e3},
};

std::string_view trim(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.remove_suffix(1);
  return text;
}

std::string example(Dimension dimension) {
  for (const Unit& unit : kUnits)
    if (unit.dimension == dimension) return "'1 " + std::string(unit.symbol) + "'";
  return "'1'";
}

}  // namespace

std::string_view dimension_name(Dimension dimension) {
  switch (dimension) {
    case Dimension::dimensionless:
      return "a plain number";
    case Dimension::length:
      return "a length";
    case Dimension::time:
      return "a time";
    case Dimension::angle:
      return "an angle";
    case Dimension::angular_velocity:
      return "an angular velocity";
    case Dimension::velocity:
      return "a velocity";
    case Dimension::stress:
      return "a stress";
    case Dimension::stress_rate:
      return "a stress rate";
    case Dimension::force:
      return "a force";
    case Dimension::torque:
      return "a torque";
    case Dimension::density:
      return "a density";
    case Dimension::stiffness:
      return "a stiffness";
    case Dimension::voltage:
      return "a voltage";
  }
  return "a quantity";
}

std::string accepted_units(Dimension dimension) {
  std::string list;
  for (const Unit& unit : kUnits) {
    if (unit.dimension != dimension) continue;
    if (!list.empty()) list += ", ";
    list += unit.symbol;
  }
  return list.empty() ? "no unit" : list;
}

double parse_quantity(std::string_view text, Dimension expected) {
  const std::string_view whole = trim(text);
  std::string quoted(1, '\'');  // built by appending: GCC 12 warns falsely on "'" + string
  quoted.append(whole).push_back('\'');
  double number = 0;
  // from_chars does not take a leading '+'; accept it as people write it.
  std::string_view digits = whole;
  if (digits.starts_with('+')) digits.remove_prefix(1);
  auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), number);
  if (error != std::errc() || end == digits.data())
    throw UnitError(quoted + " is not a number with a unit; expected " +
                    std::string(dimension_name(expected)) + " such as " + example(expected));
  if (!std::isfinite(number)) throw UnitError(quoted + " is not a finite number");
  const std::string_view symbol = trim(std::string_view(end, digits.data() + digits.size() - end));
  if (symbol.empty()) {
    if (expected == Dimension::dimensionless) return number;
    throw UnitError(quoted + " has no unit; expected " + std::string(dimension_name(expected)) + " in " +
                    accepted_units(expected));
  }
  for (const Unit& unit : kUnits) {
    if (unit.symbol != symbol) continue;
    if (unit.dimension != expected)
      throw UnitError(
          quoted + " is " + std::string(dimension_name(unit.dimension)) + "; expected " +
          std::string(dimension_name(expected)) +
          (expected == Dimension::dimensionless ? " without a unit" : " in " + accepted_units(expected)));
    return number * unit.to_si;
  }
  throw UnitError(
      quoted + ": unknown unit '" + std::string(symbol) + "'; expected " +
      std::string(dimension_name(expected)) +
      (expected == Dimension::dimensionless ? " without a unit" : " in " + accepted_units(expected)));
}

std::string format_quantity(double value, Dimension dimension) {
  // The largest unit in which the value is still >= 1, else the smallest one; only the
  // plain-ASCII symbols that people write in reports.
  const Unit* largest_fit = nullptr;
  const Unit* smallest = nullptr;
  for (const Unit& unit : kUnits) {
    if (unit.dimension != dimension || static_cast<unsigned char>(unit.symbol.front()) >= 0x80) continue;
    if (unit.symbol == "N*m" || unit.symbol == "cm" || unit.symbol.ends_with("/min")) continue;
    if (!smallest || unit.to_si < smallest->to_si) smallest = &unit;
    if (std::fabs(value) >= unit.to_si * (1 - 1e-9) && (!largest_fit || unit.to_si > largest_fit->to_si))
      largest_fit = &unit;
  }
  const Unit* unit = largest_fit ? largest_fit : smallest;
  // Angles read best in degrees whatever their size; zero reads best in the SI unit.
  for (const Unit& u : kUnits) {
    if (u.dimension != dimension) continue;
    const bool is_degrees = u.symbol == "deg" || u.symbol == "deg/s";
    const bool wants_degrees = dimension == Dimension::angle || dimension == Dimension::angular_velocity;
    if (wants_degrees ? is_degrees : (value == 0 && u.to_si == 1.0)) unit = &u;
  }
  char buffer[64];
  if (!unit)
    std::snprintf(buffer, sizeof buffer, "%g", value);
  else
    std::snprintf(buffer, sizeof buffer, "%g %s", value / unit->to_si, std::string(unit->symbol).c_str());
  return buffer;
}

}  // namespace vmst::instrument
