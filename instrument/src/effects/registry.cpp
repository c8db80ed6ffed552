#include "effects/registry.h"

#include <vector>

namespace vmst::instrument {

std::span<const EffectType> effect_types() {
  // Built on first use: the effect constants are constant-initialised, so this is safe
  // whatever the order in which files are initialised.
#define VMST_LIST_EFFECT(name) effects::name,
  static const std::vector<EffectType> kTypes = {VMST_INSTRUMENT_EFFECTS(VMST_LIST_EFFECT)};
#undef VMST_LIST_EFFECT
  return kTypes;
}

}  // namespace vmst::instrument
