// Model runs for the discrepancy workflow: one prepared bed per seed (pour, settle, first load),
// restarted for every candidate from the checkpoint the timeline gets after that load, and a
// disk cache of observables keyed by (model, effects, seed).
#include <cinttypes>
#include <ctime>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include "vmst/instrument/diagnose.h"
#include "vmst/instrument/join/ct_scanner.h"
#include "vmst/instrument/join/dem_cell.h"
#include "vmst/instrument/join/initial_packing.h"
#include "vmst/instrument/plan_summary.h"
#include "vmst/instrument/run.h"
#include "vmst/instrument/session.h"
#include "vmst/instrument/version.h"
#include "vmst/xray/acquire.h"
#include "vmst/xray/reconstruct.h"

namespace vmst::instrument::diagnose {
namespace fs = std::filesystem;

namespace {

std::uint64_t fnv1a(std::string_view text) {
  std::uint64_t h = 1469598103934665603ull;
  for (const char c : text) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
  return h;
}

std::string hex(std::uint64_t value) {
  char s[17];
  std::snprintf(s, sizeof s, "%016" PRIx64, value);
  return s;
}

std::string describe(const std::vector<EffectSetting>& effects) {
  std::string text;
  char number[32];
  for (const EffectSetting& e : effects) {
    if (e.is_off()) continue;
    text += e.name + "=";
    for (std::size_t k = 0; k < e.values.size(); ++k) {
      std::snprintf(number, sizeof number, "%s%.17g", k ? "," : "", e.values[k]);
      text += number;
    }
    text += ";";
  }
  return text;
}

void write_cache(const std::string& file, const std::string& key, const analysis::Observables& o) {
  const std::string temporary = file + ".tmp" + std::to_string(getpid());
  {
    std::ofstream out(temporary);
    out << key << '\n';
    char line[256];
    for (std::size_t i = 0; i < o.size(); ++i) {
      std::snprintf(line, sizeof line, "%s %d %.17g %.17g\n", o.keys[i].group.c_str(), o.keys[i].step,
                    o.keys[i].position, o.values[i]);
      out << line;
    }
    if (!out) throw std::runtime_error("diagnose: cannot write the cache file " + temporary);
  }
  fs::rename(temporary, file);
}

// The cached observables, or nullopt when the file is absent or holds another key.
std::optional<analysis::Observables> read_cache(const std::string& file, const std::string& key) {
  std::ifstream in(file);
  std::string first;
  if (!in || !std::getline(in, first) || first != key) return std::nullopt;
  analysis::Observables o;
  std::string group;
  int step = 0;
  double position = 0, value = 0;
  while (in >> group >> step >> position >> value) o.add(group, step, position, value);
  return o;
}

// Effects by what a run must redo to show them (see run_into).
struct Split {
  std::vector<EffectSetting> preparation, law, after_load, imaging;
};
Split split(const std::vector<EffectSetting>& effects, bool model_effects_from_pour) {
  Split out;
  for (const EffectSetting& e : effects) {
    if (e.is_off()) continue;
    const EffectType* type = find_effect_type(e.name);
    if (type == nullptr) throw std::invalid_argument("diagnose: no effect named '" + e.name + "'");
    if (type->stage == EffectStage::preparation || (type->stage == EffectStage::model && model_effects_from_pour))
      out.preparation.push_back(e);
    else if (type->stage == EffectStage::model)
      out.law.push_back(e);
    else if (type->stage == EffectStage::imaging)
      out.imaging.push_back(e);
    else
      out.after_load.push_back(e);
  }
  return out;
}

std::vector<EffectSetting> without_imaging(const Split& s) {
  std::vector<EffectSetting> out = s.preparation;
  out.insert(out.end(), s.law.begin(), s.law.end());
  out.insert(out.end(), s.after_load.begin(), s.after_load.end());
  return out;
}

// The run's scanner, and a note of the cell at every scan (capillary and pistons, where they
// are): what a scan sees besides the particles (which the session's truth keeps), so that the
// same states can be scanned again.
class CellRecorder final : public Scanner {
 public:
  CellRecorder(join::CtScanner& inner, std::vector<xray::Scene>& cells) : inner_(inner), cells_(cells) {}
  Volume scan(const analysis::ParticleTable& particles, const ScanSettings& settings, std::int64_t projections,
              const ImagingErrors& errors) override {
    cells_.push_back(inner_.scene(analysis::ParticleTable{}));
    return inner_.scan(particles, settings, projections, errors);
  }
  std::optional<ProjectionStack> radiographs() const override { return inner_.radiographs(); }

