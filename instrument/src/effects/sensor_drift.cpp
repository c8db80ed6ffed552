// Offsets of the force and torque sensors: a constant bias plus a drift that grows linearly
// with instrument time (zero drift of strain-gauge cells).
#include "effects/registry.h"

namespace vmst::instrument::effects {
namespace {

constexpr double kHour = 3600.0;

template <SensorId kSensor>
class SensorDrift final : public Effect {
 public:
  explicit SensorDrift(std::span<const double> v) : bias_(v[0]), drift_per_hour_(v[1]) {}
  double sensor_offset(SensorId sensor, double instrument_time) const override {
    return sensor == kSensor ? bias_ + drift_per_hour_ * instrument_time / kHour : 0.0;
  }

 private:
  double bias_, drift_per_hour_;
};

constexpr EffectParameter kForceParameters[] = {
    {"bias", Dimension::force, -1.0, 1.0, 0.0, "constant offset of the normal force reading"},
    {"drift_per_hour", Dimension::force, -1.0, 1.0, 0.0, "growth of the offset per hour of instrument time"},
};
constexpr EffectParameter kTorqueParameters[] = {
    {"bias", Dimension::torque, -1e-3, 1e-3, 0.0, "constant offset of the torque reading"},
    {"drift_per_hour", Dimension::torque, -1e-3, 1e-3, 0.0,
     "growth of the offset per hour of instrument time"},
};
// The force reading closes the load servo's loop: its offset changes the load really applied,
// hence the torque and the piston position, as well as the reading. Not candidates of the
// discrepancy workflow's library (see EffectType::is_candidate).
constexpr Observable kForceMoves[] = {Observable::torque, Observable::axial_position};
constexpr Observable kTorqueMoves[] = {Observable::torque};

}  // namespace

extern const EffectType kForceSensorDrift = {
    "force_sensor_drift", "bias and linear drift of the normal force sensor", kForceParameters,
    [](std::span<const double> v) -> std::unique_ptr<Effect> {
      return std::make_unique<SensorDrift<SensorId::normal_force>>(v);
    },
    EffectStage::instrument, kForceMoves, false};
extern const EffectType kTorqueSensorDrift = {"torque_sensor_drift",
                                              "bias and linear drift of the torque sensor", kTorqueParameters,
                                              [](std::span<const double> v) -> std::unique_ptr<Effect> {
                                                return std::make_unique<SensorDrift<SensorId::torque>>(v);
                                              },
                                              EffectStage::instrument, kTorqueMoves, false};

}  // namespace vmst::instrument::effects
