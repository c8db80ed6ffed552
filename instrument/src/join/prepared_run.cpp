#include "vmst/instrument/join/prepared_run.h"

#include <cstdio>

#include "vmst/instrument/version.h"

namespace vmst::instrument::join {

void add_cell_parameters(SessionMetadata& metadata, const Protocol& protocol, const DemCellFigures& fig,
                         const TomogramGrid& grid) {
  auto add = [&](const char* key, double value, const char* unit) { add_parameter(metadata, key, value, unit); };
  metadata.parameters += "dem.contact_law = " + fig.contact_law + "\n";
  add("dem.caking_time", fig.caking_time, "s");
  add("dem.particles", static_cast<double>(fig.particles), "");
  add("dem.e_el", fig.e_el, "Pa");
  add("dem.stiffness", fig.stiffness, "N/m");
  add("dem.stiffness_ratio", fig.stiffness_ratio, "");
  add("dem.time_step", fig.time_step, "s");
  add("dem.fill_height", fig.fill_height, "m");
  add("cell.lower_face", fig.lower_face, "m");
  add("cell.vane_count", static_cast<double>(fig.vane_count), "");
  add("cell.vane_height", fig.vane.height, "m");
  add("cell.vane_thickness", fig.vane.thickness, "m");
  add("cell.vane_inner_radius", fig.vane.inner_radius, "m");
  add("cell.vane_tip_radius", fig.vane.tip_radius, "m");
  add("cell.vane_point_length", fig.vane.point_length, "m");
  add("tomogram.nx", static_cast<double>(grid.nx), "");
  add("tomogram.nz", static_cast<double>(grid.nz), "");
  add("tomogram.voxel_size", grid.voxel_size, "m");
  add("tomogram.centre_z", grid.centre_z, "m");
  add("tomogram.particle_diameter", protocol.sample.size.median(), "m");
}

PreparedRun prepare_run(const Protocol& protocol, const Preset& preset, const PrepareOptions& options) {
  PreparedRun run;
  run.timeline = expand_for(protocol, preset);
  run.plan = summarize(protocol, run.timeline, preset, time_compression_for(preset));
  const PlanSummary& plan = run.plan;
  run.cell_params.threads = options.threads;
  run.cell_params.time_compression = plan.compression.factor;
  if (options.initial_packing) {
    const analysis::ParticleTable found = first_tomogram_particles(*options.initial_packing);
    run.packing = place_packing(found, cell_geometry(protocol, plan.scaled), options.packing);
    const InitialPacking& k = *run.packing;
    std::fprintf(stderr,
                 "vmst run: initial packing from %s: %zu particles found, %zu taken, %zu dropped (%zu outside the "
                 "cell, %zu found twice, %zu not fitting); bed shifted %.3g um, overlaps resolved by moves up to %.3g um (%d sweeps, %.2g "
                 "of a diameter left)\n",
                 options.initial_packing->c_str(), k.found, k.taken(), k.dropped(), k.dropped_outside,
                 k.dropped_duplicate, k.dropped_unresolved, k.z_shift * 1e6, k.max_shift * 1e6, k.sweeps, k.max_overlap);
    if (k.taken() == 0) throw SessionError(*options.initial_packing + ": no particle of its first tomogram is inside the cell");
    run.cell = std::make_unique<DemCell>(protocol, plan.scaled, run.cell_params, k.particles);
  } else {
    std::fprintf(stderr, "vmst run: pouring %.0f beads into a %.3f mm cell ...\n", plan.scaled.particles,
                 plan.scaled.cell_diameter * 1e3);
    run.cell = std::make_unique<DemCell>(protocol, plan.scaled, run.cell_params);
  }
  const DemCell& cell = *run.cell;
  run.grid = tomogram_grid(plan.scaled, cell);
  run.scanner = std::make_unique<CtScanner>(cell, run.grid, 50e-6 * plan.scaled.cell_scale, protocol.seed);

  run.config = run_config(plan);
  run.config.controller.cycle = kDemStepsPerCycle * cell.time_step();  // dem's own dt, not the plan's estimate
  run.metadata = session_metadata(protocol, run.timeline, plan, run.config, kVersion);
  SessionMetadata& metadata = run.metadata;
  add_cell_parameters(metadata, protocol, cell.figures(), run.grid);
  auto add = [&](const char* key, double value, const char* unit) { add_parameter(metadata, key, value, unit); };
  if (run.packing) {
    metadata.parameters += "initial_packing.session = " + *options.initial_packing + "\n";
    add("initial_packing.found", static_cast<double>(run.packing->found), "");
    add("initial_packing.taken", static_cast<double>(run.packing->taken()), "");
    add("initial_packing.dropped_outside", static_cast<double>(run.packing->dropped_outside), "");
    add("initial_packing.dropped_duplicate", static_cast<double>(run.packing->dropped_duplicate), "");
    add("initial_packing.dropped_unresolved", static_cast<double>(run.packing->dropped_unresolved), "");
    add("initial_packing.z_shift", run.packing->z_shift, "m");
    add("initial_packing.max_shift", run.packing->max_shift, "m");
  }
  return run;
}

}  // namespace vmst::instrument::join
