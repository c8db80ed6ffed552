// `vmst run PROTOCOL [-o SESSION] [--preset ...] [--resume] [--json]`: prepares the DEM cell,
// runs the protocol through the controller with a virtual CT scan at every scan step, writes
// the session directory and prints a summary table.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <numbers>

#include "json.h"
#include "protocol_input.h"
#include "subcommands.h"
#include "vmst/core/progress.h"
#include "vmst/instrument/join/prepared_run.h"

namespace vmst::cli {
namespace {

using namespace vmst::instrument;
constexpr double kDeg = std::numbers::pi / 180;

// The cell with a progress line over the simulated time the plan integrates.
class ProgressCell final : public Cell {
 public:
  ProgressCell(Cell& cell, double total_time, double time_step)
      : cell_(cell), time_step_(time_step), progress_("DEM", std::max<std::int64_t>(1, std::llround(total_time / time_step))) {}
  double normal_force() const override { return cell_.normal_force(); }
  double torque() const override { return cell_.torque(); }
  double piston_gap() const override { return cell_.piston_gap(); }
  double upper_angle() const override { return cell_.upper_angle(); }
  double lower_angle() const override { return cell_.lower_angle(); }
  void set_piston_velocity(double v) override { cell_.set_piston_velocity(v); }
  void set_angular_velocities(double upper, double lower, const RotationAxis& axis) override {
    cell_.set_angular_velocities(upper, lower, axis);
  }
  void advance(double dt) override {
    cell_.advance(dt);
    progress_.advance(std::llround(dt / time_step_));
    simulated_ += dt;
    // A plain log line now and then as well: the progress line is silent off a terminal.
    const auto now = std::chrono::steady_clock::now();
    if (now - last_log_ > std::chrono::seconds(30)) {
      last_log_ = now;
      std::fprintf(stderr, "vmst run: simulated %.4g s, gap %.4g mm, force %.3g N, angle %.3f deg\n", simulated_,
                   cell_.piston_gap() * 1e3, cell_.normal_force(), cell_.upper_angle() / kDeg);
    }
  }
  void rest(double dt) override { cell_.rest(dt); }
  analysis::ParticleTable particles() const override { return cell_.particles(); }
  std::vector<std::uint8_t> save() const override { return cell_.save(); }
  void restore(std::span<const std::uint8_t> bytes) override { cell_.restore(bytes); }

