// `vmst plan PROTOCOL`: the expanded steps and what the run will cost, without running.
#include <cstdio>
#include <numbers>

#include "json.h"
#include "protocol_input.h"
#include "subcommands.h"
#include "vmst/instrument/plan_summary.h"

namespace vmst::cli {
namespace {

using namespace vmst::instrument;
constexpr double kDeg = std::numbers::pi / 180;

std::string duration(double seconds) {
  char buffer[32];
  if (seconds < 120)
    std::snprintf(buffer, sizeof buffer, "%.1f s", seconds);
  else if (seconds < 7200)
    std::snprintf(buffer, sizeof buffer, "%.1f min", seconds / 60);
  else
    std::snprintf(buffer, sizeof buffer, "%.2f h", seconds / 3600);
  return buffer;
}

std::string bytes(double count) {
  char buffer[32];
  const char* units[] = {"B", "kB", "MB", "GB", "TB"};
  int unit = 0;
  while (count >= 1000 && unit < 4) count /= 1000, ++unit;
  std::snprintf(buffer, sizeof buffer, "%.1f %s", count, units[unit]);
  return buffer;
}

void print_text(const Protocol& protocol, const Timeline& timeline, const PlanSummary& s) {
  const ScaledExperiment& c = s.scaled;
  std::printf("protocol   %s (%s): %d scans, final angle %.2f deg, instrument time %s\n",
              protocol.file.c_str(), protocol.name.c_str(), timeline.scan_count, timeline.final_angle / kDeg,
              duration(timeline.total_time).c_str());
  std::printf("sample     %s, x50 %s, seed %llu\n", material_name(protocol.sample.material.kind),
              format_quantity(protocol.sample.size.median(), Dimension::length).c_str(),
              static_cast<unsigned long long>(protocol.seed));
  std::printf(
      "preset     %s: cell %.3f mm x %.3f mm (scale %.3f), ~%.0f particles, %lld x %lld x %lld voxels of "
      "%s\n",
      std::string(s.preset.name).c_str(), c.cell_diameter * 1e3, c.fill_height * 1e3, c.cell_scale,
      c.particles, static_cast<long long>(c.voxels_x), static_cast<long long>(c.voxels_x),
      static_cast<long long>(c.voxels_z), format_quantity(c.voxel_size, Dimension::length).c_str());
  std::printf("DEM (est.) k_n %.4g N/m (k_n/(P x50) = %.3g), collision time %.3g s, time step %.3g s\n",
              s.dem.stiffness, s.dem.stiffness_ratio, s.dem.collision_time, s.dem.time_step);
  std::printf(
      "clock      compression %.4g: inertial number %.3g at %.4g 1/s simulated; the DEM's t_c is "
      "t_c/%.4g\n\n",
      s.compression.factor, s.compression.inertial_number, s.compression.shear_rate, s.compression.factor);
  std::printf("%5s  %-10s %5s %12s %12s %10s %9s %11s %11s %7s\n", "#", "action", "line", "start", "duration",
              "angle/deg", "load/kPa", "sim time/s", "DEM steps", "proj.");
  for (std::size_t i = 0; i < timeline.actions.size(); ++i) {
    const PlannedAction& a = timeline.actions[i];
    const ActionCost& cost = s.costs[i];
    std::printf("%5zu  %-10s %5d %12s %12s %10.3f %9.3f %11.4g %11.4g %7lld\n", i, action_name(a.action),
                a.line, duration(a.start).c_str(), duration(a.duration).c_str(), a.angle / kDeg,
                a.stress / 1e3, cost.simulated_time, cost.dem_steps,
                static_cast<long long>(cost.projections));
  }
  std::printf(
      "\ntotal      instrument %s, simulated %.4g s, %.4g DEM steps, %lld projections, disk ~%s,\n"
      "           run time ~%s on 2 cores: DEM %s (with the pour), CT %s\n"
      "           (vmst bench figures: %.2g particle-steps/s, %.2g bead-views/s, %.2g back-projection updates/s)\n",
      duration(timeline.total_time).c_str(), s.simulated_time, s.dem_steps,
      static_cast<long long>(s.projections), bytes(s.bytes).c_str(), duration(s.run_time).c_str(),
      duration(s.run_time_dem).c_str(), duration(s.run_time_ct).c_str(), s.throughput.particle_steps_per_second,
      s.throughput.bead_views_per_second, s.throughput.backprojection_updates_per_second);
}

void print_json(const Protocol& protocol, const Timeline& timeline, const PlanSummary& s) {
  JsonWriter json;
  json.begin_object();
  json.field("protocol", protocol.file)
      .field("name", protocol.name)
      .field("seed", static_cast<std::int64_t>(protocol.seed));
  json.field("preset", s.preset.name).field("scans", timeline.scan_count);
  json.field("final_angle_deg", timeline.final_angle / kDeg).field("instrument_time_s", timeline.total_time);
  json.field("particles", s.scaled.particles).field("cell_diameter_m", s.scaled.cell_diameter);
  json.field("fill_height_m", s.scaled.fill_height).field("cell_scale", s.scaled.cell_scale);
  json.key("voxels")
      .begin_array()
      .value(s.scaled.voxels_x)
      .value(s.scaled.voxels_x)
      .value(s.scaled.voxels_z)
      .end_array();
  json.field("voxel_size_m", s.scaled.voxel_size);
  json.key("dem_estimate").begin_object();
  json.field("stiffness_N_per_m", s.dem.stiffness).field("stiffness_ratio", s.dem.stiffness_ratio);
  json.field("collision_time_s", s.dem.collision_time).field("time_step_s", s.dem.time_step).end_object();
  json.field("time_compression", s.compression.factor)
      .field("inertial_number", s.compression.inertial_number);
  json.field("simulated_time_s", s.simulated_time).field("dem_steps", s.dem_steps);
  json.field("projections", s.projections).field("disk_bytes", s.bytes).field("run_time_s", s.run_time);
  json.field("run_time_dem_s", s.run_time_dem).field("run_time_ct_s", s.run_time_ct);
  json.key("steps").begin_array();
  for (std::size_t i = 0; i < timeline.actions.size(); ++i) {
    const PlannedAction& a = timeline.actions[i];
    json.begin_object().field("action", action_name(a.action)).field("line", a.line);
    json.field("start_s", a.start).field("duration_s", a.duration).field("angle_deg", a.angle / kDeg);
    json.field("stress_Pa", a.stress)
        .field("scan", a.scan_index)
        .field("simulated_time_s", s.costs[i].simulated_time);
    json.field("dem_steps", s.costs[i].dem_steps).field("projections", s.costs[i].projections).end_object();
  }
  json.end_array().end_object();
  std::printf("%s\n", json.str().c_str());
}

}  // namespace

int run_plan(std::span<const std::string> args) {
  Options options("plan", "Expands a protocol and estimates what running it costs, without running it.",
                  args);
  const std::string preset_name = options.value_or("preset", "quick", "quick, standard or full");
  const bool allow_full = options.flag("allow-full", "permit the full preset (the chapter's whole cell)");
  const bool as_json = options.flag("json", "print JSON for scripts");
  const auto files = options.positionals("PROTOCOL", 1, 1);
  if (!options.finish()) return 0;
  const Preset& preset = choose_preset(preset_name, allow_full);
  auto protocol = read_protocol(files[0]);
  if (!protocol) return kExitUsage;
  // The timeline and clock the run will use under this preset (settle share, quasi-static bound).
  const Timeline timeline = expand_for(*protocol, preset);
  const PlanSummary summary = summarize(*protocol, timeline, preset, time_compression_for(preset));
  if (as_json)
    print_json(*protocol, timeline, summary);
  else
    print_text(*protocol, timeline, summary);
  return 0;
}

}  // namespace vmst::cli
