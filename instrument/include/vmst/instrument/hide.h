// Hidden-effect data for the discrepancy workflow (issue 9): a session recorded with effects
// switched on that nothing in it reveals, as a real measurement would be, and a sealed file
// beside it with what was hidden, which only a test harness opens.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "vmst/instrument/effects.h"
#include "vmst/instrument/preset.h"
#include "vmst/instrument/protocol.h"

namespace vmst::instrument {

// "NAME:PARAM=VALUE[,PARAM=VALUE...]", values with units as a protocol writes them
// ("centre_of_rotation:offset=4 um"); parameters not named stay at their off values. Throws
// std::invalid_argument naming what is wrong (unknown effect or parameter, unit, range).
EffectSetting parse_effect_option(std::string_view text);
// The same text back, every parameter in readable units to 6 digits ("detector_blur:sigma=2 um").
std::string effect_option_text(const EffectSetting& setting);

struct HideOptions {
  std::string sealed;  // the sealed file; "": SESSION.sealed.json beside the session directory
  int threads = 0;     // DEM threads; 0: dem's choice
};

struct HiddenSession {
  std::string session;     // the session directory
  std::string sealed;      // the sealed file (JSON)
  std::string truth;       // the ground truth moved out of the session: SEALED without .json + ".truth"
  std::string failure;     // "" or why the run stopped early (the session holds the steps done)
};

// Runs `protocol` on `preset` with the `hidden` effects on from the start (replacing a setting of
// the same effect in the protocol), and writes the session at `session_dir` as `vmst run` does,
// except that its metadata are those of `protocol` as given: the protocol text, the expanded
// steps and the parameters name no hidden effect and hold none of its values. The ground truth
// (true particles, DEM checkpoints, which hold the effects) is moved out of the session next to
// the sealed file, which records the hidden settings. Throws std::invalid_argument for a bad
// setting and when the session or sealed file exists, SessionError when writing fails.
HiddenSession hide_effects(const Protocol& protocol, const Preset& preset, std::span<const EffectSetting> hidden,
                           const std::string& session_dir, const HideOptions& options = {});

}  // namespace vmst::instrument
