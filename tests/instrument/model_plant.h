// A model sample for controller tests: a spring (linear, or Hertzian with exponent 3/2)
// between the pistons, pistons that follow their set velocities exactly, optional yield
// (force capped) and dilatancy (the contact gap grows with the shear angle).
#pragma once

#include <algorithm>
#include <cmath>

#include "vmst/instrument/plant.h"

namespace vmst::instrument::testing {

template <typename Interface>
class SpringModel : public Interface {
 public:
  double stiffness = 785;  // k: F = k (h0 - h)^exponent [N/m^exponent]
  double exponent = 1;
  double contact_gap = 2e-3;  // h0 at zero angle [m]
  double dilatancy = 0;       // dh0/dtheta [m/rad]
  double max_force = 1e9;     // the sample yields beyond this [N]
  double friction = 0.5;      // torque = friction F 2R/3 (a sliding disc)
  double radius = 1e-3;
  double gap = 2.01e-3;
  double upper = 0, lower = 0;
  double aged = 0;  // sum of rest times [s, simulated]

  double normal_force() const override {
    const double overlap = contact_gap + dilatancy * (upper - lower) - gap;
    return overlap > 0 ? std::min(max_force, stiffness * std::pow(overlap, exponent)) : 0.0;
  }
  double torque() const override { return friction * normal_force() * 2 * radius / 3; }
  double piston_gap() const override { return gap; }
  double upper_angle() const override { return upper; }
  double lower_angle() const override { return lower; }
  void set_piston_velocity(double v) override { velocity_ = v; }
  void set_angular_velocities(double u, double l, const RotationAxis&) override { upper_rate_ = u, lower_rate_ = l; }
  void advance(double dt) override {
    gap += velocity_ * dt;
    upper += upper_rate_ * dt;
    lower += lower_rate_ * dt;
  }
  void rest(double dt) override { aged += dt; }

 private:
  double velocity_ = 0, upper_rate_ = 0, lower_rate_ = 0;
};

using SpringPlant = SpringModel<Plant>;

}  // namespace vmst::instrument::testing
