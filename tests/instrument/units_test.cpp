#include "vmst/instrument/units.h"

#include <gtest/gtest.h>

#include <numbers>

namespace vmst::instrument {
namespace {

struct Accepted {
  const char* text;
  Dimension dimension;
  double si;
};

TEST(Units, EveryAcceptedUnitConvertsToSi) {
  constexpr double kDeg = std::numbers::pi / 180;
  const Accepted cases[] = {
      {"2 m", Dimension::length, 2},
      {"5 nm", Dimension::length, 5e-9},
      {"30 um", Dimension::length, 30e-6},
      {"30 µm", Dimension::length, 30e-6},
      {"2.2um", Dimension::length, 2.2e-6},
      {"2 mm", Dimension::length, 2e-3},
      {"0.2 cm", Dimension::length, 2e-3},
      {"3 s", Dimension::time, 3},
      {"250 ms", Dimension::time, 0.25},
      {"15 min", Dimension::time, 900},
      {"1.5 h", Dimension::time, 5400},
      {"1 rad", Dimension::angle, 1},
      {"2 mrad", Dimension::angle, 2e-3},
      {"0.5 deg", Dimension::angle, 0.5 * kDeg},
      {"9.5 °", Dimension::angle, 9.5 * kDeg},
      {"-1 deg", Dimension::angle, -kDeg},
      {"+39.5 deg", Dimension::angle, 39.5 * kDeg},
      {"2 rad/s", Dimension::angular_velocity, 2},
      {"0.1 deg/s", Dimension::angular_velocity, 0.1 * kDeg},
      {"6 deg/min", Dimension::angular_velocity, 0.1 * kDeg},
      {"1 m/s", Dimension::velocity, 1},
      {"3 um/s", Dimension::velocity, 3e-6},
      {"2 mm/s", Dimension::velocity, 2e-3},
      {"60 um/min", Dimension::velocity, 1e-6},
      {"7 Pa", Dimension::stress, 7},
      {"0.5 kPa", Dimension::stress, 500},
      {"1e-3 MPa", Dimension::stress, 1e3},
      {"14.8 GPa", Dimension::stress, 14.8e9},
      {"5 Pa/s", Dimension::stress_rate, 5},
      {"0.1 kPa/s", Dimension::stress_rate, 100},
      {"6 kPa/min", Dimension::stress_rate, 100},
      {"2 N", Dimension::force, 2},
      {"3 uN", Dimension::force, 3e-6},
      {"4 mN", Dimension::force, 4e-3},
      {"1 N m", Dimension::torque, 1},
      {"1 N*m", Dimension::torque, 1},
      {"2 uN m", Dimension::torque, 2e-6},
      {"3 mN m", Dimension::torque, 3e-3},
      {"2500 kg/m^3", Dimension::density, 2500},
      {"1.98 g/cm^3", Dimension::density, 1980},
      {"9.8 kN/m", Dimension::stiffness, 9800},
      {"12 N/m", Dimension::stiffness, 12},
      {"50 kV", Dimension::voltage, 5e4},
      {"  3 ", Dimension::dimensionless, 3},
      {"2000", Dimension::dimensionless, 2000},
  };
  for (const auto& c : cases)
    EXPECT_NEAR(parse_quantity(c.text, c.dimension), c.si, 1e-12 * std::abs(c.si)) << c.text;
}

std::string message_of(const char* text, Dimension dimension) {
  try {
    parse_quantity(text, dimension);
  } catch (const UnitError& error) {
    return error.what();
  }
  return "accepted";
}

TEST(Units, RejectsMissingUnknownAndWrongUnitsWithAClearMessage) {
  EXPECT_EQ(message_of("0.5", Dimension::stress),
            "'0.5' has no unit; expected a stress in Pa, kPa, MPa, GPa");
  EXPECT_EQ(message_of("0.5 deg", Dimension::stress),
            "'0.5 deg' is an angle; expected a stress in Pa, kPa, MPa, GPa");
  EXPECT_EQ(message_of("30 furlong", Dimension::length)
                .find("'30 furlong': unknown unit 'furlong'; expected a length"),
            0u);
  EXPECT_EQ(message_of("kPa", Dimension::stress).find("'kPa' is not a number with a unit"), 0u);
  EXPECT_EQ(message_of("", Dimension::time).find("'' is not a number"), 0u);
  EXPECT_EQ(message_of("3 s", Dimension::dimensionless),
            "'3 s' is a time; expected a plain number without a unit");
  EXPECT_NE(message_of("0.1 deg", Dimension::angular_velocity), "accepted");
  EXPECT_NE(message_of("0.1 kPa", Dimension::stress_rate), "accepted");
  EXPECT_NE(message_of("1 KPA", Dimension::stress), "accepted");  // units are case-sensitive (mPa vs MPa)
  EXPECT_NE(message_of("inf kPa", Dimension::stress), "accepted");
  EXPECT_NE(message_of("nan kPa", Dimension::stress), "accepted");
}

TEST(Units, FormatsInAReadableUnitAndRoundTrips) {
  EXPECT_EQ(format_quantity(500, Dimension::stress), "500 Pa");
  EXPECT_EQ(format_quantity(30000, Dimension::stress), "30 kPa");
  EXPECT_EQ(format_quantity(30e-6, Dimension::length), "30 um");
  EXPECT_EQ(format_quantity(900, Dimension::time), "15 min");
  EXPECT_EQ(format_quantity(7200, Dimension::time), "2 h");
  EXPECT_EQ(format_quantity(std::numbers::pi, Dimension::angle), "180 deg");
  EXPECT_EQ(format_quantity(0, Dimension::angle), "0 deg");
  EXPECT_EQ(format_quantity(0, Dimension::length), "0 m");
  EXPECT_EQ(format_quantity(std::numbers::pi / 1800, Dimension::angular_velocity), "0.1 deg/s");
  for (double value : {2.2e-6, 1.78e-3, 4e-10})
    EXPECT_NEAR(parse_quantity(format_quantity(value, Dimension::length), Dimension::length), value,
                1e-5 * value);
}

}  // namespace
}  // namespace vmst::instrument
