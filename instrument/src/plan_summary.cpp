#include "vmst/instrument/plan_summary.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace vmst::instrument {
namespace {

constexpr double kSensorBytesPerSecond = kSensorCount * 10.0 * 16;  // 10 Hz, time + value
constexpr double kTruthBytesPerParticle = 6 * 8;                    // id, x, y, z, radius, material
constexpr double kCheckpointBytesPerParticle = 600;                 // state plus ~6 contacts of history

}  // namespace

Envelope run_envelope(const Protocol& protocol, const Timeline& timeline) {
  double fastest = 0, lowest = std::numeric_limits<double>::infinity(), highest = protocol.limits.min_stress;
  for (const PlannedAction& planned : timeline.actions) {
    if (const auto* move = std::get_if<ShearMove>(&planned.action))
      fastest = std::max(fastest, move->angular_velocity);
    if (const auto* load = std::get_if<SetLoad>(&planned.action); load && load->mode == LoadMode::stress) {
      lowest = std::min(lowest, load->target);
      highest = std::max(highest, load->target);
    }
  }
  if (!std::isfinite(lowest)) lowest = protocol.limits.min_stress;
  const Envelope& pinned = protocol.envelope;
  return {pinned.lowest_stress > 0 ? pinned.lowest_stress : lowest,
          pinned.highest_stress > 0 ? pinned.highest_stress : highest,
          pinned.fastest_rotation > 0 ? pinned.fastest_rotation : fastest};
}

Timeline expand_for(const Protocol& protocol, const RunLevers& levers) {
  std::vector<Problem> problems;  // a loaded protocol is valid: none
  Timeline timeline = expand(protocol, problems);
  double shift = 0;
  for (PlannedAction& a : timeline.actions) {
    a.start -= shift;
    if (auto* load = std::get_if<SetLoad>(&a.action)) {
      const double cut = (1 - levers.settle_fraction) * load->settle_time;
      load->settle_time -= cut;
      a.duration -= cut;
      shift += cut;
    }
  }
  timeline.total_time -= shift;
  return timeline;
}

TimeCompressionParams time_compression_for(const Preset& preset) {
  TimeCompressionParams params;
  params.max_inertial_number = preset.levers.max_inertial_number;
  return params;
}

PlanSummary summarize(const Protocol& protocol, const Timeline& timeline, const Preset& preset,
                      const TimeCompressionParams& compression_params, const Throughput& throughput) {
  PlanSummary summary;
  summary.throughput = throughput;
  summary.preset = preset;
  summary.scaled = scale_experiment(protocol, protocol.scan_defaults, preset);

  // The most demanding moment sets the compression: the fastest rotation at the lowest load.
  const Envelope envelope = run_envelope(protocol, timeline);
  const double fastest = envelope.fastest_rotation, lowest = envelope.lowest_stress;
  const Material& material = protocol.sample.material;
  summary.dem = estimate_dem_time_step(material, protocol.sample.size, lowest);
  summary.compression =
      choose_time_compression(compression_params, fastest, 0.5 * summary.scaled.cell_diameter,
                              protocol.sample.size.median(), lowest, material.density);

  const ScaledExperiment& scaled = summary.scaled;
  const double voxels = static_cast<double>(scaled.voxels_x * scaled.voxels_x * scaled.voxels_z);
  double backprojection_updates = 0, bead_views = 0;
  for (const PlannedAction& planned : timeline.actions) {
    ActionCost cost;
    const bool is_driven =
        std::holds_alternative<ShearMove>(planned.action) || std::holds_alternative<SetLoad>(planned.action);
    if (is_driven) {
      cost.simulated_time = planned.duration / summary.compression.factor;
      cost.dem_steps = std::ceil(cost.simulated_time / summary.dem.time_step);
    }
    if (const auto* scan = std::get_if<Scan>(&planned.action); scan && !scan->is_aborted()) {
      const ScaledExperiment scan_scaled = scale_experiment(protocol, scan->settings, preset);
      cost.projections = scan_scaled.projections;
      cost.bytes += 4 * voxels + kTruthBytesPerParticle * scaled.particles;
      if (scan->settings.keep_projections)
        cost.bytes += 4.0 * static_cast<double>(cost.projections * scaled.voxels_x * scaled.voxels_z);
      // Forward projection bead by bead (exact chords), back projection voxel by voxel.
      bead_views += scaled.particles * static_cast<double>(cost.projections);
      backprojection_updates += voxels * static_cast<double>(cost.projections);
    }
    if (std::holds_alternative<Checkpoint>(planned.action))
      cost.bytes += kCheckpointBytesPerParticle * scaled.particles;
    cost.bytes += kSensorBytesPerSecond * planned.duration;
    summary.simulated_time += cost.simulated_time;
    summary.dem_steps += cost.dem_steps;
    summary.projections += cost.projections;
    summary.bytes += cost.bytes;
    summary.costs.push_back(cost);
  }
  summary.run_time_dem =
      (throughput.preparation_steps + summary.dem_steps) * scaled.particles / throughput.particle_steps_per_second;
  summary.run_time_ct = bead_views / throughput.bead_views_per_second +
                        backprojection_updates / throughput.backprojection_updates_per_second;
  summary.run_time = summary.run_time_dem + summary.run_time_ct;
  return summary;
}

}  // namespace vmst::instrument
