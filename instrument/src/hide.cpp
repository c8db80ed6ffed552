#include "vmst/instrument/hide.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "cli/json.h"
#include "vmst/instrument/join/prepared_run.h"
#include "vmst/instrument/run.h"
#include "vmst/instrument/version.h"

namespace vmst::instrument {
namespace {

namespace fs = std::filesystem;

std::string_view trim(std::string_view text) {
  while (!text.empty() && text.front() == ' ') text.remove_prefix(1);
  while (!text.empty() && text.back() == ' ') text.remove_suffix(1);
  return text;
}

void check_setting(const EffectSetting& setting) {
  const EffectType* type = find_effect_type(setting.name);
  if (!type) throw std::invalid_argument("hide: unknown effect '" + setting.name + "'");
  if (setting.values.size() != type->parameters.size())
    throw std::invalid_argument("hide: " + setting.name + " takes " + std::to_string(type->parameters.size()) +
                                " values");
  for (std::size_t i = 0; i < setting.values.size(); ++i) {
    const EffectParameter& p = type->parameters[i];
    const double v = setting.values[i];
    if (!(v >= p.min && v <= p.max))
      throw std::invalid_argument("hide: " + setting.name + "." + std::string(p.name) + " = " +
                                  format_quantity(v, p.dimension) + " is outside " +
                                  format_quantity(p.min, p.dimension) + " to " + format_quantity(p.max, p.dimension));
  }
}

void write_sealed(const HiddenSession& hidden, const Protocol& protocol, const Preset& preset,
                  std::span<const EffectSetting> settings) {
  cli::JsonWriter json;
  json.begin_object().field("session", hidden.session).field("truth", hidden.truth);
  json.field("protocol", protocol.file).field("preset", preset.name);
  json.field("seed", static_cast<std::int64_t>(protocol.seed)).field("failure", hidden.failure);
  json.key("hidden").begin_array();
  for (const EffectSetting& setting : settings) {
    const EffectType& type = *find_effect_type(setting.name);
    json.begin_object().field("name", setting.name).field("option", effect_option_text(setting));
    json.key("parameters").begin_object();
    for (std::size_t i = 0; i < setting.values.size(); ++i) json.field(type.parameters[i].name, setting.values[i]);
    json.end_object().end_object();
  }
  json.end_array().end_object();
  const std::string temporary = hidden.sealed + ".tmp";
  {
    std::ofstream out(temporary);
    out << json.str() << "\n";
    if (!out.flush()) throw SessionWriteError("hide: cannot write the sealed file " + hidden.sealed);
  }
  fs::rename(temporary, hidden.sealed);
}

}  // namespace

EffectSetting parse_effect_option(std::string_view text) {
  const std::string whole(text);
  const auto colon = text.find(':');
  const std::string name(trim(text.substr(0, colon)));
  const EffectType* type = find_effect_type(name);
  if (!type) {
    std::string known;
    for (const EffectType& t : effect_types()) known += (known.empty() ? "" : ", ") + std::string(t.name);
    throw std::invalid_argument("--effect '" + whole + "': unknown effect '" + name + "'; known: " + known);
  }
  EffectSetting setting{name, {}};
  for (const EffectParameter& p : type->parameters) setting.values.push_back(p.off);
  if (colon == std::string_view::npos) throw std::invalid_argument("--effect '" + whole + "': expected NAME:PARAM=VALUE");
  std::string_view rest = text.substr(colon + 1);
  while (!rest.empty()) {
    const auto comma = rest.find(',');
    const std::string_view item = rest.substr(0, comma);
    rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
    const auto equals = item.find('=');
    if (equals == std::string_view::npos)
      throw std::invalid_argument("--effect '" + whole + "': '" + std::string(item) + "' is not PARAM=VALUE");
    const std::string key(trim(item.substr(0, equals)));
    std::size_t i = 0;
    while (i < type->parameters.size() && type->parameters[i].name != key) ++i;
    if (i == type->parameters.size()) {
      std::string names;
      for (const auto& p : type->parameters) names += (names.empty() ? "" : ", ") + std::string(p.name);
      throw std::invalid_argument("--effect '" + whole + "': " + name + " has no parameter '" + key +
                                  "'; expected one of: " + names);
    }
    const EffectParameter& p = type->parameters[i];
    try {
      setting.values[i] = parse_quantity(item.substr(equals + 1), p.dimension);
    } catch (const UnitError& error) {
      throw std::invalid_argument("--effect '" + whole + "': " + key + ": " + error.what());
    }
    if (!(setting.values[i] >= p.min && setting.values[i] <= p.max))
      throw std::invalid_argument("--effect '" + whole + "': " + key + " is outside " +
                                  format_quantity(p.min, p.dimension) + " to " + format_quantity(p.max, p.dimension));
  }
  return setting;
}

std::string effect_option_text(const EffectSetting& setting) {
  const EffectType* type = find_effect_type(setting.name);
  std::string text = setting.name + ":";
  for (std::size_t i = 0; i < setting.values.size() && type && i < type->parameters.size(); ++i) {
    const EffectParameter& p = type->parameters[i];
    // Appended piecewise: GCC 12 warns falsely (-Wrestrict) on "," + string.
    if (i > 0) text += ',';
    text.append(p.name).append("=").append(format_quantity(setting.values[i], p.dimension));
  }
  return text;
}

HiddenSession hide_effects(const Protocol& protocol, const Preset& preset, std::span<const EffectSetting> hidden,
                           const std::string& session_dir, const HideOptions& options) {
  for (const EffectSetting& setting : hidden) check_setting(setting);
  HiddenSession out;
  out.session = session_dir;
  const fs::path session_path = fs::path(session_dir).lexically_normal();
  const fs::path base = session_path.has_filename() ? session_path : session_path.parent_path();
  out.sealed = options.sealed.empty() ? base.string() + ".sealed.json" : options.sealed;
  fs::path truth = out.sealed;
  if (truth.extension() == ".json") truth.replace_extension();
  out.truth = truth.string() + ".truth";
  // The sealed file and the truth must lie outside the session, or a reader walking it finds them.
  const fs::path session_abs = fs::weakly_canonical(session_path);
  for (const std::string& p : {out.sealed, out.truth}) {
    const fs::path abs = fs::weakly_canonical(p);
    const auto [end, ignored] = std::mismatch(session_abs.begin(), session_abs.end(), abs.begin(), abs.end());
    if (end == session_abs.end()) throw std::invalid_argument("hide: " + p + " lies inside the session " + session_dir);
    if (fs::exists(p)) throw std::invalid_argument("hide: " + p + " exists");
  }

  // The run's physics: the protocol with the hidden effects on from the start.
  Protocol actual = protocol;
  for (const EffectSetting& setting : hidden) {
    std::erase_if(actual.effects, [&](const EffectSetting& s) { return s.name == setting.name; });
    actual.effects.push_back(setting);
  }
  // The run prepared as `vmst run` prepares it, but everything recorded from the protocol as given.
  join::PrepareOptions prepare;
  prepare.threads = options.threads;
  join::PreparedRun prepared = join::prepare_run(actual, preset, prepare);
  SessionMetadata metadata =
      session_metadata(protocol, expand_for(protocol, preset), prepared.plan, prepared.config, kVersion);
  // The cell's figures as the measurement may know them: a model effect changes model 3's caking
  // time without the measurement showing it, so the protocol's is recorded.
  join::DemCellFigures recorded = prepared.cell->figures();
  if (recorded.contact_law == "elastoplastic_cement") {
    const double caking = protocol.sample.material.caking_time;
    recorded.caking_time =
        caking > 0 ? caking / prepared.plan.compression.factor : std::numeric_limits<double>::infinity();
  }
  join::add_cell_parameters(metadata, protocol, recorded, prepared.grid);

  ProtocolRun run(actual, prepared.timeline, prepared.config, *prepared.cell, *prepared.scanner);
  SessionWriter session = SessionWriter::create(session_dir, metadata);
  try {
    run.execute(session);
  } catch (const RunError& error) {
    out.failure = error.what();
  }
  const fs::path truth_in_session = session_path / "truth";
  if (fs::exists(truth_in_session)) fs::rename(truth_in_session, out.truth);
  write_sealed(out, protocol, preset, hidden);
  return out;
}

}  // namespace vmst::instrument
