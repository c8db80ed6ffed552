// What the controller drives: the narrow interface a cell (the DEM torsion cell, or a model
// sample in tests) provides. All times are simulated time; the controller converts.
#pragma once

namespace vmst::instrument {

struct RotationAxis;

class Plant {
 public:
  virtual ~Plant() = default;
  // Readings of the true state.
  virtual double normal_force() const = 0;  // on the upper piston, compressive > 0 [N]
  virtual double torque() const = 0;        // on the upper piston about the axis [N m]
  virtual double piston_gap() const = 0;    // distance between the piston faces [m]
  virtual double upper_angle() const = 0;   // [rad]
  virtual double lower_angle() const = 0;   // [rad]
  // Set points for the next advance.
  virtual void set_piston_velocity(double velocity) = 0;                // upper piston, up > 0 [m/s]
  // [rad/s]; the upper piston and the capillary turn about `axis` (nominal: the capillary's own).
  virtual void set_angular_velocities(double upper, double lower, const RotationAxis& axis) = 0;
  // Integrates the cell by dt [s, simulated].
  virtual void advance(double dt) = 0;
  // A rest: nothing moves, every contact ages by dt [s, simulated] (caking, DESIGN.md section 3).
  virtual void rest(double dt) = 0;
};

}  // namespace vmst::instrument
