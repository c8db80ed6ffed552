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
    case ControllerState::idle:
      return "idle";
    case ControllerState::loading:
      return "loading";
    case ControllerState::holding:
      return "holding";
    case ControllerState::shearing:
      return "shearing";
    case ControllerState::scanning:
      return "scanning";
    case ControllerState::fault:
      return "fault";
  }
  return "?";
}

Controller::Controller(const ControllerParams& params, Plant& plant, Clock& clock, SensorSuite& sensors,
                       const EffectSet& effects)
    : params_(params), plant_(plant), clock_(clock), sensors_(sensors), effects_(effects) {
  m_.angle = plant_.upper_angle();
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
  switch (m_.state) {
    case ControllerState::fault:
      return "in fault (" + m_.fault + "); reset first";
    case ControllerState::shearing:
      return "shearing; wait until the step is done";
    case ControllerState::scanning:
      return "scanning; wait until the scan is done";
    case ControllerState::loading:
    case ControllerState::idle:
    case ControllerState::holding:
      break;
  }
  if (load.mode == LoadMode::strain) {
    if (m_.state != ControllerState::holding) return "strain control holds a position; load the sample first";
    m_.mode = LoadMode::strain;
    m_.held_gap = plant_.piston_gap();
    return "";
  }
  if (!(load.target > 0) || !(load.rate > 0) || !(load.tolerance > 0))
    return "target, rate and tolerance must be > 0";
  if (m_.state == ControllerState::idle) m_.setpoint = measured_stress() > 0 ? measured_stress() : 0;
  m_.mode = LoadMode::stress;
  m_.load = load;
  m_.state = ControllerState::loading;
  m_.settled_since = -1;
  // The deadline allows the ramp, the settling, and the servo closing the whole gap at its speed
  // limit: a loose bed compacts before it carries the load, and that limit is in simulated time,
  // so under time compression the travel takes `factor` times longer on the instrument's clock.
  const double travel = clock_.factor() * std::max(0.0, plant_.piston_gap() - params_.min_gap) / params_.servo.max_speed;
  m_.load_deadline = clock_.instrument_time() + std::fabs(load.target - m_.setpoint) / load.rate +
                     load.settle_time + travel + params_.load_timeout;
  return "";
}

std::string Controller::shear(double target_angle, double angular_velocity) {
  switch (m_.state) {
    case ControllerState::holding:
      break;
    case ControllerState::idle:
      return "not under load; set a load first";
    case ControllerState::loading:
      return "the load has not settled yet";
    case ControllerState::shearing:
      return "already shearing";
    case ControllerState::scanning:
      return "scanning; wait until the scan is done";
    case ControllerState::fault:
      return "in fault (" + m_.fault + "); reset first";
  }
  if (!(angular_velocity > 0)) return "angular velocity must be > 0";
  if (target_angle == m_.angle) return "";
  m_.target_angle = target_angle;
  m_.angular_velocity = angular_velocity;
  m_.state = ControllerState::shearing;
  return "";
}

std::string Controller::scan(double duration) {
  if (m_.state != ControllerState::holding)
    return std::string("a scan needs a held load; the instrument is ") + state_name(m_.state);
  if (!(duration >= 0)) return "scan duration must be >= 0";
  m_.scan_duration = duration;
  m_.state = ControllerState::scanning;
  return "";
}

std::string Controller::hold(double duration) {
  if (m_.state != ControllerState::holding)
    return std::string("a hold needs a held load; the instrument is ") + state_name(m_.state);
  if (!(duration >= 0)) return "hold duration must be >= 0";
  rest(duration);
  return "";
}

void Controller::reset() {
  m_.state = ControllerState::idle;
  m_.fault.clear();
  m_.setpoint = 0;
  plant_.set_piston_velocity(0);
  plant_.set_angular_velocities(0, 0, RotationAxis{});
}

