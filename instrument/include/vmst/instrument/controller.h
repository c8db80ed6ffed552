// The instrument controller: a state machine (idle, loading, holding, shearing, scanning,
// fault) that drives a Plant, with the normal-stress servo on the upper piston, the clock and
// the sensors. Commands are accepted or refused at once (with the reason); the work happens
// over later cycles, as on the real device, so that a command server can sit on top.
//
// Transitions: idle -> loading (set_load, stress); loading -> holding (settled: |sigma - target|
// < tolerance for the settle time); holding -> loading (new set_load); holding -> shearing
// (shear); shearing -> holding (commanded angle reached); holding -> scanning (scan);
// scanning -> holding (scan time passed, as a rest); any -> fault (load not reached in time,
// piston at a travel limit, force beyond the sensor range); fault -> idle (reset).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "vmst/instrument/clock.h"
#include "vmst/instrument/effects.h"
#include "vmst/instrument/plant.h"
#include "vmst/instrument/protocol.h"
#include "vmst/instrument/sensors.h"

namespace vmst::instrument {

// The chapter's rule: the upper piston moves at a rate proportional to the stress error,
//   v = gain * gap * (sigma - sigma_set) / sigma_set,   |v| <= max_speed,
// i.e. a relative gap rate of `gain` per unit relative error. On a sample of bulk stiffness
// E (sigma = E (h0 - h) / h0) the error decays at rate gain * E / sigma_set; the loop is free
// of oscillation while that rate times the cycle time stays below 1. (The 2D study asks for a
// control constant > 20 x the shear rate, so that the load follows dilatancy.)
struct ServoParams {
  double gain = 50;         // [1/s, simulated]
  double max_speed = 5e-3;  // [m/s, simulated]
  std::vector<std::string> validate() const;
};

double servo_velocity(const ServoParams& params, double stress, double setpoint, double gap);

struct ControllerParams {
  ServoParams servo;
  double cycle = 1e-6;        // simulated time per controller cycle [s]
  double cell_radius = 1e-3;  // sigma = F / (pi R^2) [m]
  double min_gap = 0.1e-3;    // piston travel limits [m]
  double max_gap = 12e-3;
  double max_force = 1.0;     // force sensor range [N]
  double load_timeout = 600;  // allowed beyond ramp, settle time and the servo's travel [s, instrument]
  std::vector<std::string> validate() const;
};

enum class ControllerState { idle, loading, holding, shearing, scanning, fault };
const char* state_name(ControllerState state);

// Everything the controller remembers between cycles: what a checkpoint stores.
struct ControllerMemory {
  ControllerState state = ControllerState::idle;
  std::string fault;
  LoadMode mode = LoadMode::stress;
  SetLoad load;               // the last accepted load command
  double setpoint = 0;        // ramping towards load.target [Pa]
  double load_deadline = 0;   // instrument time by which loading must have settled [s]
  double settled_since = -1;  // instrument time the stress entered the tolerance band; -1: outside
  double held_gap = 0;        // strain control holds this gap [m]
  double angle = 0;           // commanded upper-piston angle [rad]
  double target_angle = 0, angular_velocity = 0;
  double scan_duration = 0;
};

class Controller {
 public:
  Controller(const ControllerParams& params, Plant& plant, Clock& clock, SensorSuite& sensors,
             const EffectSet& effects);

  ControllerState state() const { return m_.state; }
  const std::string& fault_reason() const { return m_.fault; }
  LoadMode mode() const { return m_.mode; }
  double stress_setpoint() const { return m_.setpoint; }  // current (ramping) setpoint [Pa]
  double commanded_angle() const { return m_.angle; }     // [rad]
  const ControllerMemory& memory() const { return m_; }
  void restore(const ControllerMemory& memory) { m_ = memory; }
  // Normal stress as the servo sees it: the load cell with its bias and effects, no noise [Pa].
  double measured_stress() const;

  // Commands. Each returns "" when accepted, else the reason it was refused (state unchanged).
  std::string set_load(const SetLoad& load);
  std::string shear(double target_angle, double angular_velocity);  // [rad], [rad/s instrument]
  std::string scan(double duration);                                // [s instrument]; a rest at the held load
  std::string hold(double duration);                                // [s instrument]; a rest, done at once
  void reset();                                                     // fault (or anything) -> idle, load off
  // Ends a move at the angle reached: shearing -> holding at once, without another cycle.
  void stop();

  // One controller cycle: servo, drive, plant.advance, clock, sensors, transitions.
  void cycle();
  // Cycles until idle, holding or fault, at most max_cycles; returns the state reached.
  ControllerState run_until_done(std::int64_t max_cycles);

 private:
  void enter_fault(std::string reason);
  void rest(double duration);
  void observe();
  void check_limits();

  ControllerParams params_;
  Plant& plant_;
  Clock& clock_;
  SensorSuite& sensors_;
  const EffectSet& effects_;

  ControllerMemory m_;
};

}  // namespace vmst::instrument
