// A session on disk as the observables see it: the sensor logs of its shear moves, and its
// tomograms segmented and linked with the settings `vmst analyze` uses (join::session_imaging:
// the capillary's inner radius, the smallest bead of the protocol's size distribution as the
// marker mask, air at 0); small steps linked directly, large ones through the image's local
// shear field. Nothing here reads the truth.
#include <cmath>

#include "vmst/analysis/segment.h"
#include "vmst/analysis/shear.h"
#include "vmst/instrument/diagnose.h"
#include "vmst/instrument/join/round_trip.h"
#include "vmst/instrument/session.h"

namespace vmst::instrument::diagnose {
namespace {

analysis::Trace trace_of(const SensorSeries& series) {
  return {series.time, series.value};
}

}  // namespace

analysis::ObservableParams observable_params(const std::string& session) {
  const SessionInfo info = read_session_info(session);
  const SessionMetadata& m = info.metadata;
  analysis::ObservableParams p;
  p.cell_radius = 0.5 * m.required_parameter("cell.diameter", session);
  p.particle_diameter = m.required_parameter("tomogram.particle_diameter", session);
  // The bed as filled, centred where the tomograms are: the profiles' height range.
  const double centre = m.required_parameter("tomogram.centre_z", session);
  const double fill = m.required_parameter("cell.fill_height", session);
  p.z_low = centre - 0.5 * fill, p.z_high = centre + 0.5 * fill;
  return p;
}

analysis::SessionView read_session_view(const std::string& path, const std::map<std::int64_t, Volume>& tomograms) {
  const SessionInfo info = read_session_info(path);
  // vmst analyze's settings (join::session_imaging); the segmentation itself runs on the volume
  // the view keeps for the grey profiles and the shear field, read once (segment_step would
  // read the step again).
  const join::SessionImaging imaging = join::session_imaging(info, path);
  const double d = imaging.particle_diameter, radius = imaging.cell_radius;
  const analysis::LinkParams link{0.5 * d};

  analysis::SessionView view;
  for (const StepSummary& s : info.steps) {
    if (s.action == "shear") {
      const StepRecord record = read_step(path, s.index);
      analysis::ShearLog move;
      move.step = static_cast<int>(view.shears.size());
      move.to = s.angle;
      move.torque = trace_of(record.sensors[static_cast<int>(SensorId::torque)]);
      move.axial_position = trace_of(record.sensors[static_cast<int>(SensorId::axial_position)]);
      move.upper_angle = trace_of(record.sensors[static_cast<int>(SensorId::upper_angle)]);
      move.lower_angle = trace_of(record.sensors[static_cast<int>(SensorId::lower_angle)]);
      view.shears.push_back(std::move(move));
      continue;
    }
    if (s.tomogram_dims.empty()) continue;
    const auto replaced = tomograms.find(s.index);
    analysis::ScanView scan;
    scan.step = static_cast<int>(view.scans.size());
    scan.angle = s.angle;
    const StepRecord record = read_step(path, s.index);
    scan.tomogram = imaging.grid.to_analysis(replaced != tomograms.end() ? replaced->second : *record.tomogram);
    // The step's own piston faces and vane angles, as vmst analyze segments it.
    scan.particles = analysis::segment(scan.tomogram, join::step_segment_params(imaging, record)).particles;
    scan.shear_before = static_cast<int>(view.shears.size()) - 1;
    if (!view.scans.empty()) {
      const analysis::ScanView& previous = view.scans.back();
      const double step_angle = scan.angle - previous.angle;
      scan.has_links = true;
      if (std::abs(step_angle) <= 1.0 * analysis::kDegree + 1e-12) {
        scan.links = analysis::link_frames(previous.particles, scan.particles, link);
      } else {
        analysis::ShearDeformationParams shear;
        shear.rings = 5;
        shear.axis_x = 0, shear.axis_y = 0;
        shear.radius = radius;
        shear.applied_angle = step_angle;
        shear.z_step = 2;
        const auto field = analysis::local_shear_2d(previous.tomogram, scan.tomogram, shear);
        scan.links = analysis::link_frames(analysis::predict(previous.particles, field), scan.particles, link);
      }
    }
    view.scans.push_back(std::move(scan));
  }
  // Each move starts where the one before it ended.
  for (std::size_t i = 1; i < view.shears.size(); ++i) view.shears[i].from = view.shears[i - 1].to;
  return view;
}

analysis::Observables session_observables(const std::string& session, const analysis::ObservableParams& params,
                                          const std::map<std::int64_t, Volume>& tomograms) {
  return analysis::compute_observables(read_session_view(session, tomograms), params);
}

}  // namespace vmst::instrument::diagnose