void Controller::stop() {
  if (m_.state != ControllerState::shearing) return;
  m_.target_angle = m_.angle;
  m_.state = ControllerState::holding;
}

void Controller::enter_fault(std::string reason) {
  m_.state = ControllerState::fault;
  m_.fault = std::move(reason);
  plant_.set_piston_velocity(0);
  plant_.set_angular_velocities(0, 0, RotationAxis{});
}

void Controller::rest(double duration) {
  // Nothing is integrated: the clock jumps, the contacts age, the sensors log the held state.
  plant_.set_piston_velocity(0);
  plant_.set_angular_velocities(0, 0, RotationAxis{});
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
  if (m_.state == ControllerState::idle || m_.state == ControllerState::fault) {
    plant_.set_piston_velocity(0);
    plant_.set_angular_velocities(0, 0, RotationAxis{});
    plant_.advance(dt);
    clock_.advance_simulated(dt);
    observe();
    return;
  }
  if (m_.state == ControllerState::scanning) {
    rest(m_.scan_duration);
    m_.state = ControllerState::holding;
    return;
  }

  // Vertical: the stress servo (ramping setpoint) or the held position.
  if (m_.mode == LoadMode::stress) {
    if (m_.state == ControllerState::loading) {
      const double step = clock_.simulated_rate(m_.load.rate) * dt;
      m_.setpoint = m_.setpoint < m_.load.target ? std::min(m_.load.target, m_.setpoint + step)
                                                 : std::max(m_.load.target, m_.setpoint - step);
    }
    // The ramp starts above zero after the first cycle; until the pistons touch the sample
    // the relative error is large and the servo closes at max_speed.
    plant_.set_piston_velocity(
        servo_velocity(params_.servo, measured_stress(), m_.setpoint, plant_.piston_gap()));
  } else {
    plant_.set_piston_velocity((m_.held_gap - plant_.piston_gap()) / dt);
  }

  // Rotation: the commanded increment of this cycle, as the effects let the pistons follow it.
  double upper_rate = 0, lower_rate = 0;
  if (m_.state == ControllerState::shearing) {
    const double remaining = m_.target_angle - m_.angle;
    const double increment = std::copysign(
        std::min(std::fabs(remaining), clock_.simulated_rate(m_.angular_velocity) * dt), remaining);
    const ShearIncrement actual = effects_.shear_increment(increment);
    upper_rate = actual.upper / dt;
    lower_rate = actual.lower / dt;
    m_.angle += increment;
    if (std::fabs(m_.target_angle - m_.angle) <= 1e-12 * std::max(1.0, std::fabs(m_.target_angle))) {
      m_.angle = m_.target_angle;
      m_.state = ControllerState::holding;
    }
  }
  plant_.set_angular_velocities(upper_rate, lower_rate, effects_.rotation_axis());
  plant_.advance(dt);
  clock_.advance_simulated(dt);
  observe();

  if (m_.state == ControllerState::loading) {
    const double now = clock_.instrument_time();
    const bool in_band =
        m_.setpoint == m_.load.target && std::fabs(measured_stress() - m_.load.target) < m_.load.tolerance;
    if (!in_band)
      m_.settled_since = -1;
    else if (m_.settled_since < 0)
      m_.settled_since = now;
    if (in_band && now - m_.settled_since >= m_.load.settle_time)
      m_.state = ControllerState::holding;
    else if (now > m_.load_deadline)
      enter_fault("normal load " + format_quantity(m_.load.target, Dimension::stress) +
                  " not reached in time (at " + format_quantity(measured_stress(), Dimension::stress) + ")");
  }
  check_limits();
}

ControllerState Controller::run_until_done(std::int64_t max_cycles) {
  for (std::int64_t i = 0; i < max_cycles; ++i) {
    if (m_.state == ControllerState::idle || m_.state == ControllerState::holding ||
        m_.state == ControllerState::fault)
      break;
    cycle();
  }
  return m_.state;
}

}  // namespace vmst::instrument
