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

struct PlanSummary {
  Preset preset;
  ScaledExperiment scaled;
  DemEstimate dem;
  TimeCompression compression;
  std::vector<ActionCost> costs;  // one per timeline action
  double simulated_time = 0, dem_steps = 0, bytes = 0;
  std::int64_t projections = 0;
  double run_time = 0;  // estimated wall time on 2 cores [s]
};

// Throughputs the run-time estimate assumes for a 2-core machine; replaced by measured
// figures once dem/ and xray/ have benchmarks.
inline constexpr double kAssumedParticleStepsPerSecond = 2e6;
inline constexpr double kAssumedVoxelUpdatesPerSecond = 5e8;

// The envelope a run is prepared for: the protocol's `envelope:` where given, else the lowest
// and highest stress of the loads (at least limits.min_stress) and the fastest rotation of the
// timeline's moves.
Envelope run_envelope(const Protocol& protocol, const Timeline& timeline);

PlanSummary summarize(const Protocol& protocol, const Timeline& timeline, const Preset& preset,
                      const TimeCompressionParams& compression = {});

}  // namespace vmst::instrument