 private:
  join::CtScanner& inner_;
  std::vector<xray::Scene>& cells_;
};

// One line a tube or piston: "tube STEP ..." or "piston STEP ...", every number to round trip.
void write_cells(const std::string& file, const std::vector<std::int64_t>& steps, const std::vector<xray::Scene>& cells) {
  std::ofstream out(file);
  char line[512];
  for (std::size_t k = 0; k < steps.size(); ++k) {
    for (const xray::Tube& t : cells[k].tubes) {
      std::snprintf(line, sizeof line, "tube %" PRId64 " %.17g %.17g %.17g %.17g %.17g %.17g %d\n", steps[k], t.x, t.y,
                    t.inner_radius, t.outer_radius, t.z_min, t.z_max, t.material);
      out << line;
    }
    for (const xray::Piston& q : cells[k].pistons) {
      std::snprintf(line, sizeof line,
                    "piston %" PRId64 " %.17g %.17g %.17g %.17g %.17g %d %d %.17g %.17g %.17g %.17g %.17g %.17g %d\n",
                    steps[k], q.x, q.y, q.radius, q.z_min, q.z_max, q.faces_up ? 1 : 0, q.vane_count, q.vane_height,
                    q.vane_thickness, q.vane_inner_radius, q.vane_tip_radius, q.vane_point_length, q.angle, q.material);
      out << line;
    }
  }
  if (!out) throw std::runtime_error("diagnose: cannot write " + file);
}

}  // namespace

// A model run kept on disk with the cell at each scan: its DEM states scanned again
// with an imaging candidate's errors, with no new DEM run (exact common random numbers).
struct Simulator::Source {
  std::string session;
  std::vector<std::int64_t> steps;                     // its scans after the restart
  std::vector<xray::Scene> cells;                      // capillary and pistons at each of them
};

// A seed's poured and loaded bed: the cell (kept in memory, restored for every run) and a
// session holding the steps up to the checkpoint after the first load.
struct Simulator::Prepared {
  Protocol protocol;
  Timeline timeline;  // with [checkpoint, effects] after the first set_load
  std::size_t checkpoint = 0;  // index of that checkpoint
  PlanSummary plan;
  RunConfig config;
  std::unique_ptr<join::DemCell> cell;
  join::TomogramGrid grid;
  std::unique_ptr<join::CtScanner> scanner;
  SessionMetadata metadata;
  std::string session;
};

Simulator::Simulator(const Protocol& model, const Preset& preset, const analysis::ObservableParams& observables,
                     SimulatorParams params)
    : model_(model), preset_(preset), observable_params_(observables), params_(std::move(params)) {
  char grid[384];
  std::snprintf(grid, sizeof grid, "|%s|%.17g %.17g %.17g %.17g %d %d %d %d %d %.17g %d %.17g %.17g %.17g %.17g",
                std::string(preset.name).c_str(), observables.cell_radius, observables.particle_diameter,
                observables.z_low, observables.z_high, observables.angle_bins, observables.band_bins,
                observables.density_r, observables.density_z, observables.grey_bins, observables.grey_extent,
                observables.wall_bins, observables.wall_from, observables.wall_to, observables.noise_from,
                observables.noise_to);
  // kObservables: bumped whenever compute_observables changes what it returns, so that a cache
  // of an earlier definition is never read as this one.
  constexpr std::string_view kObservables = "observables-10";  // 10: the rotation axis turns the capillary and upper piston (a DEM effect)
  model_fingerprint_ = hex(fnv1a(model.text + grid + kVersion + std::string(kObservables)));
  fs::create_directories(fs::path(params_.work_directory) / "cache");
}

Simulator::~Simulator() = default;

std::string Simulator::cache_key(const std::vector<EffectSetting>& effects, std::uint64_t seed) const {
  return "model=" + model_fingerprint_ + " seed=" + std::to_string(seed) + " effects=" + describe(effects) +
         (params_.model_effects_from_pour ? " model-effects-poured" : "") +
         (params_.initial_packing.empty() ? "" : " packing=" + params_.initial_packing);
}

Simulator::Prepared& Simulator::prepared(const std::vector<EffectSetting>& preparation, const std::vector<EffectSetting>& law,
                                         std::uint64_t seed) {
  if (law.empty()) return prepared(preparation, seed);
  const std::string key = std::to_string(seed) + "|" + describe(preparation) + "|law:" + describe(law);
  if (auto it = prepared_.find(key); it != prepared_.end()) return *it->second;
  // The bed of the seed as the base model poured and loaded it, in a cell of the candidate's
  // contact law (made without pouring: the checkpoint restores the state, the law stays).
  const Prepared& bed = prepared(preparation, seed);
  auto p = std::make_unique<Prepared>();
  p->protocol = bed.protocol;
  for (const EffectSetting& e : law) p->protocol.effects.push_back(e);
  p->timeline = bed.timeline;
  p->checkpoint = bed.checkpoint;
  p->plan = bed.plan;
  join::DemCellParams cell_params;
  cell_params.threads = params_.threads;
  cell_params.time_compression = p->plan.compression.factor;
  cell_params.pour = false;
  p->cell = std::make_unique<join::DemCell>(p->protocol, p->plan.scaled, cell_params);
  p->config = bed.config;
  p->grid = bed.grid;
  p->scanner = std::make_unique<join::CtScanner>(*p->cell, p->grid, 50e-6 * p->plan.scaled.cell_scale, seed);
  p->metadata = bed.metadata;
  p->session = bed.session;
  return *prepared_.emplace(key, std::move(p)).first->second;
}

Simulator::Prepared& Simulator::prepared(const std::vector<EffectSetting>& preparation, std::uint64_t seed) {
  const std::string key = std::to_string(seed) + "|" + describe(preparation);
  if (auto it = prepared_.find(key); it != prepared_.end()) return *it->second;
  if (!params_.initial_packing.empty() && !preparation.empty())
    throw std::invalid_argument("diagnose: " + describe(preparation) + " acts on a pour; the model starts from a measured packing");
  auto p = std::make_unique<Prepared>();
  p->protocol = model_;
  p->protocol.seed = seed;
  for (const EffectSetting& e : preparation) p->protocol.effects.push_back(e);
  p->timeline = expand_for(p->protocol, preset_);
  std::size_t first_load = 0;
  while (first_load < p->timeline.actions.size() &&
         !std::holds_alternative<SetLoad>(p->timeline.actions[first_load].action))
    ++first_load;
  if (first_load == p->timeline.actions.size())
    throw std::invalid_argument("diagnose: the model protocol has no set_load to prepare the bed with");
  PlannedAction checkpoint = p->timeline.actions[first_load];
  checkpoint.action = Checkpoint{};
  checkpoint.duration = 0;
  PlannedAction effects = checkpoint;
  effects.action = ChangeEffects{};
  const auto at = p->timeline.actions.begin() + static_cast<std::ptrdiff_t>(first_load + 1);
  p->timeline.actions.insert(at, {checkpoint, effects});
  p->checkpoint = first_load + 1;
  p->plan = summarize(p->protocol, p->timeline, preset_, time_compression_for(preset_));

  // A bed another process (or an earlier diagnosis) prepared is on disk: its cell is made
  // without pouring (one fill step) and restored from the checkpoint by every run anyway.
  // Named by the model and the build only: a bed does not depend on how it is observed.
  const std::string bed = hex(fnv1a(model_.text + std::string(preset_.name) + kVersion + "|" + params_.initial_packing));
  p->session = (fs::path(params_.work_directory) / "prepared" / (hex(fnv1a(key)) + "_" + bed)).string();
  const bool on_disk = fs::exists(fs::path(p->session) / "complete");
  join::DemCellParams cell_params;
  cell_params.threads = params_.threads;
  cell_params.time_compression = p->plan.compression.factor;
  cell_params.pour = !on_disk;
  const std::clock_t cpu_start = std::clock();
  if (!params_.initial_packing.empty() && !packing_) {
    const join::InitialPacking k = join::place_packing(join::first_tomogram_particles(params_.initial_packing),
                                                       join::cell_geometry(p->protocol, p->plan.scaled));
    if (k.taken() == 0) throw std::runtime_error("diagnose: no particle of " + params_.initial_packing + "'s first tomogram is in the cell");
    if (params_.verbose)
      std::fprintf(stderr, "diagnose: initial packing from %s: %zu particles found, %zu taken\n",
                   params_.initial_packing.c_str(), k.found, k.taken());
    packing_ = k.particles;
  }
  p->cell = packing_ ? std::make_unique<join::DemCell>(p->protocol, p->plan.scaled, cell_params, *packing_)
                     : std::make_unique<join::DemCell>(p->protocol, p->plan.scaled, cell_params);
  p->config = run_config(p->plan);
  p->config.controller.cycle = kDemStepsPerCycle * p->cell->time_step();
  // The grid as the session's parameters hold it (9 digits), in both cases: a bed prepared here
  // and one read from disk then scan alike, bit for bit.
  const auto use_grid_of = [&](const SessionMetadata& m) {
    p->grid.nx = static_cast<std::int64_t>(m.required_parameter("tomogram.nx", p->session));
    p->grid.nz = static_cast<std::int64_t>(m.required_parameter("tomogram.nz", p->session));
    p->grid.voxel_size = m.required_parameter("tomogram.voxel_size", p->session);
    p->grid.centre_z = m.required_parameter("tomogram.centre_z", p->session);
    p->scanner = std::make_unique<join::CtScanner>(*p->cell, p->grid, 50e-6 * p->plan.scaled.cell_scale, seed);
  };
  if (on_disk) {
    p->metadata = read_session_info(p->session).metadata;
    use_grid_of(p->metadata);
    return *prepared_.emplace(key, std::move(p)).first->second;
  }
  p->grid = join::tomogram_grid(p->plan.scaled, *p->cell);

  // What the session records is the model alone (its protocol, the run's parameters): the
  // effects switched on later are not written anywhere a measurement's reader would see them.
  p->metadata = session_metadata(model_, p->timeline, p->plan, p->config, kVersion);
  p->metadata.seed = seed;
  add_parameter(p->metadata, "dem.particles", static_cast<double>(p->cell->figures().particles), "");
  add_parameter(p->metadata, "tomogram.nx", static_cast<double>(p->grid.nx), "");
  add_parameter(p->metadata, "tomogram.nz", static_cast<double>(p->grid.nz), "");
  add_parameter(p->metadata, "tomogram.voxel_size", p->grid.voxel_size, "m");
  add_parameter(p->metadata, "tomogram.centre_z", p->grid.centre_z, "m");
  add_parameter(p->metadata, "tomogram.particle_diameter", model_.sample.size.median(), "m");
  use_grid_of(p->metadata);

  // Written under a name of this process and renamed into place: processes sharing the work
  // directory (the tests) never see half a preparation.
  const std::string scratch = p->session + ".tmp" + std::to_string(getpid());
  fs::remove_all(scratch);
  fs::create_directories(fs::path(p->session).parent_path());
  {
    ProtocolRun run(p->protocol, p->timeline, p->config, *p->cell, *p->scanner);
    SessionWriter session = SessionWriter::create(scratch, p->metadata);
    for (std::size_t i = 0; i <= p->checkpoint; ++i) {
      const std::string failure = run.execute_action(p->timeline.actions[i], session);
      if (!failure.empty()) throw RunError("diagnose: preparing seed " + std::to_string(seed) + ": " + failure);
    }
  }
  std::ofstream(fs::path(scratch) / "complete") << "prepared\n";
  std::error_code taken;
  fs::rename(scratch, p->session, taken);  // fails when another process was first: theirs is the same bed
  if (taken) fs::remove_all(scratch);
  ++preparations_;
  if (params_.verbose)
    std::fprintf(stderr, "diagnose: prepared the bed of seed %" PRIu64 " (%.1f s CPU)\n", seed,
                 double(std::clock() - cpu_start) / CLOCKS_PER_SEC);
  return *prepared_.emplace(key, std::move(p)).first->second;
}

void Simulator::run_into(const std::vector<EffectSetting>& effects, std::uint64_t seed, const std::string& directory,
                         std::vector<xray::Scene>* cells) {
  // Preparation effects act on the pour and the bed's weight: the bed is prepared with them (the
  // same seed, so the same pour column as the base's). A model effect's contact law acts from
  // the pour too, but a pour with another law parts from the base's within a few collisions: its
  // probe then measures another bed (density, axis harmonic and grey profile move as much as
  // between seeds) more than the law. So a model candidate runs on the base's loaded bed in a
  // cell of its law (what the pour did with it is left to the bed-to-bed spread); with
  // model_effects_from_pour, as a hidden effect really acts, the bed is poured with it.
  // Instrument and imaging effects start after the load, before the first scan: the base's
  // bed, restarted.
  const Split parts = split(effects, params_.model_effects_from_pour);
  std::vector<EffectSetting> after_load = parts.after_load;
  after_load.insert(after_load.end(), parts.imaging.begin(), parts.imaging.end());
  Prepared& p = prepared(parts.preparation, parts.law, seed);
  const std::clock_t cpu_start = std::clock();
  Timeline timeline = p.timeline;
  timeline.actions[p.checkpoint + 1].action = ChangeEffects{after_load};
  fs::remove_all(directory);
  fs::create_directories(fs::path(directory).parent_path());
  fs::copy(p.session, directory, fs::copy_options::recursive);
  std::optional<CellRecorder> recorder;
  if (cells != nullptr) recorder.emplace(*p.scanner, *cells);
  Scanner& scanner = recorder ? static_cast<Scanner&>(*recorder) : *p.scanner;
  ProtocolRun run(p.protocol, timeline, p.config, *p.cell, scanner);
  const std::int64_t keep = run.restore_from(directory);
  SessionWriter session = SessionWriter::resume(directory, keep);
  run.execute(session);
  ++runs_;
  if (params_.verbose)
    std::fprintf(stderr, "diagnose: run %d (seed %" PRIu64 ", %s): %.1f s CPU\n", runs_, seed,
                 describe(effects).empty() ? "base" : describe(effects).c_str(),
                 double(std::clock() - cpu_start) / CLOCKS_PER_SEC);
}

Simulator::Source& Simulator::source(const std::vector<EffectSetting>& effects, std::uint64_t seed) {
  const std::string key = cache_key(effects, seed);
  if (auto it = sources_.find(key); it != sources_.end()) return *it->second;
  auto s = std::make_unique<Source>();
  const fs::path directory = fs::path(params_.work_directory) / "sources" / hex(fnv1a(key));
  s->session = (directory / "session").string();
  if (!fs::exists(directory / "complete")) {
    // Made under a name of this process and renamed into place, as a prepared bed is.
    const fs::path scratch = directory.string() + ".tmp" + std::to_string(getpid());
    fs::remove_all(scratch);
    std::vector<xray::Scene> cells;
    run_into(effects, seed, (scratch / "session").string(), &cells);
    // The scans after the restart, in order: those the recorder saw.
    const Prepared& p = prepared(split(effects, params_.model_effects_from_pour).preparation,
                                 split(effects, params_.model_effects_from_pour).law, seed);
    std::vector<std::int64_t> steps;
    for (const StepSummary& step : read_session_info((scratch / "session").string()).steps)
      if (!step.tomogram_dims.empty() && step.index > static_cast<std::int64_t>(p.checkpoint)) steps.push_back(step.index);
    if (steps.size() != cells.size())
      throw std::runtime_error("diagnose: a run's scans and the scanner's record disagree");
    write_cells((scratch / "cells.txt").string(), steps, cells);
    std::ofstream(scratch / "complete") << "source\n";
    std::error_code taken;
    fs::rename(scratch, directory, taken);  // fails when another process was first: theirs is the same run
    if (taken) fs::remove_all(scratch);
  }
  std::ifstream in(directory / "cells.txt");
  std::string kind;
  std::int64_t step = 0;
  while (in >> kind >> step) {
    if (s->steps.empty() || s->steps.back() != step) s->steps.push_back(step), s->cells.emplace_back();
    xray::Scene& cell = s->cells.back();
    if (kind == "tube") {
      xray::Tube t;
      in >> t.x >> t.y >> t.inner_radius >> t.outer_radius >> t.z_min >> t.z_max >> t.material;
      cell.tubes.push_back(t);
    } else {
      xray::Piston q;
      int faces_up = 0;
      in >> q.x >> q.y >> q.radius >> q.z_min >> q.z_max >> faces_up >> q.vane_count >> q.vane_height >>
          q.vane_thickness >> q.vane_inner_radius >> q.vane_tip_radius >> q.vane_point_length >> q.angle >> q.material;
      q.faces_up = faces_up != 0;
      cell.pistons.push_back(q);
    }
  }
  if (in.bad() || (!in.eof() && in.fail())) throw std::runtime_error("diagnose: cannot read " + (directory / "cells.txt").string());
  return *sources_.emplace(key, std::move(s)).first->second;
}

analysis::Observables Simulator::rescanned(const std::vector<EffectSetting>& effects, std::uint64_t seed) {
  // The DEM states of the run without the imaging effects, scanned as scan() does (the scanner's
  // recipe, with the errors the reconstruction does not know), in memory: the same tomograms as
  // the streamed scan to float round-off.
  const Split parts = split(effects, params_.model_effects_from_pour);
  const Source& s = source(without_imaging(parts), seed);
  Prepared& p = prepared(parts.preparation, parts.law, seed);
  const ImagingErrors errors = EffectSet(parts.imaging).imaging_errors();
  const std::clock_t cpu_start = std::clock();
  std::map<std::int64_t, Volume> tomograms;
  for (std::size_t k = 0; k < s.steps.size(); ++k) {
    const std::int64_t step = s.steps[k];
    const ScanSettings& settings = std::get<Scan>(p.timeline.actions[static_cast<std::size_t>(step)].action).settings;
    const std::int64_t projections = p.config.projections > 0 ? p.config.projections : settings.projections;
    join::ScanRecipe recipe = p.scanner->recipe(read_truth(s.session, step).particles, settings, projections, errors);
    recipe.scene.tubes = s.cells[k].tubes;
    recipe.scene.pistons = s.cells[k].pistons;
    Volume& volume = tomograms[step];
    volume.dims = {static_cast<std::uint64_t>(p.grid.nz), static_cast<std::uint64_t>(p.grid.nx),
                   static_cast<std::uint64_t>(p.grid.nx)};
    volume.voxel_size = p.grid.voxel_size;
    volume.data = xray::reconstruct_volume(recipe.geometry, recipe.reconstruction,
                                           xray::corrected_line_integrals(xray::acquire(recipe.scene, recipe.acquisition)));
  }
  ++rescans_;
  if (params_.verbose)
    std::fprintf(stderr, "diagnose: rescan %d (seed %" PRIu64 ", %s): %.1f s CPU\n", rescans_, seed,
                 describe(effects).c_str(), double(std::clock() - cpu_start) / CLOCKS_PER_SEC);
  return session_observables(s.session, observable_params_, tomograms);
}

analysis::Observables Simulator::observables(const std::vector<EffectSetting>& effects, std::uint64_t seed) {
  const std::string key = cache_key(effects, seed);
  const std::string file = (fs::path(params_.work_directory) / "cache" / (hex(fnv1a(key)) + ".obs")).string();
  if (auto cached = read_cache(file, key)) {
    ++cache_hits_;
    return *cached;
  }
  // An imaging effect scans the DEM states of the run without it again; the base's run is kept
  // for that; any other run keeps only its observables.
  const Split parts = split(effects, params_.model_effects_from_pour);
  const std::clock_t cpu_start = std::clock();
  analysis::Observables o;
  if (!parts.imaging.empty()) {
    o = rescanned(effects, seed);
  } else if (describe(effects).empty()) {
    o = session_observables(source(effects, seed).session, observable_params_);
  } else {
    const std::string directory =
        (fs::path(params_.work_directory) / "runs" / (hex(fnv1a(key)) + "_" + std::to_string(getpid()))).string();
    run_into(effects, seed, directory);
    o = session_observables(directory, observable_params_);
    fs::remove_all(directory);
  }
  if (params_.verbose)
    std::fprintf(stderr, "diagnose: observables %.1f s CPU\n", double(std::clock() - cpu_start) / CLOCKS_PER_SEC);
  write_cache(file, key, o);
  return o;
}

void Simulator::write_session(const std::vector<EffectSetting>& effects, std::uint64_t seed,
                              const std::string& directory) {
  run_into(effects, seed, directory);
}

}  // namespace vmst::instrument::diagnose
