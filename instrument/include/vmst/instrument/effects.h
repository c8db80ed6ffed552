// Named imperfections of the instrument (DESIGN.md section 4), each with its own parameters
// (unit, range, and an off value that makes it the identity), off by default and switched on
// from a protocol. They hook into the instrument at fixed points only: the kinematics of a
// shear increment, the rotation axis, and the sensor readings. Adding one is one file in
// src/effects/ plus one line in the registry (src/effects/registry.cpp).
#pragma once

#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "vmst/instrument/units.h"

namespace vmst::instrument {

enum class SensorId { normal_force, torque, axial_position, upper_angle, lower_angle };
inline constexpr int kSensorCount = 5;

struct EffectParameter {
  std::string_view name;
  Dimension dimension;
  double min, max;  // allowed range [SI]
  double off;       // the value at which the effect does nothing [SI]
  std::string_view help;
};

// One rotation step of the upper piston as commanded, and what the pistons really do.
struct ShearIncrement {
  double commanded = 0;  // upper piston, commanded [rad]
  double upper = 0;      // upper piston, actual [rad]
  double lower = 0;      // lower piston, actual (nominally fixed) [rad]
};

// Where the rotation axis of the upper piston and capillary really is, relative to the
// capillary axis: a parallel offset at the lower piston face, and a tilt about a horizontal
// direction at azimuth tilt_azimuth. Nominal: all zero.
struct RotationAxis {
  double offset_x = 0, offset_y = 0;  // [m]
  double tilt = 0;                    // [rad]
  double tilt_azimuth = 0;            // [rad], direction towards which the axis leans
};

// The hooks; each default is the identity, an effect overrides the ones it touches.
class Effect {
 public:
  virtual ~Effect() = default;
  virtual void shear_increment(ShearIncrement&) const {}
  virtual void rotation_axis(RotationAxis&) const {}
  // Added to the reading of `sensor` at instrument time t [s], in the sensor's SI unit.
  virtual double sensor_offset(SensorId, double /*instrument_time*/) const { return 0; }
};

struct EffectType {
  std::string_view name;
  std::string_view summary;
  std::span<const EffectParameter> parameters;
  std::unique_ptr<Effect> (*make)(std::span<const double> values);  // values in parameter order, SI
};

// The registry, in the order `vmst plan` lists them.
std::span<const EffectType> effect_types();
const EffectType* find_effect_type(std::string_view name);

// One effect as a protocol sets it: values in the order of its parameters (SI).
struct EffectSetting {
  std::string name;
  std::vector<double> values;
  bool is_off() const;  // every value at its off value
};

// The effects active at one moment of a run, applied in registry order.
class EffectSet {
 public:
  EffectSet() = default;
  // Replaces the setting of the named effect (an all-off setting removes it).
  void set(const EffectSetting& setting);
  const std::vector<EffectSetting>& settings() const { return settings_; }

  ShearIncrement shear_increment(double commanded) const;
  RotationAxis rotation_axis() const;
  double sensor_offset(SensorId sensor, double instrument_time) const;

 private:
  void rebuild();
  std::vector<EffectSetting> settings_;
  std::vector<std::shared_ptr<const Effect>> active_;
};

// Rotates point p = (x, y, z) by angle about the given axis (z measured from the lower
// piston face). The nominal axis is the z axis; used by a cell to move walls, and by tests.
struct Point3 {
  double x = 0, y = 0, z = 0;
};
Point3 rotate_about_axis(const RotationAxis& axis, Point3 p, double angle);

}  // namespace vmst::instrument
