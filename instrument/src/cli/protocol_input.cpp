#include "protocol_input.h"

#include <cstdio>

namespace vmst::cli {

std::optional<instrument::Protocol> read_protocol(const std::string& file_name) {
  instrument::ProtocolResult result = instrument::load_protocol(file_name);
  if (result.is_valid()) return std::move(result.protocol);
  for (const auto& problem : result.problems) std::fprintf(stderr, "%s\n", problem.to_string().c_str());
  std::fprintf(stderr, "vmst: %zu problem%s in %s; nothing was run\n", result.problems.size(),
               result.problems.size() == 1 ? "" : "s", file_name.c_str());
  return std::nullopt;
}

const instrument::Preset& choose_preset(const std::string& name, bool allow_full) {
  const instrument::Preset* preset = instrument::find_preset(name);
  if (!preset) {
    std::string names;
    for (const auto& p : instrument::presets()) names += (names.empty() ? "" : ", ") + std::string(p.name);
    throw UsageError("unknown preset '" + name + "' (one of: " + names + ")");
  }
  if (preset->needs_explicit_option && !allow_full)
    throw UsageError("preset '" + name +
                     "' simulates the whole cell and takes days; add --allow-full to mean it");
  return *preset;
}

}  // namespace vmst::cli
