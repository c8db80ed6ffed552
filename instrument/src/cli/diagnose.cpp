// `vmst diagnose MEASURED_SESSION [--model PROTOCOL] [--seeds N] [--preset P] [-o DIR] [--json]`:
// the discrepancy workflow of issue 9 on a measured session against the model (the session's
// own protocol unless --model names another): detect, localise, rank the library's candidate
// effects, fit the best, decide, and show the misfit before and after. Writes DIR/report.json,
// DIR/observables.csv, DIR/observables.png, DIR/discrepancy_map.png, and with --initial-packing
// DIR/particles.csv (the model's beads against their measured selves); DIR/cache keeps every
// model run's observables.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

#include "json.h"
#include "protocol_input.h"
#include "subcommands.h"
#include "vmst/instrument/diagnose.h"
#include "vmst/instrument/hide.h"
#include "vmst/instrument/session.h"

namespace vmst::cli {
namespace {

using namespace vmst::instrument;

void statistics_value(JsonWriter& json, const analysis::MisfitStatistics& s) {
  json.begin_object().field("chi2_per_dof", s.chi2_per_dof).field("p_value", s.p_value);
  json.field("z_along_position", s.z_along_position).field("group_along_position", s.group_along_position);
  json.field("z_along_steps", s.z_along_steps).field("group_along_steps", s.group_along_steps);
  json.field("dof", s.dof).end_object();
}

std::string report_json(const diagnose::DiagnoseReport& r, const std::string& session, double wall,
                        const diagnose::ParticleComparison* particles) {
  JsonWriter json;
  json.begin_object().field("session", session);
  json.key("decision").begin_object();
  json.field("verdict", std::string(analysis::to_string(r.decision.verdict)));
  json.field("effect", r.decision.verdict == analysis::Verdict::consistent ? std::string() : r.decision.effect);
  json.key("ambiguous_with").begin_array();
  for (const std::string& a : r.decision.ambiguous_with) json.value(a);
  json.end_array().end_object();
  const auto statistics = [&](const char* name, const analysis::MisfitStatistics& s) {
    json.key(name);
    statistics_value(json, s);
  };
  json.key("detection").begin_object();
  statistics("before", r.decision.before);
  statistics("after_linear_refit", r.decision.after);
  json.key("thresholds").begin_object().field("chi2_per_dof", r.thresholds.chi2_per_dof);
  json.field("z_structure", r.thresholds.z_structure).end_object();
  json.key("null_sessions").begin_array();
  for (const analysis::MisfitStatistics& s : r.nulls) statistics_value(json, s);
  json.end_array().end_object();
  json.key("localisation").begin_array();
  std::vector<analysis::MisfitCell> cells = r.cells;
  std::sort(cells.begin(), cells.end(), [](const auto& a, const auto& b) { return a.share > b.share; });
  for (std::size_t i = 0; i < std::min<std::size_t>(5, cells.size()); ++i)
    json.begin_object().field("group", cells[i].group).field("step", cells[i].step).field("region", cells[i].region)
        .field("share", cells[i].share).end_object();
  json.end_array();
  json.key("ranking").begin_array();
  for (const analysis::CandidateScore& s : r.ranking.scores)
    json.begin_object().field("effect", s.name).field("score", s.score).field("p_value", s.p_value)
        .field("alpha_hat", s.alpha_hat).field("alpha_sigma", s.alpha_sigma).field("explained", s.explained)
        .field("delta_aic", s.delta_aic).end_object();
  json.end_array();
  json.key("ambiguous_pairs").begin_array();
  for (const auto& [a, b] : r.ranking.ambiguous) json.begin_array().value(a).value(b).end_array();
  json.end_array();
  json.key("fits").begin_array();
  for (const diagnose::FittedEffect& f : r.fits) {
    json.begin_object().field("effect", f.name).field("parameter", f.parameter).field("value", f.value);
    json.field("sigma", f.sigma).key("interval").begin_array().value(f.interval_low).value(f.interval_high).end_array();
    json.field("null_inflation", f.null_inflation);
    json.field("chi2", f.chi2).field("aic", f.aic).field("bic", f.bic).field("evaluations", f.evaluations);
    json.field("converged", f.converged);
    json.key("after");
    statistics_value(json, f.after);
    json.end_object();
  }
  json.end_array();
  json.key("refit");
  if (r.refit) {
    json.begin_object().key("parameters").begin_array();
    for (const diagnose::FittedEffect& f : r.refit->parameters) {
      json.begin_object().field("effect", f.name).field("parameter", f.parameter).field("value", f.value);
      json.field("sigma", f.sigma).key("interval").begin_array().value(f.interval_low).value(f.interval_high).end_array();
      json.field("null_inflation", f.null_inflation).end_object();
    }
    json.end_array().field("chi2", r.refit->chi2).field("aic", r.refit->aic).field("bic", r.refit->bic);
    json.field("evaluations", r.refit->evaluations).field("converged", r.refit->converged);
    json.field("held_out_after", r.refit->held_out_after).key("after");
    statistics_value(json, r.refit->after);
    json.end_object();
  } else {
    json.begin_object().key("parameters").begin_array().end_array().end_object();  // nothing added
  }
  json.key("base").begin_object().field("aic", r.base_aic).field("bic", r.base_bic).end_object();
  json.key("misfit").begin_object();
  for (const char* which : {"before", "after", "after_refit"}) {
    json.key(which).begin_object();
    for (const diagnose::GroupMisfit& g : r.groups)
      json.field(g.group, which[0] == 'b' ? g.before : which[5] == '_' ? g.after_refit : g.after);
    json.end_object();
  }
  json.end_object();
  json.key("held_out_misfit").begin_object().field("before", r.held_out_before).field("after", r.held_out_after);
  json.field("after_refit", r.refit ? r.refit->held_out_after : r.held_out_after);
  json.key("groups").begin_object();
  for (const diagnose::GroupMisfit& g : r.groups)
    json.key(g.group).begin_object().field("before", g.held_out_before).field("after", g.held_out_after).end_object();
  json.end_object().end_object();
  json.field("model_runs", r.simulations).field("rescans", r.rescans).field("cache_hits", r.cache_hits);
  json.field("wall_time_s", wall);
  if (particles) {  // --initial-packing: the model's beads against their measured selves, per tomogram
    json.key("particle_comparison").begin_array();
    for (const analysis::FrameComparison& f : particles->tomograms)
      json.begin_object().field("beads", static_cast<std::int64_t>(f.compared))
          .field("median_distance_m", f.median_distance).field("p90_distance_m", f.p90_distance)
          .field("displaced", static_cast<std::int64_t>(f.displaced))
          .field("displacement_difference_rms_m", f.displacement_difference_rms)
          .field("measured_displacement_rms_m", f.displacement_rms).end_object();
    json.end_array();
  }
  json.end_object();
  return json.str();
}

}  // namespace

int run_diagnose(std::span<const std::string> args) {
  Options options("diagnose",
                  "Finds where a model and a measured session disagree, names the missing effect from the library "
                  "(or says 'unexplained'), fits it and shows the misfit before and after.",
                  args);
  const auto model_file = options.value("model", "model protocol; default: the session's own protocol");
  const auto output = options.value("output", "work directory (-o); default: SESSION/diagnose");
  const auto preset_name = options.value("preset", "preset of the model runs; default: the session's");
  const long seeds = options.integer_or("seeds", 4, "seeds of the ensemble (common random numbers)");
  const long first_seed = options.integer_or("first-seed", 1000, "the ensemble's seeds are first-seed, +1, ...");
  const long nulls = options.integer_or("null-sessions", 4, "base-model sessions calibrating the thresholds");
  const long null_first_seed =
      options.integer_or("null-first-seed", 5000, "their seeds are null-first-seed, +1, ... (not the ensemble's)");
  const double false_alarm = options.number_or("false-alarm", 0.01, "family-wise false-alarm rate");
  const long fit_top = options.integer_or(
      "fit-top", 2, "candidates fitted fully by Levenberg-Marquardt (more while none closes the gap)");
  const bool no_refit = options.flag("no-refit", "do not refit the added effect together with the beads' friction");
  const long iterations = options.integer_or("max-iterations", 4, "of each Levenberg-Marquardt fit");
  const long threads = options.integer_or("threads", 0, "DEM threads (0: automatic)");
  const auto candidates = options.value("candidates", "comma-separated effects to try; default: every library candidate");
  const auto probe = options.value("probe", "NAME:PARAM=VALUE: one candidate's probe (its first parameter) at this value");
  const bool from_packing = options.flag(
      "initial-packing", "start every model run from the particles of the measured session's first tomogram (no pour), and compare the model with the measurement bead by bead");
  const bool as_json = options.flag("json", "print the report as JSON");
  const auto files = options.positionals("MEASURED_SESSION", 1, 1);
  if (!options.finish()) return 0;
  const std::string session = files[0];
  const auto wall_start = std::chrono::steady_clock::now();

  const SessionInfo info = read_session_info(session);
  std::optional<Protocol> model;
  if (model_file) {
    model = read_protocol(*model_file);
  } else {
    const ProtocolResult parsed = parse_protocol(info.metadata.protocol_text, info.metadata.protocol_file);
    if (!parsed.is_valid()) throw SessionError(session + ": the session's protocol does not parse");
    model = parsed.protocol;
  }
  if (!model) return kExitUsage;
  const Preset& preset = choose_preset(preset_name ? *preset_name : info.metadata.preset, false);
  if (seeds < 3) throw UsageError("diagnose: --seeds must be at least 3");
  const std::string dir = output ? *output : (std::filesystem::path(session) / "diagnose").string();

  const analysis::ObservableParams params = diagnose::observable_params(session);
  std::fprintf(stderr, "vmst diagnose: observables of %s ...\n", session.c_str());
  const analysis::Observables measured = diagnose::session_observables(session, params);
  diagnose::SimulatorParams sim;
  sim.work_directory = dir;
  sim.threads = static_cast<int>(threads);
  sim.verbose = true;
  if (from_packing) sim.initial_packing = session;
  diagnose::Simulator simulator(*model, preset, params, sim);
  diagnose::DiagnoseOptions o;
  o.seeds = static_cast<int>(seeds);
  o.first_seed = static_cast<std::uint64_t>(first_seed);
  o.null_sessions = static_cast<int>(nulls);
  o.null_first_seed = static_cast<std::uint64_t>(null_first_seed);
  o.false_alarm = false_alarm;
  o.fit_top = static_cast<int>(fit_top);
  o.max_iterations = static_cast<int>(iterations);
  if (no_refit) o.base_parameters.clear();
  if (probe) {
    const EffectSetting setting = parse_effect_option(*probe);
    o.probe[setting.name] = setting.values.front();
  }
  if (candidates) {
    std::stringstream list(*candidates);
    for (std::string name; std::getline(list, name, ',');) {
      if (find_effect_type(name) == nullptr) throw UsageError("diagnose: --candidates: no effect named '" + name + "'");
      o.candidates.push_back(name);
    }
  }
  const diagnose::DiagnoseReport r = diagnose::diagnose(simulator, measured, o);
  diagnose::write_figures(r, dir);
  std::optional<diagnose::ParticleComparison> particles;
  if (from_packing) {
    // Bead by bead: the base model's run at the first seed, kept in DIR/model_session.
    particles = diagnose::compare_particles(simulator, session, o.first_seed, dir + "/model_session");
    std::ofstream table(dir + "/particles.csv");
    table << "tomogram,id,measured_x,measured_y,measured_z,model_x,model_y,model_z\n";
    char line[256];
    for (std::size_t k = 0; k < particles->model.size(); ++k) {
      const analysis::ParticleTable &m = particles->measured[k], &s = particles->model[k];
      std::map<std::int64_t, std::size_t> row;  // measured row of each id
      for (std::size_t i = 0; i < m.size(); ++i) row.emplace(m.id[i], i);
      for (std::size_t j = 0; j < s.size(); ++j) {
        const std::size_t i = row.at(s.id[j]);
        std::snprintf(line, sizeof line, "%zu,%lld,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", k, static_cast<long long>(s.id[j]),
                      m.x[i], m.y[i], m.z[i], s.x[j], s.y[j], s.z[j]);
        table << line;
      }
    }
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  const std::string json = report_json(r, session, wall, particles ? &*particles : nullptr);
  std::ofstream(dir + "/report.json") << json << '\n';
  {
    // Every observable: measured, the model before and after, sigma; held-out ones marked.
    std::ofstream table(dir + "/observables.csv");
    table << "group,step,position,measured,model_before,model_after,sigma,held_out\n";
    char line[256];
    for (std::size_t i = 0; i < measured.size(); ++i) {
      const auto k = static_cast<Eigen::Index>(i);
      std::snprintf(line, sizeof line, "%s,%d,%.9g,%.9g,%.9g,%.9g,%.9g,%d\n", measured.keys[i].group.c_str(),
                    measured.keys[i].step, measured.keys[i].position, measured.values[i], r.base(k), r.fitted(k),
                    r.sigma(k), r.held_out[i] ? 1 : 0);
      table << line;
    }
  }

  if (as_json) {
    std::printf("%s\n", json.c_str());
    return 0;
  }
  std::printf("measured   %s: %zu observables (%zu held out)\n", session.c_str(), measured.size(),
              static_cast<std::size_t>(std::count(r.held_out.begin(), r.held_out.end(), true)));
  std::printf("detection  chi2/dof %.3g (threshold %.3g), structure z %.3g along position, %.3g along steps "
              "(threshold %.3g)\n",
              r.decision.before.chi2_per_dof, r.thresholds.chi2_per_dof, r.decision.before.z_along_position,
              r.decision.before.z_along_steps, r.thresholds.z_structure);
  std::printf("\n%-28s %10s %10s %12s %10s\n", "candidate", "score", "p", "alpha_hat", "explained");
  for (const analysis::CandidateScore& s : r.ranking.scores)
    std::printf("%-28s %10.3g %10.2g %12.4g %9.1f%%\n", s.name.c_str(), s.score, s.p_value, s.alpha_hat,
                100 * s.explained);
  for (const diagnose::FittedEffect& f : r.fits)
    std::printf("fit        %s.%s = %.4g [%.4g, %.4g] (95 %%), AIC %.1f vs base %.1f, BIC %.1f vs %.1f\n",
                f.name.c_str(), f.parameter.c_str(), f.value, f.interval_low, f.interval_high, f.aic, r.base_aic,
                f.bic, r.base_bic);
  if (r.refit) {
    std::printf("refit      with the base parameters (AIC %.1f):", r.refit->aic);
    for (const diagnose::FittedEffect& f : r.refit->parameters)
      std::printf(" %s.%s = %.4g [%.4g, %.4g]", f.name.c_str(), f.parameter.c_str(), f.value, f.interval_low,
                  f.interval_high);
    std::printf("\n");
  }
  std::printf("\ndecision   %s%s%s\n", std::string(analysis::to_string(r.decision.verdict)).c_str(),
              r.decision.verdict == analysis::Verdict::add_effect ? ": " : "",
              r.decision.verdict == analysis::Verdict::add_effect ? r.decision.effect.c_str() : "");
  for (const std::string& a : r.decision.ambiguous_with) std::printf("           not told apart from %s\n", a.c_str());
  std::printf("\n%-18s %14s %14s %14s   (chi2 per observable, fitted data)\n", "group", "before", "after",
              "after refit");
  for (const diagnose::GroupMisfit& g : r.groups)
    std::printf("%-18s %14.3g %14.3g %14.3g\n", g.group.c_str(), g.before, g.after, g.after_refit);
  std::printf("%-18s %14.3g %14.3g %14.3g\n", "held out", r.held_out_before, r.held_out_after,
              r.refit ? r.refit->held_out_after : r.held_out_after);
  if (particles) {
    std::printf("\n%-10s %8s %14s %14s %22s   (the model's beads against their measured selves)\n", "tomogram",
                "beads", "median/um", "p90/um", "displacement diff/um");
    for (std::size_t k = 0; k < particles->tomograms.size(); ++k) {
      const analysis::FrameComparison& f = particles->tomograms[k];
      std::printf("%-10zu %8zu %14.3g %14.3g %11.3g of %6.3g\n", k, f.compared, f.median_distance * 1e6,
                  f.p90_distance * 1e6, f.displacement_difference_rms * 1e6, f.displacement_rms * 1e6);
    }
  }
  std::printf("\nmodel runs %d, rescans %d (%d from the cache), wall time %.0f s; report %s/report.json\n",
              r.simulations, r.rescans, r.cache_hits, wall, dir.c_str());
  return 0;
}

}  // namespace vmst::cli
