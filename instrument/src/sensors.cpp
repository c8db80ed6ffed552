#include "vmst/instrument/sensors.h"

#include <cmath>
#include <numbers>

namespace vmst::instrument {

const SensorParams& SensorSuiteParams::of(SensorId id) const {
  switch (id) {
    case SensorId::normal_force:
      return normal_force;
    case SensorId::torque:
      return torque;
    case SensorId::axial_position:
      return axial_position;
    case SensorId::upper_angle:
      return upper_angle;
    case SensorId::lower_angle:
      return lower_angle;
  }
  return normal_force;
}

std::vector<std::string> SensorSuiteParams::validate() const {
  std::vector<std::string> problems;
  for (int i = 0; i < kSensorCount; ++i) {
    const auto id = static_cast<SensorId>(i);
    const SensorParams& p = of(id);
    const std::string name = sensor_name(id);
    if (!(p.noise_sd >= 0)) problems.push_back(name + ": noise_sd must be >= 0");
    if (!(p.resolution >= 0)) problems.push_back(name + ": resolution must be >= 0");
    if (!(p.sample_rate > 0)) problems.push_back(name + ": sample_rate must be > 0");
    if (!std::isfinite(p.bias) || !std::isfinite(p.drift_rate))
      problems.push_back(name + ": bias and drift must be finite");
  }
  return problems;
}

const char* sensor_name(SensorId id) {
  switch (id) {
    case SensorId::normal_force:
      return "normal_force";
    case SensorId::torque:
      return "torque";
    case SensorId::axial_position:
      return "axial_position";
    case SensorId::upper_angle:
      return "upper_angle";
    case SensorId::lower_angle:
      return "lower_angle";
  }
  return "?";
}

const char* sensor_units(SensorId id) {
  switch (id) {
    case SensorId::normal_force:
      return "N";
    case SensorId::torque:
      return "N m";
    case SensorId::axial_position:
      return "m";
    case SensorId::upper_angle:
    case SensorId::lower_angle:
      return "rad";
  }
  return "";
}

std::uint64_t NormalStream::next_bits() {
  std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double NormalStream::next() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  // Two uniforms in (0, 1]: 53 random bits each, never 0 so that log() is finite.
  const double u1 = (static_cast<double>(next_bits() >> 11) + 1.0) * 0x1.0p-53;
  const double u2 = (static_cast<double>(next_bits() >> 11) + 1.0) * 0x1.0p-53;
  const double r = std::sqrt(-2.0 * std::log(u1));
  spare_ = r * std::sin(2 * std::numbers::pi * u2);
  has_spare_ = true;
  return r * std::cos(2 * std::numbers::pi * u2);
}

double Sensor::read(double truth, double time, double offset) {
  double value = truth + params_.bias + params_.drift_rate * time + offset;
  if (params_.noise_sd > 0) value += params_.noise_sd * noise_.next();
  if (params_.resolution > 0) value = params_.resolution * std::round(value / params_.resolution);
  return value;
}

namespace {
std::array<Sensor, kSensorCount> make_sensors(const SensorSuiteParams& params, std::uint64_t seed) {
  // One stream per sensor, decorrelated by mixing the sensor index into the seed.
  auto stream = [&](int i) { return seed ^ (0xA24BAED4963EE407ull * static_cast<std::uint64_t>(i + 1)); };
  return {Sensor(params.normal_force, stream(0)), Sensor(params.torque, stream(1)),
          Sensor(params.axial_position, stream(2)), Sensor(params.upper_angle, stream(3)),
          Sensor(params.lower_angle, stream(4))};
}
}  // namespace

SensorSuite::SensorSuite(const SensorSuiteParams& params, std::uint64_t seed)
    : params_(params), sensors_(make_sensors(params, seed)) {}

void SensorSuite::observe(const SensorTruth& truth, double instrument_time, const EffectSet& effects) {
  for (int i = 0; i < kSensorCount; ++i) {
    Sensor& sensor = sensors_[i];
    const double rate = sensor.params().sample_rate;
    // Every sample time passed since the last call gets the truth of this moment (zero-order
    // hold); times are k / rate, not a running sum, so they do not drift.
    for (double t = samples_taken_[i] / rate; t <= instrument_time; t = ++samples_taken_[i] / rate) {
      const auto id = static_cast<SensorId>(i);
      latest_[i] = sensor.read(truth.value[i], t, effects.sensor_offset(id, t));
      series_[i].time.push_back(t);
      series_[i].value.push_back(latest_[i]);
    }
  }
}

std::array<SensorSeries, kSensorCount> SensorSuite::take_series() {
  std::array<SensorSeries, kSensorCount> taken = std::move(series_);
  for (auto& series : series_) series = {};
  return taken;
}

SensorMemory SensorSuite::memory() const {
  SensorMemory memory;
  for (int i = 0; i < kSensorCount; ++i) memory.noise[i] = sensors_[i].noise().memory();
  memory.samples_taken = samples_taken_;
  memory.latest = latest_;
  return memory;
}

void SensorSuite::restore(const SensorMemory& memory) {
  for (int i = 0; i < kSensorCount; ++i) sensors_[i].noise().restore(memory.noise[i]);
  samples_taken_ = memory.samples_taken;
  latest_ = memory.latest;
  for (auto& series : series_) series = {};
}

double normal_stress(double force, double radius) {
  return force / (std::numbers::pi * radius * radius);
}
double shear_stress(double torque, double radius) {
  return 3 * torque / (2 * std::numbers::pi * std::pow(radius, 3));
}

}  // namespace vmst::instrument
