// `vmst info SESSION`: what a session holds (the measured side; ground truth is only counted).
#include <cstdio>
#include <numbers>

#include "json.h"
#include "subcommands.h"
#include "vmst/instrument/cli.h"
#include "vmst/instrument/session.h"

namespace vmst::cli {
namespace {

using namespace vmst::instrument;
constexpr double kDeg = std::numbers::pi / 180;

std::string dims_text(const std::vector<std::uint64_t>& dims) {
  if (dims.empty()) return "-";
  std::string text;
  for (auto d : dims) {
    if (!text.empty()) text += 'x';
    text += std::to_string(d);
  }
  return text;
}

void print_text(const SessionInfo& info) {
  const SessionMetadata& m = info.metadata;
  std::printf("session    %s\n", info.directory.c_str());
  std::printf("protocol   %s (%s), preset %s, seed %llu, vmst %s\n", m.protocol_file.c_str(), m.name.c_str(),
              m.preset.c_str(), static_cast<unsigned long long>(m.seed), m.vmst_version.c_str());
  std::printf("clock      time compression %.4g\n", m.time_compression);
  std::printf("steps      %zu completed; last checkpoint %s\n\n", info.steps.size(),
              info.last_checkpoint < 0 ? "none" : std::to_string(info.last_checkpoint).c_str());
  std::printf("%5s  %-10s %12s %12s %12s %10s %9s %14s %7s %8s %5s\n", "#", "action", "start/s", "end/s",
              "sim/s", "angle/deg", "load/kPa", "tomogram", "frames", "samples", "ckpt");
  for (const StepSummary& s : info.steps)
    std::printf("%5lld  %-10s %12.1f %12.1f %12.4g %10.3f %9.3f %14s %7llu %8llu %5s\n",
                static_cast<long long>(s.index), s.action.c_str(), s.instrument_start, s.instrument_end,
                s.simulated_time, s.angle / kDeg, s.stress_setpoint / 1e3, dims_text(s.tomogram_dims).c_str(),
                static_cast<unsigned long long>(s.projection_frames),
                static_cast<unsigned long long>(s.sensor_samples), s.has_checkpoint ? "yes" : "");
}

void print_json(const SessionInfo& info) {
  const SessionMetadata& m = info.metadata;
  JsonWriter json;
  json.begin_object()
      .field("session", info.directory)
      .field("name", m.name)
      .field("protocol", m.protocol_file);
  json.field("preset", m.preset)
      .field("seed", static_cast<std::int64_t>(m.seed))
      .field("vmst_version", m.vmst_version);
  json.field("time_compression", m.time_compression);
  json.field("completed_steps", static_cast<std::int64_t>(info.steps.size()));
  json.field("last_checkpoint", info.last_checkpoint);
  json.key("steps").begin_array();
  for (const StepSummary& s : info.steps) {
    json.begin_object().field("index", s.index).field("action", s.action);
    json.field("instrument_start_s", s.instrument_start).field("instrument_end_s", s.instrument_end);
    json.field("simulated_time_s", s.simulated_time).field("angle_deg", s.angle / kDeg);
    json.field("stress_setpoint_Pa", s.stress_setpoint);
    json.key("tomogram").begin_array();
    for (auto d : s.tomogram_dims) json.value(static_cast<std::int64_t>(d));
    json.end_array();
    json.field("projection_frames", static_cast<std::int64_t>(s.projection_frames));
    json.field("sensor_samples", static_cast<std::int64_t>(s.sensor_samples));
    json.field("has_checkpoint", s.has_checkpoint).end_object();
  }
  json.end_array().end_object();
  std::printf("%s\n", json.str().c_str());
}

}  // namespace

int run_info(std::span<const std::string> args) {
  Options options("info", "Prints what a session holds: its protocol, preset, seed and completed steps.",
                  args);
  const bool as_json = options.flag("json", "print JSON for scripts");
  const auto paths = options.positionals("SESSION", 1, 1);
  if (!options.finish()) return 0;
  const SessionInfo info = read_session_info(paths[0]);  // not a session: status 3 (commands.cpp)
  if (as_json)
    print_json(info);
  else
    print_text(info);
  return 0;
}

}  // namespace vmst::cli
