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

PlanSummary summarize(const Protocol& protocol, const Timeline& timeline, const Preset& preset,
                      const TimeCompressionParams& compression_params) {
  PlanSummary summary;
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
  double ct_voxel_updates = 0;
  for (const PlannedAction& planned : timeline.actions) {
    ActionCost cost;
    const bool is_driven =
        std::holds_alternative<ShearMove>(planned.action) || std::holds_alternative<SetLoad>(planned.action);
    if (is_driven) {
      cost.simulated_time = planned.duration / summary.compression.factor;
      cost.dem_steps = std::ceil(cost.simulated_time / summary.dem.time_step);
    }
    if (const auto* scan = std::get_if<Scan>(&planned.action)) {
      const ScaledExperiment scan_scaled = scale_experiment(protocol, scan->settings, preset);
      cost.projections = scan_scaled.projections;
      cost.bytes += 4 * voxels + kTruthBytesPerParticle * scaled.particles;
      if (scan->settings.keep_projections)
        cost.bytes += 4.0 * static_cast<double>(cost.projections * scaled.voxels_x * scaled.voxels_z);
      // Forward projection (rays through the volume) and back projection, each ~voxels per view.
      ct_voxel_updates += 2 * voxels * static_cast<double>(cost.projections);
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
  summary.run_time = summary.dem_steps * scaled.particles / kAssumedParticleStepsPerSecond +
                     ct_voxel_updates / kAssumedVoxelUpdatesPerSecond;
  return summary;
}

}  // namespace vmst::instrument
