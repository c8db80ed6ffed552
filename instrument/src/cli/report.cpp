// `vmst report SESSION [-o DIR] [--no-truth]`: runs the session's analysis and writes a
// self-contained HTML report folder (index.html and its PNG figures, 3D views by OSMesa).
#include <cstdio>
#include <string>
#include <vector>

#include "subcommands.h"
#include "vmst/instrument/cli.h"
#include "vmst/instrument/report/report.h"

namespace vmst::cli {

int run_report(std::span<const std::string> args) {
  Options options("report", "Writes an HTML report of a session (analysis, instrument log, 3D views).", args);
  const auto output = options.value("output", "report folder (-o); default: SESSION/report");
  const bool no_truth = options.flag("no-truth", "leave out the round-trip scores even when the session has a truth");
  const long width = options.integer_or("view-width", 420, "width of the 3D views [pixels]");
  const long height = options.integer_or("view-height", 620, "height of the 3D views [pixels]");
  const long cells = options.integer_or("map-cells", 160, "cells a side of the slice and radiograph maps");
  const auto files = options.positionals("SESSION", 1, 1);
  if (!options.finish()) return 0;
  instrument::report::ReportParams params;
  params.output = output.value_or("");
  params.use_truth = !no_truth;
  params.view_width = static_cast<int>(width), params.view_height = static_cast<int>(height);
  params.max_map_cells = static_cast<int>(cells);
  if (const auto problems = params.validate(); !problems.empty()) throw UsageError("report: " + problems.front());
  const auto summary = instrument::report::write_report(files[0], params);
  std::printf("report     %s\n", summary.index.c_str());
  std::printf("           %zu tomograms, %zu images%s\n", summary.tomograms, summary.images,
              summary.with_truth ? ", round-trip scores against the truth" : "");
  for (const auto& m : summary.missing) std::printf("           not in the session: %s\n", m.c_str());
  return 0;
}

}  // namespace vmst::cli
