// `vmst calibrate`: the plane-shear calibration experiments of issue 8 part 2 (chapter
// sections 2.3.2-2.3.4) on the 3D vane-wall cell (instrument/calibration.h).
//   vmst calibrate friction --target-mu-macro 0.45 [--normal-stress 5kPa] [--material glass]
//     the contact friction mu giving a macroscopic tau/sigma, from a line fitted to runs at
//     evenly spaced frictions (instrument::fit_friction)
//   vmst calibrate yield-locus [--material kcl] [--preshear-stress 2kPa]
//     the Schulze/Jenike yield locus: cohesion, sigma_c, sigma_1, ff_c and Jenike's class
// The default is reduced (a few hundred beads, I = 1e-2, strain 2: minutes on 2 cores);
// --chapter takes a larger cell at I = 1e-3 (about 2 CPU-hours per friction, estimated).
#include <cmath>
#include <cstdio>
#include <fstream>

#include "json.h"
#include "subcommands.h"
#include "vmst/instrument/calibration.h"
#include "vmst/instrument/cli.h"
#include "vmst/instrument/units.h"

namespace vmst::cli {
namespace {

using instrument::Dimension;
using instrument::PlaneShearParams;

double quantity(const std::string& text, Dimension dimension, const std::string& option) {
  try {
    return instrument::parse_quantity(text, dimension);
  } catch (const instrument::UnitError& e) {
    throw UsageError("--" + option + ": " + e.what());
  }
}

// The options both experiments share: material, cell size, rate, strain.
PlaneShearParams shear_options(Options& options, double default_stress, const char* stress_option,
                               const char* stress_help) {
  PlaneShearParams p;
  const std::string material = options.value_or("material", "glass", "glass (glass_beads) or kcl");
  const bool chapter = options.flag("chapter", "larger cell (4000 beads, 20 x 10 x50) at I = 1e-3, strain 3 (never run: about 2 CPU-hours per friction, 6-12 for a search, estimated from a measured run)");
  const std::string stress = options.value_or(stress_option, instrument::format_quantity(default_stress, Dimension::stress), stress_help);
  if (material == "kcl") {
    p.material = instrument::material_defaults(instrument::MaterialKind::kcl);
    // KCl's x10 = 3 um, x50 = 20 um, x90 = 50 um: the fines set the time step (t ~ d with a
    // linear law) and dominate the count, the coarse set the smallest periodic box, so the
    // distribution is cut to [x50/2, 2 x50]; the box is then at least 3 (d_max + skin) wide.
    p.x50 = 20e-6;
    p.sizes = dem::SizeDistribution::from_x10_x50_x90(3e-6, 20e-6, 50e-6);
    p.sizes.d_min = 10e-6, p.sizes.d_max = 40e-6;
    p.length_x = 12, p.length_y = 7, p.particle_count = 400;
    // Model 3's linear loading does not stiffen as Hertz does: force chains and the small
    // pairs overlap several times the typical overlap, so it is halved (as a run's cell does).
    p.overlap_fraction = 5e-4;
  } else if (material == "glass" || material == "glass_beads") {
    p.material = instrument::material_defaults(instrument::MaterialKind::glass_beads);
    p.x50 = 30e-6;
    p.sizes = dem::SizeDistribution::from_x10_x50_x90(20e-6, 30e-6, 40e-6);
  } else {
    throw UsageError("--material: '" + material + "' is not one of: glass, kcl");
  }
  if (chapter) {
    p.particle_count = 4000, p.length_x = 20, p.length_y = 10;
    p.inertial_number = 1e-3, p.strain = 3;
  }
  p.particle_count = static_cast<std::size_t>(options.integer_or("particles", static_cast<long>(p.particle_count), "beads"));
  p.length_x = options.number_or("length-x", p.length_x, "periodic length along the shear [x50]");
  p.length_y = options.number_or("length-y", p.length_y, "periodic width [x50]");
  p.inertial_number = options.number_or("inertial-number", p.inertial_number, "I = gamma_dot x50 / sqrt(sigma/rho)");
  p.strain = options.number_or("strain", p.strain, "shear strain of each run");
  p.overlap_fraction = options.number_or("overlap-fraction", p.overlap_fraction, "contacts softened to this overlap / x50 at the stress");
  p.block_strain = options.number_or("block-strain", p.block_strain, "averaging block");
  p.material.cohesion_number = options.number_or("cohesion-number", p.material.cohesion_number, "eta = F_c/(sigma x50^2) at 0.5 kPa");
  p.seed = static_cast<std::uint64_t>(options.integer_or("seed", 1, "seed of sizes and the initial gas"));
  p.threads = static_cast<int>(options.integer_or("threads", 0, "DEM threads (0: automatic)"));
  p.normal_stress = quantity(stress, Dimension::stress, stress_option);
  return p;
}

void print_run(const char* label, double mu, const instrument::PlaneShearResult& r) {
  std::printf("  %-8s mu = %.4f  mu_macro = %.4f +- %.4f  (warm-up %zu of %zu blocks, I = %.2g, solid fraction %.3f, "
              "max overlap %.2g d, %lld steps, %.0f s)\n",
              label, mu, r.mu_macro, r.mu_uncertainty, r.warmup_blocks, r.block_mu.size(), r.inertial_number,
              r.solid_fraction, r.max_overlap_fraction, static_cast<long long>(r.steps), r.seconds);
  std::fflush(stdout);
}

void report_setup(const instrument::PlaneShearBench& bench, const instrument::PlaneShearResult& first) {
  const PlaneShearParams& p = bench.params();
  std::printf("plane shear: %s, %zu beads, box %.0f x %.0f x50, gap %.1f x50 between vane tips, sigma = %s,\n"
              "  k_n/(sigma x50) = %.3g, gamma_dot = %.3g 1/s (I = %.2g), strain %.2g in blocks of %.2g, compaction %.0f s\n",
              instrument::material_name(p.material.kind), p.particle_count, p.length_x, p.length_y, first.gap / p.x50,
              instrument::format_quantity(p.normal_stress, Dimension::stress).c_str(), first.stiffness_ratio,
              first.shear_rate, p.inertial_number, p.strain, p.block_strain, bench.compaction_seconds());
}

int calibrate_friction(std::span<const std::string> args) {
  Options options("calibrate", "contact friction mu giving a target mu_macro = tau/sigma in plane shear", args);
  const auto target = options.value("target-mu-macro", "the macroscopic friction coefficient wanted (required)");
  const double target_uncertainty = options.number_or("target-uncertainty", 0, "of the target (a measurement), in quadrature");
  constexpr double kRange[] = {0.05, 1.0};
  const std::vector<double> range = options.numbers_or("range", kRange, "mu_low,mu_high: where mu_macro(mu) is measured");
  const long points = options.integer_or("points", 5, "plane-shear runs, evenly spaced over the range, both ends included");
  const auto json_path = options.value("json", "also write the curve and the answer to this file");
  PlaneShearParams p = shear_options(options, 5e3, "normal-stress", "normal stress of the calibration (chapter: 5 kPa)");
  options.positionals("friction", 1, 1);
  if (!options.finish()) return 0;
  if (!target) throw UsageError("--target-mu-macro is required");
  instrument::FrictionFitParams fit_params;
  fit_params.target = quantity(*target, Dimension::dimensionless, "target-mu-macro");
  fit_params.target_uncertainty = target_uncertainty;
  if (range.size() != 2) throw UsageError("--range: two numbers, mu_low,mu_high");
  fit_params.mu_low = range[0], fit_params.mu_high = range[1];
  fit_params.points = static_cast<int>(points);
  std::vector<std::string> problems = p.validate();
  for (const auto& q : fit_params.validate()) problems.push_back(q);
  if (!problems.empty()) {
    for (const auto& q : problems) std::fprintf(stderr, "vmst calibrate friction: %s\n", q.c_str());
    return kExitUsage;
  }

  const instrument::PlaneShearBench bench(p);
  std::vector<instrument::PlaneShearResult> results;
  const instrument::FrictionFit fit = instrument::fit_friction(fit_params, [&](double mu) {
    results.push_back(bench.shear(mu));
    if (results.size() == 1) report_setup(bench, results.front());
    print_run(("run " + std::to_string(results.size())).c_str(), mu, results.back());
    return instrument::FrictionPoint{mu, results.back().mu_macro, results.back().mu_uncertainty};
  });
  double inertial = 0;
  for (const auto& r : results) inertial += r.inertial_number / static_cast<double>(results.size());
  std::printf("line mu_macro = %.4f (+- %.4f) + %.4f (+- %.4f) mu, scatter over the block errors x%.2f\n", fit.intercept,
              fit.intercept_error, fit.slope, fit.slope_error, fit.scatter_ratio);
  // mu_macro(mu) rises steeply at small mu and levels off: on a wide range a line is a poor
  // model, which shows as a large scatter ratio; the answer is then only as good as that line.
  if (fit.scatter_ratio > 2)
    std::printf("the runs scatter %.1f times their errors about the line: the curve is not straight on this range "
                "(or the cell is too small); narrow --range about the answer\n", fit.scatter_ratio);
  if (!fit.is_increasing) std::printf("mu_macro does not rise measurably with mu on this range: no answer\n");
  else if (!fit.is_bracketed)
    std::printf("the line reaches mu_macro = %.4f outside [%.4f, %.4f]: move --range\n", fit_params.target,
                fit_params.mu_low, fit_params.mu_high);
  std::printf("mu = %.4f +- %.4f for mu_macro = %.4f at sigma = %s (inertial number I = %.2g)\n", fit.mu,
              fit.mu_uncertainty, fit_params.target,
              instrument::format_quantity(p.normal_stress, Dimension::stress).c_str(), inertial);
  if (json_path) {
    JsonWriter json;
    json.begin_object().field("material", instrument::material_name(p.material.kind));
    json.field("normal_stress", p.normal_stress).field("particles", static_cast<std::int64_t>(p.particle_count));
    json.field("inertial_number", inertial).field("target_mu_macro", fit_params.target);
    json.field("mu", fit.mu).field("mu_uncertainty", fit.mu_uncertainty);
    json.field("intercept", fit.intercept).field("slope", fit.slope).field("scatter_ratio", fit.scatter_ratio);
    json.field("increasing", fit.is_increasing).field("bracketed", fit.is_bracketed);
    json.key("curve").begin_array();
    for (std::size_t k = 0; k < fit.curve.size(); ++k)
      json.begin_object().field("mu", fit.curve[k].mu).field("mu_macro", fit.curve[k].mu_macro)
          .field("uncertainty", fit.curve[k].uncertainty).field("solid_fraction", results[k].solid_fraction)
          .field("warmup_blocks", static_cast<std::int64_t>(results[k].warmup_blocks))
          .field("steps", results[k].steps).field("seconds", results[k].seconds).end_object();
    json.end_array().end_object();
    std::ofstream(*json_path) << json.str() << "\n";
  }
  return fit.is_increasing && fit.is_bracketed ? 0 : kExitFailure;
}

int calibrate_yield_locus(std::span<const std::string> args) {
  Options options("calibrate", "Schulze/Jenike yield locus on the 3D plane-shear cell: cohesion, ff_c, Jenike's class", args);
  constexpr double kFractions[] = {0.25, 0.5, 0.75};
  const std::vector<double> fractions = options.numbers_or("failure-fractions", kFractions, "sigma_i / sigma_pre");
  const double failure_strain = options.number_or("failure-strain", 0.2, "shear strain to failure");
  const double window = options.number_or("window-strain", 0.02, "the peak is the largest mean over this strain");
  const double relax = options.number_or("relax-time", 10, "at rest at sigma_i before shearing [x50 sqrt(rho/sigma_pre)]");
  PlaneShearParams p = shear_options(options, 2e3, "preshear-stress", "sigma_pre");
  options.positionals("yield-locus", 1, 1);
  if (!options.finish()) return 0;
  if (const auto problems = p.validate(); !problems.empty()) {
    for (const auto& q : problems) std::fprintf(stderr, "vmst calibrate yield-locus: %s\n", q.c_str());
    return kExitUsage;
  }
  const instrument::PlaneShearBench bench(p);
  const instrument::YieldTestResult r = bench.yield_test(fractions, failure_strain, window, relax);
  const auto kpa = [](double pa) { return pa / 1e3; };
  std::printf("%s, %zu beads, sigma_pre = %.3g kPa, I = %.2g, eta = %.2g at 0.5 kPa\n",
              instrument::material_name(p.material.kind), p.particle_count, kpa(p.normal_stress), p.inertial_number,
              p.material.cohesion_number);
  std::printf("  preshear (sigma, tau) = (%.3f, %.3f) kPa\n", kpa(r.preshear.sigma), kpa(r.preshear.tau));
  for (const auto& f : r.failure) std::printf("  failure  (sigma, tau) = (%.3f, %.3f) kPa\n", kpa(f.sigma), kpa(f.tau));
  const auto& l = r.locus;
  std::printf("  cohesion c = %.3f kPa, phi_i = %.1f deg, sigma_c = %.3f kPa, sigma_1 = %.3f kPa, phi_e = %.1f deg\n",
              kpa(l.cohesion), l.friction_angle * 180 / M_PI, kpa(l.sigma_c), kpa(l.sigma_1), l.effective_angle * 180 / M_PI);
  std::printf("  ff_c = %.3g: %s%s\n", l.ff_c, std::string(analysis::name(l.flowability)).c_str(),
              l.is_valid ? "" : " (locus not valid)");
  return l.is_valid ? 0 : kExitFailure;
}

}  // namespace

int run_calibrate(std::span<const std::string> args) {
  if (!args.empty() && args[0] == "friction") return calibrate_friction(args);
  if (!args.empty() && args[0] == "yield-locus") return calibrate_yield_locus(args);
  if (!args.empty() && (args[0] == "--help" || args[0] == "-h")) {
    std::printf("usage: vmst calibrate friction|yield-locus [options]  (--help after the experiment lists them)\n");
    return 0;
  }
  throw UsageError("calibrate: expected an experiment, friction or yield-locus");
}

}  // namespace vmst::cli
