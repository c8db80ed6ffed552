// `vmst export SESSION [-o DIR] [--no-truth] [--no-tiff] [--json]`: TIFF stacks, CSV tables and
// an XDMF sidecar of a session, for Fiji, ParaView and spreadsheets (instrument/export.h).
#include <cstdio>

#include "json.h"
#include "subcommands.h"
#include "vmst/instrument/cli.h"
#include "vmst/instrument/export.h"

namespace vmst::cli {

int run_export(std::span<const std::string> args) {
  Options options("export", "Writes a session's tomograms as TIFF stacks, its particles and tracks as CSV, and "
                            "an XDMF file that ParaView opens.", args);
  const auto output = options.value("output", "export directory (-o); default: SESSION/export");
  const bool no_truth = options.flag("no-truth", "leave the ground truth (true particles, true tracks) out");
  const bool no_tiff = options.flag("no-tiff", "no TIFF stacks (the XDMF reads the HDF5 step files)");
  const bool as_json = options.flag("json", "print what was written as JSON");
  const auto paths = options.positionals("SESSION", 1, 1);
  if (!options.finish()) return 0;
  instrument::ExportOptions settings;
  settings.directory = output.value_or("");
  settings.with_truth = !no_truth;
  settings.with_tiff = !no_tiff;
  const instrument::ExportReport r = instrument::export_session(paths[0], settings);
  if (as_json) {
    JsonWriter json;
    json.begin_object().field("directory", r.directory).field("xdmf", r.xdmf);
    json.field("tomograms", r.tomograms).field("tiff_slices", r.tiff_slices);
    json.field("true_tables", r.true_tables).field("true_particles", r.true_particles);
    json.field("found_tables", r.found_tables).field("found_particles", r.found_particles).end_object();
    std::printf("%s\n", json.str().c_str());
    return 0;
  }
  std::printf("export     %s\n", r.directory.c_str());
  std::printf("tomograms  %lld scans, %lld TIFF slices (32-bit float, 1/m)\n", static_cast<long long>(r.tomograms),
              static_cast<long long>(r.tiff_slices));
  std::printf("particles  %lld true (%lld tables), %lld found (%lld tables%s)\n",
              static_cast<long long>(r.true_particles), static_cast<long long>(r.true_tables),
              static_cast<long long>(r.found_particles), static_cast<long long>(r.found_tables),
              r.found_tables == 0 ? "; run vmst analyze first to export what it finds" : "");
  std::printf("paraview   %s\n", r.xdmf.c_str());
  return 0;
}

}  // namespace vmst::cli
