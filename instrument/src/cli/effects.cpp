// `vmst effects`: the imperfections a protocol can switch on, with their parameters.
#include <cstdio>
#include <string>

#include "subcommands.h"
#include "vmst/instrument/cli.h"
#include "vmst/instrument/effects.h"

namespace vmst::cli {

int run_effects(std::span<const std::string> args) {
  Options options("effects",
                  "Lists the effects (imperfections) a protocol can switch on, with their parameters.", args);
  if (!options.finish()) return 0;
  using namespace vmst::instrument;
  for (const EffectType& type : effect_types()) {
    std::printf("%.*s: %.*s\n", static_cast<int>(type.name.size()), type.name.data(),
                static_cast<int>(type.summary.size()), type.summary.data());
    std::string moves;
    for (const Observable o : type.moves) moves += (moves.empty() ? "" : ", ") + std::string(observable_name(o));
    std::printf("  acts on the %s%s; moves %s\n", std::string(stage_name(type.stage)).c_str(),
                type.is_candidate ? "" : " (not a diagnose candidate)", moves.c_str());
    for (const EffectParameter& p : type.parameters)
      std::printf("  %-16.*s %s to %s, off at %s: %.*s\n", static_cast<int>(p.name.size()), p.name.data(),
                  format_quantity(p.min, p.dimension).c_str(), format_quantity(p.max, p.dimension).c_str(),
                  format_quantity(p.off, p.dimension).c_str(), static_cast<int>(p.help.size()),
                  p.help.data());
  }
  std::printf(
      "\nin a protocol:  effects: {lower_piston_drag: {fraction: 0.38}}   (top level: from the start;\n"
      "as a step: from then on, not for model or preparation effects; `name: off` switches one off)\n"
      "hidden in a session:  vmst hide PROTOCOL --effect cohesion:factor=2 -o SESSION\n");
  return 0;
}

}  // namespace vmst::cli
