#include "vmst/instrument/effects.h"

namespace vmst::instrument {

const EffectType* find_effect_type(std::string_view name) {
  for (const EffectType& type : effect_types())
    if (type.name == name) return &type;
  return nullptr;
}

bool EffectSetting::is_off() const {
  const EffectType* type = find_effect_type(name);
  if (!type) return true;
  for (std::size_t i = 0; i < values.size() && i < type->parameters.size(); ++i)
    if (values[i] != type->parameters[i].off) return false;
  return true;
}

EffectSet::EffectSet(std::span<const EffectSetting> settings) {
  for (const EffectSetting& setting : settings) set(setting);
}

void EffectSet::set(const EffectSetting& setting) {
  std::erase_if(settings_, [&](const EffectSetting& s) { return s.name == setting.name; });
  if (!setting.is_off()) settings_.push_back(setting);
  rebuild();
}

void EffectSet::rebuild() {
  // Registry order, so that the result does not depend on the order a protocol names them.
  active_.clear();
  for (const EffectType& type : effect_types())
    for (const EffectSetting& setting : settings_)
      if (setting.name == type.name) active_.push_back(type.make(setting.values));
}

ShearIncrement EffectSet::shear_increment(double commanded) const {
  ShearIncrement increment{commanded, commanded, 0.0};
  for (const auto& effect : active_) effect->shear_increment(increment);
  return increment;
}

RotationAxis EffectSet::rotation_axis() const {
  RotationAxis axis;
  for (const auto& effect : active_) effect->rotation_axis(axis);
  return axis;
}

double EffectSet::sensor_offset(SensorId sensor, double instrument_time) const {
  double offset = 0;
  for (const auto& effect : active_) offset += effect->sensor_offset(sensor, instrument_time);
  return offset;
}

SampleModel EffectSet::sample_model(SampleModel nominal) const {
  for (const auto& effect : active_) effect->sample_model(nominal);
  return nominal;
}

ImagingErrors EffectSet::imaging_errors() const {
  ImagingErrors errors;
  for (const auto& effect : active_) effect->imaging(errors);
  return errors;
}

std::string_view observable_name(Observable observable) {
  switch (observable) {
    case Observable::torque: return "torque";
    case Observable::axial_position: return "axial_position";
    case Observable::band_height: return "band_height";
    case Observable::band_width: return "band_width";
    case Observable::axis_harmonic: return "axis_harmonic";
    case Observable::capillary_centre: return "capillary_centre";
    case Observable::density: return "density";
    case Observable::piston_rotation: return "piston_rotation";
    case Observable::grey_profile: return "grey_profile";
    case Observable::wall_profile: return "wall_profile";
    case Observable::grey_noise: return "grey_noise";
  }
  return "?";
}

std::string_view stage_name(EffectStage stage) {
  switch (stage) {
    case EffectStage::instrument: return "instrument";
    case EffectStage::model: return "model";
    case EffectStage::preparation: return "preparation";
    case EffectStage::imaging: return "imaging";
  }
  return "?";
}

}  // namespace vmst::instrument
