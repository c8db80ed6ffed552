// The effect types, one per file in this folder. To add one: write its file defining
// `extern const EffectType kName`, and add one X(kName) line to the list below.
#pragma once

#include "vmst/instrument/effects.h"

#define VMST_INSTRUMENT_EFFECTS(X) \
  X(kLowerPistonDrag)              \
  X(kRotationAxisMisalignment)     \
  X(kForceSensorDrift)             \
  X(kTorqueSensorDrift)            \
  X(kContactFriction)              \
  X(kWallFriction)                 \
  X(kRollingResistance)            \
  X(kCakingTime)                   \
  X(kCohesion)                     \
  X(kGravity)                      \
  X(kDensityGradient)              \
  X(kBeamHardening)                \
  X(kCentreOfRotation)             \
  X(kDetectorBlur)

namespace vmst::instrument::effects {
#define VMST_DECLARE_EFFECT(name) extern const EffectType name;
VMST_INSTRUMENT_EFFECTS(VMST_DECLARE_EFFECT)
#undef VMST_DECLARE_EFFECT
}  // namespace vmst::instrument::effects