 private:
  Cell& cell_;
  double time_step_;
  Progress progress_;
  double simulated_ = 0;
  std::chrono::steady_clock::time_point last_log_ = std::chrono::steady_clock::now();
};

}  // namespace

int run_run(std::span<const std::string> args) {
  Options options("run", "Runs a protocol on the virtual instrument and writes a session directory.", args);
  const auto output = options.value("output", "session directory (-o); default: out/<protocol name>");
  const std::string preset_name = options.value_or("preset", "quick", "quick, standard or full");
  const bool allow_full = options.flag("allow-full", "permit the full preset (the chapter's whole cell)");
  const bool resume = options.flag("resume", "continue the session from its last checkpoint");
  const bool as_json = options.flag("json", "print the summary as JSON");
  const long threads = options.integer_or("threads", 0, "DEM threads (0: automatic)");
  const auto initial_packing =
      options.value("initial-packing", "SESSION: start the DEM from the particles of its first tomogram (no pour)");
  const auto files = options.positionals("PROTOCOL", 1, 1);
  if (!options.finish()) return 0;
  const Preset& preset = choose_preset(preset_name, allow_full);
  auto protocol = read_protocol(files[0]);
  if (!protocol) return kExitUsage;
  const std::string session_dir = output ? *output : "out/" + protocol->name;
  if (resume && !std::filesystem::exists(std::filesystem::path(session_dir) / "session.h5"))
    throw UsageError("run: --resume needs an existing session at '" + session_dir + "'");
  if (resume && initial_packing)
    throw UsageError("run: --resume continues from the session's checkpoint; --initial-packing starts a new run");
  if (!resume && std::filesystem::exists(session_dir) && !std::filesystem::is_empty(session_dir))
    throw UsageError("run: '" + session_dir + "' exists and is not empty (use --resume or another -o)");

  const auto wall_start = std::chrono::steady_clock::now();
  if (resume) {
    // A resume continues the same experiment: the protocol and preset the session was started with.
    const SessionMetadata started = read_session_info(session_dir).metadata;
    if (started.protocol_text != protocol->text)
      throw UsageError("run --resume: " + files[0] + " is not the protocol " + session_dir + " was started with (" +
                       started.protocol_file + ")");
    if (started.preset != preset.name)
      throw UsageError("run --resume: " + session_dir + " was started with --preset " + started.preset);
  }
  join::PrepareOptions prepare;
  prepare.threads = static_cast<int>(threads);
  prepare.initial_packing = initial_packing;
  join::PreparedRun prepared = join::prepare_run(*protocol, preset, prepare);
  const PlanSummary& plan = prepared.plan;
  join::DemCell& cell = *prepared.cell;
  const join::DemCellFigures& fig = cell.figures();
  std::fprintf(stderr, "vmst run: %zu beads settled in %lld DEM steps (dt %.3g s) after %.1f s\n", fig.particles,
               static_cast<long long>(fig.fill_steps), fig.time_step,
               std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count());
  const join::TomogramGrid& grid = prepared.grid;
  const RunConfig& config = prepared.config;

  ProgressCell shown(cell, plan.simulated_time, cell.time_step());
  ProtocolRun run(*protocol, prepared.timeline, config, shown, *prepared.scanner);
  SessionWriter session = [&] {
    if (!resume) return SessionWriter::create(session_dir, prepared.metadata);
    const std::int64_t keep = run.restore_from(session_dir);
    return SessionWriter::resume(session_dir, keep);
  }();
  std::string failure;
  try {
    run.execute(session);
  } catch (const RunError& error) {
    failure = error.what();
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  const SessionInfo info = read_session_info(session_dir);

  if (as_json) {
    JsonWriter json;
    json.begin_object().field("session", session_dir).field("preset", plan.preset.name);
    json.field("particles", static_cast<std::int64_t>(fig.particles)).field("e_el_Pa", fig.e_el);
    json.field("stiffness_ratio", fig.stiffness_ratio).field("time_step_s", fig.time_step);
    json.field("time_compression", plan.compression.factor)
        .field("inertial_number", plan.compression.inertial_number);
    json.field("wall_time_s", wall).field("steps", static_cast<std::int64_t>(info.steps.size()));
    std::int64_t tomograms = 0;
    json.key("step_list").begin_array();
    for (const StepSummary& s : info.steps) {
      tomograms += !s.tomogram_dims.empty();
      json.begin_object().field("index", s.index).field("action", s.action);
      json.field("instrument_end_s", s.instrument_end).field("simulated_time_s", s.simulated_time);
      json.field("angle_deg", s.angle / kDeg).field("stress_setpoint_Pa", s.stress_setpoint);
      json.field("tomogram", !s.tomogram_dims.empty()).end_object();
    }
    json.end_array().field("tomograms", tomograms);
    if (const auto& k = prepared.packing) {
      json.key("initial_packing").begin_object().field("session", *initial_packing);
      json.field("found", static_cast<std::int64_t>(k->found)).field("taken", static_cast<std::int64_t>(k->taken()));
      json.field("dropped_outside", static_cast<std::int64_t>(k->dropped_outside));
      json.field("dropped_duplicate", static_cast<std::int64_t>(k->dropped_duplicate)).end_object();
    }
    json.field("failure", failure).end_object();
    std::printf("%s\n", json.str().c_str());
  } else {
    std::printf("session    %s (%s preset)\n", session_dir.c_str(), std::string(plan.preset.name).c_str());
    std::printf("cell       %zu beads, %.3f mm wide, bed %.3f mm high after %s (%lld DEM steps)\n",
                fig.particles, plan.scaled.cell_diameter * 1e3, fig.fill_height * 1e3,
                prepared.packing ? "relaxing" : "sieving", static_cast<long long>(fig.fill_steps));
    if (const auto& k = prepared.packing)
      std::printf("packing    from %s: %zu found, %zu taken, %zu dropped (%zu outside the cell, %zu found twice)\n",
                  initial_packing->c_str(), k->found, k->taken(), k->dropped(), k->dropped_outside,
                  k->dropped_duplicate);
    std::printf("contacts   E_el %.3g Pa (k_n/(P x50) = %.3g, overlap ~%.1e x50), dt %.3g s\n", fig.e_el,
                fig.stiffness_ratio, prepared.cell_params.overlap_fraction, fig.time_step);
    std::printf("clock      compression %.4g, inertial number %.2g (bound %.0e), settle x%.2f\n",
                plan.compression.factor, plan.compression.inertial_number, preset.levers.max_inertial_number,
                preset.levers.settle_fraction);
    std::printf("tomograms  %lld x %lld x %lld voxels of %.3g um, %lld projections\n\n",
                static_cast<long long>(grid.nx), static_cast<long long>(grid.nx), static_cast<long long>(grid.nz),
                grid.voxel_size * 1e6, static_cast<long long>(config.projections));
    std::printf("%5s  %-10s %12s %12s %10s %9s %10s\n", "#", "action", "instr. end/s", "sim. time/s", "angle/deg",
                "load/kPa", "tomogram");
    for (const StepSummary& s : info.steps)
      std::printf("%5lld  %-10s %12.1f %12.4g %10.3f %9.3f %10s\n", static_cast<long long>(s.index),
                  s.action.c_str(), s.instrument_end, s.simulated_time, s.angle / kDeg, s.stress_setpoint / 1e3,
                  s.tomogram_dims.empty() ? "-" : "yes");
    std::printf("\nwall time  %.1f s\n", wall);
  }
  if (!failure.empty()) {
    std::fprintf(stderr, "vmst run: %s\n", failure.c_str());
    return kExitFailure;
  }
  return 0;
}

}  // namespace vmst::cli
