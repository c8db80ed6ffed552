// What a protocol will cost under a preset, without running it: `vmst plan`.
// Instrument times come from the protocol alone; particle counts, DEM steps, projections,
// disk space and run time from the preset. DEM-side figures are estimates (dem_estimate.h).
#pragma once

#include <vector>

#include "vmst/instrument/clock.h"
#include "vmst/instrument/dem_estimate.h"
#include "vmst/instrument/plan.h"
#include "vmst/instrument/preset.h"

namespace vmst::instrument {

struct ActionCost {
  double simulated_time = 0;  // DEM time integrated [s] (rests are not integrated)
  double dem_steps = 0;
  std::int64_t projections = 0;  // simulated radiographs
  double bytes = 0;              // written to the session
};

// Throughputs of vmst's own kernels on this 2-core machine, measured by `vmst bench` (the README's
// benchmark table, quieter-machine figures) and recorded here: plan does not time anything itself.
struct Throughput {
  // vmst bench dem: 0.186 us per particle-step on 1 thread, 1.39x on 2 threads.
  double particle_steps_per_second = 7.5e6;
  // vmst bench xray: FDK back-projection 1.0 G voxel updates/s per core, 2.2x on 2 threads.
  double backprojection_updates_per_second = 2.2e9;
  // vmst bench xray: forward projection 24 ms per view of 100 000 beads on 1 thread, ~2x on 2.
  double bead_views_per_second = 8e6;
  // The DEM cell's pour and settle before the protocol starts, in DEM steps (tiny and quick
  // cells: 1.3-2.3e5).
  double preparation_steps = 2.3e5;
};

struct PlanSummary {
  Preset preset;
  ScaledExperiment scaled;
  DemEstimate dem;
  TimeCompression compression;
  std::vector<ActionCost> costs;  // one per timeline action
  double simulated_time = 0, dem_steps = 0, bytes = 0;
  std::int64_t projections = 0;
  Throughput throughput;  // what the run-time estimate used
  double run_time = 0;    // estimated wall time on 2 cores [s]: preparation + DEM + CT
  double run_time_dem = 0, run_time_ct = 0;  // its parts [s] (preparation counted in run_time_dem)
};


// The timeline a run under `preset` executes: expand(protocol) with each set_load's settle time
// cut to the preset's settle_fraction (durations and later start times follow).
Timeline expand_for(const Protocol& protocol, const RunLevers& levers);
inline Timeline expand_for(const Protocol& protocol, const Preset& preset) { return expand_for(protocol, preset.levers); }
// The time compression a run under `preset` uses (its quasi-static bound).
TimeCompressionParams time_compression_for(const Preset& preset);

// The envelope a run is prepared for: the protocol's `envelope:` where given, else the lowest
// and highest stress of the loads (at least limits.min_stress) and the fastest rotation of the
// timeline's moves.
Envelope run_envelope(const Protocol& protocol, const Timeline& timeline);

PlanSummary summarize(const Protocol& protocol, const Timeline& timeline, const Preset& preset,
                      const TimeCompressionParams& compression = {}, const Throughput& throughput = {});

}  // namespace vmst::instrument
