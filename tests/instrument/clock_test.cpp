#include "vmst/instrument/clock.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace vmst::instrument {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

TEST(Clock, InertialNumberIsTheClosedForm) {
  // I = gamma_dot d / sqrt(P / rho): 10 1/s, 30 um, 500 Pa, 2500 kg/m^3 -> 3e-4 / sqrt(0.2).
  EXPECT_NEAR(inertial_number(10, 30e-6, 500, 2500), 3e-4 / std::sqrt(0.2), 1e-15);
}

TEST(Clock, CompressionKeepsTheInertialNumberAtItsBound) {
  const TimeCompressionParams params;  // I <= 1e-3, band 8 d50
  const double omega = 0.1 * kDeg, radius = 1e-3, d50 = 30e-6, pressure = 500, density = 2500;
  const TimeCompression c = choose_time_compression(params, omega, radius, d50, pressure, density);
  // By hand: instrument rate omega R / (8 d50) = 1.745e-3 * 1e-3 / 240e-6 = 7.27e-3 1/s;
  // the bound allows 1e-3 sqrt(0.2) / 30e-6 = 14.9 1/s, so the factor is their ratio.
  const double instrument_rate = omega * radius / (8 * d50);
  const double allowed = 1e-3 * std::sqrt(pressure / density) / d50;
  EXPECT_NEAR(c.factor, allowed / instrument_rate, 1e-9 * c.factor);
  EXPECT_NEAR(c.factor, 2049.9, 0.1);  // 14.907 / 7.272e-3
  EXPECT_NEAR(c.inertial_number, 1e-3, 1e-12);
  EXPECT_NEAR(c.shear_rate, allowed, 1e-9);
  // Halving the bound halves the factor.
  TimeCompressionParams stricter;
  stricter.max_inertial_number = 5e-4;
  EXPECT_NEAR(choose_time_compression(stricter, omega, radius, d50, pressure, density).factor, c.factor / 2,
              1e-9 * c.factor);
  // A rotation already fast enough is never slowed down: the factor is at least 1.
  EXPECT_DOUBLE_EQ(choose_time_compression(params, 1e4, radius, d50, pressure, density).factor, 1.0);
}

TEST(Clock, ParamsValidateEveryProblem) {
  EXPECT_TRUE(TimeCompressionParams{}.validate().empty());
  EXPECT_EQ((TimeCompressionParams{.max_inertial_number = 0.5, .band_width_in_d50 = 0}).validate().size(),
            2u);
}

TEST(Clock, InstrumentAndSimulatedTimeStayApartAndRestsAgeContacts) {
  Clock clock(2000);
  for (int i = 0; i < 1000; ++i) clock.advance_simulated(1e-6);
  EXPECT_NEAR(clock.simulated_time(), 1e-3, 1e-15);
  EXPECT_NEAR(clock.instrument_time(), 2.0, 1e-12);
  // A 45 min scan: 2700 s of instrument time, no DEM time, contacts aged by 2700 / 2000 s.
  const double ageing = clock.rest(2700);
  EXPECT_NEAR(ageing, 1.35, 1e-12);
  EXPECT_NEAR(clock.instrument_time(), 2702, 1e-9);
  EXPECT_NEAR(clock.simulated_time(), 1e-3, 1e-15);
  EXPECT_NEAR(clock.rest_ageing(), 1.35, 1e-12);
  // Caking time 15 min: the DEM uses t_c / factor, so age / t_c is the instrument's ratio,
  const double t_c = clock.simulated_material_time(900);
  EXPECT_NEAR(ageing / t_c, 2700.0 / 900.0, 1e-12);
  // and gamma_dot * t_c is preserved for a rate applied faster by the same factor.
  const double gamma_dot = 7.27e-3;
  EXPECT_NEAR(clock.simulated_rate(gamma_dot) * t_c, gamma_dot * 900, 1e-9);
}

}  // namespace
}  // namespace vmst::instrument
