#include "vmst/instrument/controller.h"

#include <algorithm>
#include <cmath>

namespace vmst::instrument {

std::vector<std::string> ServoParams::validate() const {
  std::vector<std::string> problems;
  if (!(gain > 0)) problems.push_back("servo.gain must be > 0");
  if (!(max_speed > 0)) problems.push_back("servo.max_speed must be > 0");
  return problems;
}

double servo_velocity(const ServoParams& params, double stress, double setpoint, double gap) {
  const double velocity = params.gain * gap * (stress - setpoint) / setpoint;
  return std::clamp(velocity, -params.max_speed, params.max_speed);
}

std::vector<std::string> ControllerParams::validate() const {
  std::vector<std::string> problems = servo.validate();
  if (!(cycle > 0)) problems.push_back("cycle must be > 0");
  if (!(cell_radius > 0)) problems.push_back("cell_radius must be > 0");
  if (!(min_gap > 0 && min_gap < max_gap)) problems.push_back("need 0 < min_gap < max_gap");
  if (!(max_force > 0)) problems.push_back("max_force must be > 0");
  if (!(load_timeout >= 0)) problems.push_back("load_timeout must be >= 0");
  return problems;
}

const char* state_name(ControllerState state) {
  switch (state) {
    case ControllerState::idle: return "idle";
    case ControllerState::loading: return "loading";
    case ControllerState::holding: return "holding";
    case ControllerState::shearing: return "shearing";
    case ControllerState::scanning: return "scanning";
    case ControllerState::fault: return "fault";
  }
  return "?";
}

Controller::Controller(const ControllerParams& params, Plant& plant, Clock& clock, SensorSuite& sensors,
                       const EffectSet& effects)
    : params_(params), plant_(plant), clock_(clock), sensors_(sensors), effects_(effects) {
  angle_ = plant_.upper_angle();
  observe();
}

double Controller::measured_stress() const {
  // The servo reads the load cell at the cycle rate: bias and effect offsets act on it
  // (a drifting cell makes the servo hold the wrong load), the logging noise does not.
  const double t = clock_.instrument_time();
  const SensorParams& cell = sensors_.params().normal_force;
  const double force = plant_.normal_force() + cell.bias + cell.drift_rate * t +
                       effects_.sensor_offset(SensorId::normal_force, t);
  return normal_stress(force, params_.cell_radius);
}

std::string Controller::set_load(const SetLoad& load) {
  switch (state_) {
    case ControllerState::fault: return "in fault (" + fault_ + "); reset first";
    case ControllerState::shearing: return "shearing; wait until the step is done";
    case ControllerState::scanning: return "scanning; wait until the scan is done";
    case ControllerState::loading:
    case ControllerState::idle:
    case ControllerState::holding: break;
  }
  if (load.mode == LoadMode::strain) {
    if (state_ != ControllerState::holding) return "strain control holds a position; load the sample first";
    mode_ = LoadMode::strain;
    held_gap_ = plant_.piston_gap();
    return "";
  }
  if (!(load.target > 0) || !(load.rate > 0) || !(load.tolerance > 0)) return "target, rate and tolerance must be > 0";
  if (state_ == ControllerState::idle) setpoint_ = measured_stress() > 0 ? measured_stress() : 0;
  mode_ = LoadMode::stress;
  load_ = load;
  state_ = ControllerState::loading;
  settled_since_ = -1;
  load_deadline_ =
      clock_.instrument_time() + std::fabs(load.target - setpoint_) / load.rate + load.settle_time + params_.load_timeout;
  return "";
}

std::string Controller::shear(double target_angle, double angular_velocity) {
  switch (state_) {
    case ControllerState::holding: break;
    case ControllerState::idle: return "not under load; set a load first";
    case ControllerState::loading: return "the load has not settled yet";
    case ControllerState::shearing: return "already shearing";
    case ControllerState::scanning: return "scanning; wait until the scan is done";
    case ControllerState::fault: return "in fault (" + fault_ + "); reset first";
  }
  if (!(angular_velocity > 0)) return "angular velocity must be > 0";
  if (target_angle == angle_) return "";
  target_angle_ = target_angle;
  angular_velocity_ = angular_velocity;
  state_ = ControllerState::shearing;
  return "";
}

std::string Controller::scan(double duration) {
  if (state_ != ControllerState::holding)
    return std::string("a scan needs a held load; the instrument is ") + state_name(state_);
  if (!(duration >= 0)) return "scan duration must be >= 0";
  scan_duration_ = duration;
  state_ = ControllerState::scanning;
  return "";
}

std::string Controller::hold(double duration) {
  if (state_ != ControllerState::holding)
    return std::string("a hold needs a held load; the instrument is ") + state_name(state_);
  if (!(duration >= 0)) return "hold duration must be >= 0";
  rest(duration);
  return "";
}

void Controller::reset() {
  state_ = ControllerState::idle;
  fault_.clear();
  setpoint_ = 0;
  plant_.set_piston_velocity(0);
  plant_.set_angular_velocities(0, 0);
}

void Controller::enter_fault(std::string reason) {
  state_ = ControllerState::fault;
  fault_ = std::move(reason);
  plant_.set_piston_velocity(0);
  plant_.set_angular_velocities(0, 0);
}

void Controller::rest(double duration) {
  // Nothing is integrated: the clock jumps, the contacts age, the sensors log the held state.
  plant_.set_piston_velocity(0);
  plant_.set_angular_velocities(0, 0);
  plant_.rest(clock_.rest(duration));
  observe();
}

void Controller::observe() {
  SensorTruth truth;
  truth.value[static_cast<int>(SensorId::normal_force)] = plant_.normal_force();
  truth.value[static_cast<int>(SensorId::torque)] = plant_.torque();
  truth.value[static_cast<int>(SensorId::axial_position)] = plant_.piston_gap();
  truth.value[static_cast<int>(SensorId::upper_angle)] = plant_.upper_angle();
  truth.value[static_cast<int>(SensorId::lower_angle)] = plant_.lower_angle();
  sensors_.observe(truth, clock_.instrument_time(), effects_);
}

void Controller::check_limits() {
  const double gap = plant_.piston_gap();
  if (gap < params_.min_gap || gap > params_.max_gap)
    enter_fault("upper piston at its travel limit (gap " + format_quantity(gap, Dimension::length) + ")");
  else if (plant_.normal_force() > params_.max_force)
    enter_fault("normal force " + format_quantity(plant_.normal_force(), Dimension::force) +
                " beyond the sensor range");
}

void Controller::cycle() {
  const double dt = params_.cycle;
  if (state_ == ControllerState::idle || state_ == ControllerState::fault) {
    plant_.set_piston_velocity(0);
    plant_.set_angular_velocities(0, 0);
    plant_.advance(dt);
    clock_.advance_simulated(dt);
    observe();
    return;
  }
  if (state_ == ControllerState::scanning) {
    rest(scan_duration_);
    state_ = ControllerState::holding;
    return;
  }

  // Vertical: the stress servo (ramping setpoint) or the held position.
  if (mode_ == LoadMode::stress) {
    if (state_ == ControllerState::loading) {
      const double step = clock_.simulated_rate(load_.rate) * dt;
      setpoint_ = setpoint_ < load_.target ? std::min(load_.target, setpoint_ + step)
                                           : std::max(load_.target, setpoint_ - step);
    }
    // The ramp starts above zero after the first cycle; until the pistons touch the sample
    // the relative error is large and the servo closes at max_speed.
    plant_.set_piston_velocity(servo_velocity(params_.servo, measured_stress(), setpoint_, plant_.piston_gap()));
  } else {
    plant_.set_piston_velocity((held_gap_ - plant_.piston_gap()) / dt);
  }

  // Rotation: the commanded increment of this cycle, as the effects let the pistons follow it.
  double upper_rate = 0, lower_rate = 0;
  if (state_ == ControllerState::shearing) {
    const double remaining = target_angle_ - angle_;
    const double increment =
        std::copysign(std::min(std::fabs(remaining), clock_.simulated_rate(angular_velocity_) * dt), remaining);
    const ShearIncrement actual = effects_.shear_increment(increment);
    upper_rate = actual.upper / dt;
    lower_rate = actual.lower / dt;
    angle_ += increment;
    if (std::fabs(target_angle_ - angle_) <= 1e-12 * std::max(1.0, std::fabs(target_angle_))) {
      angle_ = target_angle_;
      state_ = ControllerState::holding;
    }
  }
  plant_.set_angular_velocities(upper_rate, lower_rate);
  plant_.advance(dt);
  clock_.advance_simulated(dt);
  observe();

  if (state_ == ControllerState::loading) {
    const double now = clock_.instrument_time();
    const bool in_band = setpoint_ == load_.target && std::fabs(measured_stress() - load_.target) < load_.tolerance;
    if (!in_band)
      settled_since_ = -1;
    else if (settled_since_ < 0)
      settled_since_ = now;
    if (in_band && now - settled_since_ >= load_.settle_time)
      state_ = ControllerState::holding;
    else if (now > load_deadline_)
      enter_fault("normal load " + format_quantity(load_.target, Dimension::stress) + " not reached in time (at " +
                  format_quantity(measured_stress(), Dimension::stress) + ")");
  }
  check_limits();
}

ControllerState Controller::run_until_done(std::int64_t max_cycles) {
  for (std::int64_t i = 0; i < max_cycles; ++i) {
    if (state_ == ControllerState::idle || state_ == ControllerState::holding || state_ == ControllerState::fault)
      break;
    cycle();
  }
  return state_;
}

}  // namespace vmst::instrument
