#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "vmst/instrument/cli.h"
#include "vmst/instrument/session.h"
#include "vmst/instrument/version.h"
#include "subcommands.h"

namespace vmst::cli {

std::span<const Command> commands() {
  // One line per subcommand; the functions live in src/cli/<name>.cpp.
  static const Command table[] = {
      {"bench", "measure a module's speed against its peer code", run_bench},
      {"caking", "2D caking study: sweep gamma_dot t_c and heights, write Figs. 7-8", run_caking},
      {"calibrate", "plane-shear calibration: contact friction for a target mu_macro, yield locus (3D)", run_calibrate},
      {"diagnose", "find where a model and a measured session disagree and name the missing effect", run_diagnose},
      {"effects", "list the imperfections a protocol can switch on", run_effects},
      {"hide", "run a protocol with effects hidden in the session, and seal what was hidden", run_hide},
      {"info", "print what a session file holds", run_info},
      {"analyze", "segment, track and fit the tomograms of a session (--truth: round-trip scores)", run_analyze},
      {"export", "write a session as TIFF stacks, CSV tables and an XDMF file for ParaView", run_export},
      {"report", "write an HTML report of a session: analysis, instrument log, 3D views", run_report},
      {"plan", "expand a protocol and estimate its cost, without running it", run_plan},
      {"run", "run a protocol on the virtual instrument and write a session", run_run},
      {"serve", "serve the virtual instrument over TCP (SCPI) and record the session", run_serve},
      {"version", "print the version and build type", run_version},
  };
  return table;
}

namespace {

void print_help() {
  std::printf(
      "vmst %s: the virtual micro shear tester\n\n"
      "usage: vmst [--help] [--version] COMMAND [options]\n\ncommands:\n",
      kVersion);
  for (const auto& command : commands())
    std::printf("  %-12s %.*s\n", std::string(command.name).c_str(), static_cast<int>(command.summary.size()),
                command.summary.data());
  std::printf("\n'vmst COMMAND --help' describes one command.\n");
}

}  // namespace

int run(int argc, const char* const* argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  try {
    if (args.empty()) {
      print_help();
      return kExitUsage;
    }
    const std::string& name = args.front();
    if (name == "--help" || name == "-h" || name == "help") {
      print_help();
      return 0;
    }
    if (name == "--version") return run_version({});
    if (name.starts_with("-")) throw UsageError("unknown option '" + name + "' (see vmst --help)");
    for (const auto& command : commands())
      if (command.name == name) return command.run(std::span<const std::string>(args).subspan(1));
    throw UsageError("unknown command '" + name + "' (see vmst --help)");
  } catch (const UsageError& error) {
    std::fprintf(stderr, "vmst: %s\n", error.what());
    return kExitUsage;
  } catch (const instrument::SessionWriteError& error) {
    std::fprintf(stderr, "vmst: cannot write: %s\n", error.what());
    return kExitWriteFailed;
  } catch (const instrument::SessionError& error) {
    std::fprintf(stderr, "vmst: %s\n", error.what());
    return kExitNotASession;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "vmst: error: %s\n", error.what());
    return kExitFailure;
  }
}

int run_version(std::span<const std::string> args) {
  Options options("version", "Prints the version and build type.", args);
  if (!options.finish()) return 0;
  std::printf("vmst %s (%s build)\n", kVersion, kBuildType);
  return 0;
}

}  // namespace vmst::cli
