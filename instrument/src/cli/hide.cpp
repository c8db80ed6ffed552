// `vmst hide PROTOCOL --effect NAME:PARAM=VALUE[,...] [--effect ...] [--preset P] -o SESSION
// [--sealed FILE]`: a measured session with effects hidden in it, for the discrepancy workflow's
// tests; what was hidden goes to the sealed file only (hide.h).
#include <cstdio>
#include <filesystem>

#include "protocol_input.h"
#include "subcommands.h"
#include "vmst/instrument/hide.h"

namespace vmst::cli {

int run_hide(std::span<const std::string> raw_args) {
  // --effect may be given more than once; Options takes each option once, so they are taken here.
  std::vector<std::string> args;
  std::vector<instrument::EffectSetting> hidden;
  for (std::size_t i = 0; i < raw_args.size(); ++i) {
    const std::string& a = raw_args[i];
    if (a == "--effect" || a.starts_with("--effect=")) {
      std::string text = a.size() > 8 ? a.substr(9) : "";
      if (text.empty()) {
        if (i + 1 == raw_args.size()) throw UsageError("hide: --effect needs NAME:PARAM=VALUE[,...]");
        text = raw_args[++i];
      }
      try {
        hidden.push_back(instrument::parse_effect_option(text));
      } catch (const std::invalid_argument& error) {
        throw UsageError(std::string("hide: ") + error.what());
      }
      continue;
    }
    args.push_back(a);
  }
  Options options("hide",
                  "Runs a protocol with effects hidden in it (--effect NAME:PARAM=VALUE[,...], repeatable; see "
                  "`vmst effects`) and writes a session that does not reveal them, and a sealed file that does.",
                  args);
  const auto output = options.value("output", "session directory (-o), required");
  const auto sealed = options.value("sealed", "the sealed file; default SESSION.sealed.json");
  const std::string preset_name = options.value_or("preset", "quick", "quick, standard or full");
  const bool allow_full = options.flag("allow-full", "permit the full preset (the chapter's whole cell)");
  const long threads = options.integer_or("threads", 0, "DEM threads (0: automatic)");
  const auto files = options.positionals("PROTOCOL", 1, 1);
  if (!options.finish()) return 0;
  if (!output) throw UsageError("hide: -o SESSION is required");
  if (hidden.empty()) throw UsageError("hide: nothing to hide: give at least one --effect");
  if (std::filesystem::exists(*output) && !std::filesystem::is_empty(*output))
    throw UsageError("hide: '" + *output + "' exists and is not empty");
  const instrument::Preset& preset = choose_preset(preset_name, allow_full);
  auto protocol = read_protocol(files[0]);
  if (!protocol) return kExitUsage;
  instrument::HideOptions hide;
  hide.sealed = sealed.value_or("");
  hide.threads = static_cast<int>(threads);
  instrument::HiddenSession result;
  try {
    result = instrument::hide_effects(*protocol, preset, hidden, *output, hide);
  } catch (const std::invalid_argument& error) {
    throw UsageError(error.what());
  }
  std::printf("session  %s (%s preset): %zu effect(s) hidden\nsealed   %s\ntruth    %s\n", result.session.c_str(),
              std::string(preset.name).c_str(), hidden.size(), result.sealed.c_str(), result.truth.c_str());
  if (!result.failure.empty()) {
    std::fprintf(stderr, "vmst hide: %s\n", result.failure.c_str());
    return kExitFailure;
  }
  return 0;
}

}  // namespace vmst::cli
