// Sensors of the instrument: normal force, torque, axial position, upper and lower piston
// angle. Each reading is truth + bias + drift * t + noise, quantized to the resolution, taken
// at the sensor's sampling rate. Random numbers come from one seeded stream per sensor
// (splitmix64 + Box-Muller, written out so that a seed gives the same series everywhere).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "vmst/instrument/effects.h"

namespace vmst::instrument {

struct SensorParams {
  double noise_sd = 0;      // standard deviation of white noise [SI unit of the sensor]
  double resolution = 0;    // quantization step; 0: none
  double bias = 0;          // constant offset
  double drift_rate = 0;    // offset growth per second of instrument time
  double sample_rate = 10;  // [Hz]
};

// Defaults sized for the 2 mm cell: 0.5 kPa is 1.57 mN of normal force, and a yielded plane at
// mu ~ 0.5 gives ~0.5 uN m of torque.
struct SensorSuiteParams {
  SensorParams normal_force{2e-6, 1e-6, 0, 0, 10};         // N
  SensorParams torque{5e-9, 1e-9, 0, 0, 10};               // N m
  SensorParams axial_position{0.1e-6, 0.05e-6, 0, 0, 10};  // m
  SensorParams upper_angle{0, 1.745e-5, 0, 0, 10};         // rad (0.001 deg encoder)
  SensorParams lower_angle{0, 1.745e-5, 0, 0, 10};         // rad
  const SensorParams& of(SensorId id) const;
  std::vector<std::string> validate() const;
};

const char* sensor_name(SensorId id);
const char* sensor_units(SensorId id);  // SI unit of the readings, for the session file

// Reproducible normal deviates: splitmix64 and Box-Muller.
class NormalStream {
 public:
  explicit NormalStream(std::uint64_t seed) : state_(seed) {}
  double next();
  struct Memory {
    std::uint64_t state = 0;
    double spare = 0;
    bool has_spare = false;
  };
  Memory memory() const { return {state_, spare_, has_spare_}; }
  void restore(const Memory& m) { state_ = m.state, spare_ = m.spare, has_spare_ = m.has_spare; }

 private:
  std::uint64_t next_bits();
  std::uint64_t state_;
  double spare_ = 0;
  bool has_spare_ = false;
};

class Sensor {
 public:
  Sensor(const SensorParams& params, std::uint64_t seed) : params_(params), noise_(seed) {}
  // One reading of `truth` at instrument time t, plus an external offset (effects).
  double read(double truth, double time, double offset = 0);
  const SensorParams& params() const { return params_; }
  NormalStream& noise() { return noise_; }
  const NormalStream& noise() const { return noise_; }

 private:
  SensorParams params_;
  NormalStream noise_;
};

// A recorded series of one sensor.
struct SensorSeries {
  std::vector<double> time;   // instrument time [s]
  std::vector<double> value;  // reading [SI]
};

struct SensorTruth {
  std::array<double, kSensorCount> value{};  // indexed by SensorId
};

// What the sensors remember between samples: what a checkpoint stores.
struct SensorMemory {
  std::array<NormalStream::Memory, kSensorCount> noise{};
  std::array<std::int64_t, kSensorCount> samples_taken{};
  std::array<double, kSensorCount> latest{};
};

// All five sensors, each sampled at its own rate: observe() is called every controller cycle
// with the truth of that moment and records a reading for every sample time passed since.
class SensorSuite {
 public:
  SensorSuite(const SensorSuiteParams& params, std::uint64_t seed);
  void observe(const SensorTruth& truth, double instrument_time, const EffectSet& effects);
  // The latest reading of a sensor (what a client would query).
  double latest(SensorId id) const { return latest_[static_cast<int>(id)]; }
  // Hands over the series recorded so far and starts new ones (one set per step).
  std::array<SensorSeries, kSensorCount> take_series();
  const SensorSuiteParams& params() const { return params_; }
  // The series in progress are not part of it: a checkpoint is taken between steps.
  SensorMemory memory() const;
  void restore(const SensorMemory& memory);

 private:
  SensorSuiteParams params_;
  std::array<Sensor, kSensorCount> sensors_;
  std::array<std::int64_t, kSensorCount> samples_taken_{};  // sample k is at k / sample_rate
  std::array<double, kSensorCount> latest_{};
  std::array<SensorSeries, kSensorCount> series_;
};

// Derived stresses on the solid disc of radius R: sigma = F / (pi R^2); for a fully yielded
// plane with uniform shear stress tau, T = int tau r dA = 2 pi R^3 tau / 3, so
// tau = 3 T / (2 pi R^3).
double normal_stress(double force, double radius);
double shear_stress(double torque, double radius);

}  // namespace vmst::instrument
