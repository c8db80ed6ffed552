// A protocol expanded into the flat list of actions the controller executes, each with its
// instrument time (what the real instrument would take), the commanded angle and load.
// The timeline depends on the protocol only, never on the preset.
#pragma once

#include <variant>
#include <vector>

#include "vmst/instrument/protocol.h"

namespace vmst::instrument {

// One rotation of the upper piston, from angle `from` to `to` at `angular_velocity`.
struct ShearMove {
  double from = 0, to = 0;      // [rad]
  double angular_velocity = 0;  // [rad/s]
};

using Action = std::variant<SetLoad, Hold, ShearMove, Scan, Checkpoint, ChangeEffects, Reset>;

struct PlannedAction {
  Action action;
  int line = 0;         // protocol line it comes from
  double start = 0;     // instrument time at its start [s]
  double duration = 0;  // instrument time it takes [s] (loading: ramp plus settle time)
  double angle = 0;     // commanded upper piston angle when it ends [rad]
  double stress = 0;    // normal stress setpoint when it ends [Pa]
  int scan_index = -1;  // 0, 1, ... for scans; -1 otherwise
};

struct Timeline {
  std::vector<PlannedAction> actions;
  double total_time = 0;  // instrument time of the whole protocol [s]
  int scan_count = 0;
  double final_angle = 0;  // [rad]
};

// Expands repeats and torsion series. Problems found on the way (angles not reached in whole
// steps, shear before any load, loads outside the limits) are appended to `problems`.
Timeline expand(const Protocol& protocol, std::vector<Problem>& problems);

const char* action_name(const Action& action);

}  // namespace vmst::instrument
