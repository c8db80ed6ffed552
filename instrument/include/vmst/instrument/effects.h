// Named effects: imperfections of the instrument (DESIGN.md section 4) and of the model of the
// sample and of the imaging, the library the discrepancy workflow (issue 9) draws its candidate
// missing effects from. Each has its own parameters (unit, range, and an off value that makes it
// the identity), is off by default and is switched on from a protocol. They hook in at fixed
// points only, each the identity by default: the kinematics of a shear increment, the rotation
// axis, the sensor readings (while a run goes on), the DEM model of the sample before the pour
// (one call where the DEM cell is built), and what the virtual CT really does unknown to the
// reconstruction (one call where the scanner acquires). Adding one is one file in src/effects/
// plus one line in the registry (src/effects/registry.h).
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "vmst/instrument/units.h"

namespace vmst::xray {
struct CtParams;
}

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

// The DEM model of the sample as the cell builds it before the pour (DESIGN.md section 3), in the
// terms model effects change. The cell fills it from the protocol, lets the effects change it,
// and builds its contact law, gravity and pour from it; unchanged, the cell is what it was.
struct SampleModel {
  double friction = 0;          // particle-particle sliding coefficient mu [-]
  double wall_friction = 0;     // particle-wall (capillary, pistons) sliding coefficient [-]
  double rolling_friction = 0;  // constant rolling torque arm mu_r, of r_eff, added to the load-dependent one [-]
  double adhesion = 0;          // pull-off force F_adh at <r_eff> [N]
  double caking_time = 0;       // t_c of the age-dependent adhesion, instrument time [s]; 0: none.
                                // Only KCl's law (model 3) has one; glass beads' (model 1) has none
  double gravity = 9.81;        // [m/s^2]; the fill's raised gravity scales with it
  double pour_gradient = 0;     // extra downward speed of the lowest beads of the pour, falling
                                // linearly to 0 at the top of the pour column [m/s]
};

// What the virtual CT really does that its reconstruction does not know (nominal: nothing).
struct ImagingErrors {
  double spectral_variance = 0;  // > 0: the tube's polychromatic spectrum narrowed to this fraction
                                 // of its energy variance about the model's effective energy (beam
                                 // hardening); 0: the monochromatic model at the effective energy
  double axis_offset = 0;   // centre of rotation displaced along detector u, at the axis [m]
  double blur = 0;          // PSF sigma at the sample, added in quadrature to the detector's [m]
};

// Observable groups an effect moves: the vocabulary shared with the discrepancy workflow
// (`vmst diagnose`), which computes one group of residuals for each.
enum class Observable : std::uint8_t {
  torque,           // torque over shear angle
  axial_position,   // upper piston position over shear angle
  band_height,      // shear band centre z_sb(r)
  band_width,       // shear band width w_sb(r)
  axis_harmonic,    // azimuthal first harmonic of the displacements (axis offset and tilt)
  capillary_centre, // where the capillary is in the tomogram
  density,          // number density n(r, z)
  piston_rotation,  // piston rotations measured from the images
  grey_profile,     // tomogram grey values across the cell
  wall_profile,     // tomogram grey values across the capillary wall, finely
  grey_noise,       // the tomogram's noise in the air outside the capillary
};
inline constexpr int kObservableCount = 11;
std::string_view observable_name(Observable observable);  // as in the comments above: "band_height"

// Where an effect acts, which says what a simulation must redo to show it.
enum class EffectStage : std::uint8_t {
  instrument,   // kinematics, rotation axis, sensors: from the moment it is switched on
  model,        // the DEM contact law: from the start (the pour too); kept by a restart from a
                // checkpoint, which holds the state and not the law
  preparation,  // the pour and the bed's weight: only a run prepared with it shows it (a checkpoint
                // restores gravity)
  imaging,      // the virtual CT: every scan from the moment it is switched on
};
std::string_view stage_name(EffectStage stage);

// The hooks; each default is the identity, an effect overrides the ones it touches.
class Effect {
 public:
  virtual ~Effect() = default;
  virtual void shear_increment(ShearIncrement&) const {}
  virtual void rotation_axis(RotationAxis&) const {}
  // Added to the reading of `sensor` at instrument time t [s], in the sensor's SI unit.
  virtual double sensor_offset(SensorId, double /*instrument_time*/) const { return 0; }
  virtual void sample_model(SampleModel&) const {}
  virtual void imaging(ImagingErrors&) const {}
};

struct EffectType {
  std::string_view name;
  std::string_view summary;
  std::span<const EffectParameter> parameters;
  std::unique_ptr<Effect> (*make)(std::span<const double> values);  // values in parameter order, SI
  EffectStage stage = EffectStage::instrument;
  std::span<const Observable> moves;  // the observable groups it should move
  // In the discrepancy workflow's library of candidate missing effects. Sensor drift is not, on
  // purpose: the workflow's tests hide it as the effect it must leave "unexplained".
  bool is_candidate = false;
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
  explicit EffectSet(std::span<const EffectSetting> settings);
  // Replaces the setting of the named effect (an all-off setting removes it).
  void set(const EffectSetting& setting);
  const std::vector<EffectSetting>& settings() const { return settings_; }

  ShearIncrement shear_increment(double commanded) const;
  RotationAxis rotation_axis() const;
  double sensor_offset(SensorId sensor, double instrument_time) const;
  SampleModel sample_model(SampleModel nominal) const;
  ImagingErrors imaging_errors() const;

 private:
  void rebuild();
  std::vector<EffectSetting> settings_;
  std::vector<std::shared_ptr<const Effect>> active_;
};

// The acquisition as the imaging errors make it, from the scan the reconstruction assumes: the
// scanner acquires with the result and reconstructs with `nominal`.
xray::CtParams with_imaging_errors(const xray::CtParams& nominal, const ImagingErrors& errors);

}  // namespace vmst::instrument
