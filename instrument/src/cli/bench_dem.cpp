// `vmst bench dem`: the DEM engine against LAMMPS on the same loaded bed, same physics
// (dem/lammps.h), on this machine, one run. vmst builds and settles the bed, hands it to
// LAMMPS as a data file, and both time the same number of steps after a warm-up.
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <unistd.h>

#include "subcommands.h"
#include "vmst/dem/cells.h"
#include "vmst/dem/diagnostics.h"
#include "vmst/dem/lammps.h"
#include "vmst/dem/step.h"
#include "vmst/instrument/cli.h"

namespace vmst::cli {
namespace {

struct Timing {
  int threads = 1;
  double us_per_particle_step = 0;      // wall clock
  double cpu_us_per_particle_step = 0;  // process CPU time (robust to a shared machine on one thread)
  double workspace_bytes = 0;           // per particle, after the run
};

double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

struct LammpsResult {
  std::optional<double> us_per_particle_step;
  double cpu_us_per_particle_step = 0;  // Loop time x "CPU use" / 100
  double contacts_per_particle = 0;
  std::string note;
};

// Times `steps` steps of a copy of the bed after `warmup` untimed ones.
Timing time_vmst(const dem::Bed& bed, int threads, int warmup, int steps) {
  dem::State state = bed.state;
  dem::Workspace ws(bed.model, state, threads);
  dem::refresh(bed.model, state, ws);
  for (int s = 0; s < warmup; ++s) dem::step(bed.model, state, ws);
  const auto start = std::chrono::steady_clock::now();
  const double cpu_start = cpu_seconds();
  for (int s = 0; s < steps; ++s) {
    const dem::StepReport r = dem::step(bed.model, state, ws);
    if (r.failure.has_failed()) throw std::runtime_error("bench dem: " + r.failure.message());
  }
  const double cpu = cpu_seconds() - cpu_start;
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double per = 1e6 / steps / static_cast<double>(state.particles.size());
  return {ws.threads, seconds * per, cpu * per,
          static_cast<double>(dem::memory_bytes(ws)) / static_cast<double>(state.particles.size())};
}

bool has_program(const std::string& name) {
  return std::system(("command -v " + name + " > /dev/null 2>&1").c_str()) == 0;
}

// Runs LAMMPS on `ranks` MPI ranks (1: no mpirun) and reads the second "Loop time".
LammpsResult time_lammps(const std::string& lmp, const std::filesystem::path& dir, int ranks) {
  LammpsResult result;
  const std::string log = (dir / ("log." + std::to_string(ranks))).string();
  std::string command = "cd '" + dir.string() + "' && OMP_NUM_THREADS=1 ";
  if (ranks > 1) {
    if (!has_program("mpirun")) {
      result.note = "mpirun not installed";
      return result;
    }
    // Open MPI refuses root unless told twice (containers run as root).
    if (geteuid() == 0) command += "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 ";
    command += "mpirun --oversubscribe -np " + std::to_string(ranks) + " ";
  }
  command += lmp + " -in in.bench -log '" + log + "' -screen none > /dev/null 2>&1";
  if (std::system(command.c_str()) != 0) {
    result.note = "LAMMPS failed (see " + log + ")";
    return result;
  }
  std::ifstream in(log);
  const std::regex loop(R"(Loop time of ([0-9.eE+-]+) on \d+ procs for (\d+) steps with (\d+) atoms)");
  std::string line;
  int loops = 0;
  bool next_is_thermo = false;
  while (std::getline(in, line)) {
    std::smatch m;
    if (std::regex_search(line, m, loop) && ++loops == 2)
      result.us_per_particle_step = std::stod(m[1]) / std::stod(m[2]) / std::stod(m[3]) * 1e6;
    const std::size_t cpu_use = line.find("% CPU use");
    if (loops == 2 && cpu_use != std::string::npos && result.us_per_particle_step)
      result.cpu_us_per_particle_step = *result.us_per_particle_step * std::stod(line.substr(0, cpu_use)) / 100;
    // Thermo lines of the timed run (step atoms ke c_mean_contacts cpu): keep the last.
    if (line.find("c_mean_contacts") != std::string::npos) {
      next_is_thermo = loops == 1;
      continue;
    }
    if (next_is_thermo) {
      std::istringstream fields(line);
      double step = 0, atoms = 0, ke = 0, z = 0;
      if (fields >> step >> atoms >> ke >> z) result.contacts_per_particle = z;
      else next_is_thermo = false;
    }
  }
  if (!result.us_per_particle_step) result.note = "no Loop time in " + log;
  return result;
}

}  // namespace

int run_bench_dem(std::span<const std::string> args) {
  Options options("bench dem",
                  "DEM speed against LAMMPS (pair granular hertz/material + mindlin + rolling sds + twisting\n"
                  "marshall) on the same settled bed of 27-32 um spheres loaded by 100 g, same parameters",
                  args);
  const long particles = options.integer_or("particles", 10000, "number of spheres (bed of 25 layers)");
  const long threads = options.integer_or("threads", 2, "threads for the multi-threaded run");
  const long steps = options.integer_or("steps", 1000, "timed steps per run");
  const long warmup = options.integer_or("warmup", 200, "untimed steps before each timed run");
  const long settle_steps = options.integer_or("settle", 10000, "at most this many steps to settle the bed");
  const std::string lmp = options.value_or("lammps", "lmp", "LAMMPS executable");
  const bool json = options.flag("json", "print one JSON object with both codes' figures");
  if (!options.finish()) return 0;
  if (particles < 250 || threads < 1 || steps < 1 || warmup < 0)
    throw UsageError("bench dem: --particles >= 250, --threads >= 1, --steps >= 1 and --warmup >= 0");

  const dem::LammpsGranular settings;
  dem::BedParams bed_params;
  bed_params.nz = 25;
  bed_params.nx = bed_params.ny = std::max(3, static_cast<int>(std::lround(std::sqrt(particles / 25.0))));
  bed_params.spacing = 1.05;
  dem::Bed bed = dem::make_bed(bed_params, dem::equivalent_laws(settings));
  bed.model.integration.time_step = settings.time_step;
  bed.model.neighbor.skin = settings.skin;
  bed.model.failure.keep_last_good = false;
  const std::size_t n = bed.state.particles.size();

  // Settle under 100 g (all threads), then measure contacts and memory.
  if (!json) std::fprintf(stderr, "settling %zu spheres under 100 g ...\n", n);
  {
    dem::Workspace ws(bed.model, bed.state, static_cast<int>(threads));
    dem::refresh(bed.model, bed.state, ws);
    const dem::RunReport r = dem::settle(bed.model, bed.state, ws, settle_steps, 1e-16, 500);
    if (r.failure.has_failed()) throw std::runtime_error("bench dem: settling failed: " + r.failure.message());
  }
  dem::Workspace probe(bed.model, bed.state, 1);
  dem::refresh(bed.model, bed.state, probe);
  const dem::Diagnostics d = dem::diagnose(bed.model, bed.state);
  const double contacts = d.coordination + static_cast<double>(d.touching_walls) / static_cast<double>(n);
  const double list_entries = static_cast<double>(bed.state.contacts.size()) / static_cast<double>(n);
  const double bytes_state = static_cast<double>(dem::memory_bytes(bed.state)) / static_cast<double>(n);

  // vmst: one thread, then `threads`.
  const Timing one = time_vmst(bed, 1, static_cast<int>(warmup), static_cast<int>(steps));
  const Timing many = time_vmst(bed, static_cast<int>(threads), static_cast<int>(warmup), static_cast<int>(steps));
  const double bytes_workspace = many.workspace_bytes;

  // LAMMPS on the same bed.
  LammpsResult lammps_one, lammps_many;
  const bool has_lammps = has_program(lmp);
  if (has_lammps) {
    const std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("vmst-bench-dem-" + std::to_string(getpid()));
    std::filesystem::create_directories(dir);
    std::ofstream(dir / "bed.data") << dem::lammps_data_file(bed.model, bed.state);
    std::ofstream(dir / "in.bench") << dem::lammps_input(settings, bed.model, "bed.data", static_cast<int>(warmup),
                                                         static_cast<int>(steps));
    lammps_one = time_lammps(lmp, dir, 1);
    if (threads > 1) lammps_many = time_lammps(lmp, dir, static_cast<int>(threads));
  } else {
    lammps_one.note = lammps_many.note = "LAMMPS (" + lmp + ") is not installed";
  }

  auto number = [](const std::optional<double>& v) {
    char text[32];
    if (!v) return std::string("null");
    std::snprintf(text, sizeof text, "%.4f", *v);
    return std::string(text);
  };
  if (json) {
    std::printf(
        "{\"particles\": %zu, \"steps\": %ld, \"time_step_s\": %g, \"contacts_per_particle\": %.3f, "
        "\"list_entries_per_particle\": %.3f, \"bytes_per_particle_state\": %.0f, \"bytes_per_particle_workspace\": %.0f, "
        "\"vmst\": {\"threads_1_us_per_particle_step\": %.4f, \"threads_1_cpu_us_per_particle_step\": %.4f, "
        "\"threads\": %d, \"threads_n_us_per_particle_step\": %.4f, \"speedup\": %.3f}, "
        "\"lammps\": {\"installed\": %s, \"ranks_1_us_per_particle_step\": %s, \"ranks_1_cpu_us_per_particle_step\": %.4f, "
        "\"ranks\": %ld, \"ranks_n_us_per_particle_step\": %s, \"contacts_per_particle\": %.3f, \"note\": \"%s\"}, "
        "\"vmst_over_lammps_1\": %s}\n",
        n, steps, settings.time_step, contacts, list_entries, bytes_state, bytes_workspace, one.us_per_particle_step,
        one.cpu_us_per_particle_step, many.threads, many.us_per_particle_step,
        one.us_per_particle_step / many.us_per_particle_step, has_lammps ? "true" : "false",
        number(lammps_one.us_per_particle_step).c_str(), lammps_one.cpu_us_per_particle_step, threads,
        number(lammps_many.us_per_particle_step).c_str(), lammps_one.contacts_per_particle,
        (lammps_one.note + (lammps_many.note.empty() ? "" : "; " + lammps_many.note)).c_str(),
        lammps_one.us_per_particle_step ? number(*lammps_one.us_per_particle_step / one.us_per_particle_step).c_str()
                                        : "null");
    return 0;
  }
  std::printf("bed: %zu spheres, d uniform 27-32 um, 100 g, dt = %g s, %ld timed steps after %ld warm-up\n", n,
              settings.time_step, steps, warmup);
  std::printf("touching contacts per particle (walls included): %.2f, list entries per particle: %.2f\n", contacts,
              list_entries);
  std::printf("memory per particle: state (with contact history) %.0f B, workspace (%d threads) %.0f B\n",
              bytes_state, many.threads, bytes_workspace);
  std::printf("%-8s %10s %26s\n", "code", "threads", "us per particle-step");
  std::printf("%-8s %10d %26.4f   (CPU-time based %.4f)\n", "vmst", 1, one.us_per_particle_step,
              one.cpu_us_per_particle_step);
  std::printf("%-8s %10d %26.4f   (speed-up %.2fx)\n", "vmst", many.threads, many.us_per_particle_step,
              one.us_per_particle_step / many.us_per_particle_step);
  if (lammps_one.us_per_particle_step)
    std::printf("%-8s %10d %26.4f   (CPU-time based %.4f; vmst %.2fx faster by wall, %.2fx by CPU; "
                "LAMMPS contacts/particle %.2f)\n",
                "lammps", 1, *lammps_one.us_per_particle_step, lammps_one.cpu_us_per_particle_step,
                *lammps_one.us_per_particle_step / one.us_per_particle_step,
                lammps_one.cpu_us_per_particle_step / one.cpu_us_per_particle_step, lammps_one.contacts_per_particle);
  else
    std::printf("%-8s %10d %26s   %s\n", "lammps", 1, "-", lammps_one.note.c_str());
  if (threads > 1) {
    if (lammps_many.us_per_particle_step)
      std::printf("%-8s %10ld %26.4f   (MPI ranks)\n", "lammps", threads, *lammps_many.us_per_particle_step);
    else
      std::printf("%-8s %10ld %26s   %s\n", "lammps", threads, "-", lammps_many.note.c_str());
  }
  std::printf("(the machine may be shared: compare figures from one run only)\n");
  return 0;
}

}  // namespace vmst::cli
