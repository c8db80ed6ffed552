#include <cstdio>
#include <vector>

#include "subcommands.h"
#include "vmst/instrument/cli.h"

namespace vmst::cli {
namespace {

// `vmst bench MODULE`: each module's comparison against its peer code, one line each;
// the functions live in src/cli/bench_<module>.cpp.
const std::vector<Command>& benchmarks() {
  static const std::vector<Command> table = {
      {"dem", "DEM engine against LAMMPS on a loaded bed (same physics, same packing)", run_bench_dem},
      {"xray", "virtual CT: FBP against scikit-image, back-projection, forward projection, memory", run_bench_xray},
      {"analysis", "segmentation and linking vs scikit-image + scipy (trackpy quoted)", run_bench_analysis},
  };
  return table;
}

}  // namespace

int run_bench(std::span<const std::string> args) {
  if (args.empty() || args.front() == "--help" || args.front() == "-h") {
    std::printf("usage: vmst bench MODULE [options]\n\nspeed against the peer codes, on this machine:\n");
    for (const auto& bench : benchmarks())
      std::printf("  %-10s %.*s\n", std::string(bench.name).c_str(), static_cast<int>(bench.summary.size()),
                  bench.summary.data());
    return args.empty() ? kExitUsage : 0;
  }
  for (const auto& bench : benchmarks())
    if (bench.name == args.front()) return bench.run(args.subspan(1));
  throw UsageError("bench: unknown module '" + args.front() + "' (see vmst bench --help)");
}

}  // namespace vmst::cli
