// Shared by the subcommands that take a protocol: load it, print every problem, and pick the
// preset (refusing `full` unless it is asked for explicitly).
#pragma once

#include <optional>
#include <string>

#include "vmst/instrument/cli.h"
#include "vmst/instrument/preset.h"
#include "vmst/instrument/protocol.h"

namespace vmst::cli {

// The valid protocol, or nullopt after printing every problem to stderr (exit status 2).
std::optional<instrument::Protocol> read_protocol(const std::string& file_name);

// Throws UsageError for an unknown preset, or `full` without --allow-full.
const instrument::Preset& choose_preset(const std::string& name, bool allow_full);

}  // namespace vmst::cli
