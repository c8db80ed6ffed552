#include "vmst/instrument/clock.h"

#include <algorithm>
#include <cmath>

namespace vmst::instrument {

std::vector<std::string> TimeCompressionParams::validate() const {
  std::vector<std::string> problems;
  if (!(max_inertial_number > 0 && max_inertial_number <= 0.1))
    problems.push_back("max_inertial_number must be in (0, 0.1] (quasi-static flow)");
  if (!(band_width_in_d50 >= 1)) problems.push_back("band_width_in_d50 must be >= 1");
  return problems;
}

double inertial_number(double shear_rate, double diameter, double pressure, double density) {
  return shear_rate * diameter / std::sqrt(pressure / density);
}

TimeCompression choose_time_compression(const TimeCompressionParams& params, double angular_velocity,
                                        double radius, double d50, double pressure, double density) {
  const double band = params.band_width_in_d50 * d50;
  const double instrument_rate = angular_velocity * radius / band;
  // I is linear in the shear rate: the bound gives the largest simulated rate directly.
  const double max_rate = params.max_inertial_number * std::sqrt(pressure / density) / d50;
  TimeCompression compression;
  compression.factor = instrument_rate > 0 ? std::max(1.0, max_rate / instrument_rate) : 1.0;
  compression.shear_rate = instrument_rate * compression.factor;
  compression.inertial_number = inertial_number(compression.shear_rate, d50, pressure, density);
  return compression;
}

}  // namespace vmst::instrument
