// Instrument time and simulated time, kept apart (DESIGN.md section 3). The real protocol
// shears at 0.1 deg/s; the DEM shears `factor` times faster, staying quasi-static: the
// inertial number I = gamma_dot d / sqrt(P / rho) stays below a bound. Every material time
// (the caking time t_c) is divided by the same factor, so gamma_dot * t_c is what the real
// instrument sees. Rest periods (holds, scans) are not integrated: they age the contacts by
// the rest time, in simulated units.
#pragma once

#include <string>
#include <vector>

namespace vmst::instrument {

// I = gamma_dot d / sqrt(P / rho).
double inertial_number(double shear_rate, double diameter, double pressure, double density);

struct TimeCompressionParams {
  double max_inertial_number = 1e-3;  // quasi-static bound
  double band_width_in_d50 = 8;       // shear band 2 w_sb ~ 8 d50 (chapter): gamma_dot = omega R / (8 d50)
  std::vector<std::string> validate() const;
};

struct TimeCompression {
  double factor = 1;           // instrument time per simulated time
  double shear_rate = 0;       // simulated shear rate in the band [1/s]
  double inertial_number = 0;  // at that rate
};

// The largest factor that keeps I <= max_inertial_number for the fastest rotation
// `angular_velocity` [rad/s, instrument] of a cell of `radius` at the lowest stress `pressure`.
// Never below 1 (the DEM is never slower than the instrument).
TimeCompression choose_time_compression(const TimeCompressionParams& params, double angular_velocity,
                                        double radius, double d50, double pressure, double density);

class Clock {
 public:
  explicit Clock(double factor) : factor_(factor) {}

  double factor() const { return factor_; }
  double instrument_time() const { return instrument_; }  // [s]
  double simulated_time() const { return simulated_; }    // DEM time integrated so far [s]
  double rest_ageing() const { return rested_; }          // contact ageing applied by rests [s, simulated]

  // The DEM advanced by dt [s, simulated]; the instrument by factor * dt.
  void advance_simulated(double dt) {
    simulated_ += dt;
    instrument_ += factor_ * dt;
  }
  // A rest of `duration` [s, instrument]: no DEM steps; returns the ageing to apply to every
  // contact [s, simulated], so that age / (t_c / factor) = duration / t_c.
  double rest(double duration) {
    instrument_ += duration;
    rested_ += duration / factor_;
    return duration / factor_;
  }
  // For checkpoints: the three times, restored as they were.
  void restore(double instrument, double simulated, double rested) {
    instrument_ = instrument, simulated_ = simulated, rested_ = rested;
  }
  // A material time as the DEM must use it [s, simulated].
  double simulated_material_time(double instrument_duration) const { return instrument_duration / factor_; }
  // A rate in instrument units as the DEM applies it (angular velocity, stress ramp).
  double simulated_rate(double instrument_rate) const { return instrument_rate * factor_; }

 private:
  double factor_;
  double instrument_ = 0, simulated_ = 0, rested_ = 0;
};

}  // namespace vmst::instrument
