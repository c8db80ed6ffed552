#include "vmst/instrument/join/round_trip.h"

#include <cmath>
#include <filesystem>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "vmst/analysis/density.h"
#include "vmst/analysis/figures.h"
#include "vmst/analysis/io.h"
#include "vmst/analysis/segment.h"
#include "vmst/analysis/shear.h"
#include "vmst/analysis/track.h"
#include "vmst/core/h5.h"
#include "vmst/instrument/join/ct_scanner.h"
#include "vmst/instrument/join/dem_cell.h"
#include "vmst/instrument/protocol.h"
#include "vmst/instrument/session.h"

namespace vmst::instrument::join {
namespace {

// Links of true particles by identity, a -> b.
analysis::Links links_by_id(const analysis::ParticleTable& a, const analysis::ParticleTable& b) {
  std::unordered_map<std::int64_t, std::int64_t> row;
  for (std::size_t j = 0; j < b.size(); ++j) row[b.id[j]] = static_cast<std::int64_t>(j);
  analysis::Links links;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto it = row.find(a.id[i]);
    links.target.push_back(it == row.end() ? -1 : it->second);
    links.linked += it != row.end();
  }
  return links;
}

// The points of eq. 13's fit, pooled over the steps: the beads at least `min_radius` from the
// axis. Nearer, a bead's angular displacement is not its layer's: a centre that moves a fraction
// of a micron turns by a large angle (the tomogram's centre error alone, 0.07 voxel, is a
// normalized displacement of order 1 at r = d/2 on a 0.5 deg step, and the true trajectories
// reach |v| = 12 there), and the few such points pulled the least-squares fit: the round trip
// with pointed vanes fitted 27.9 / 92.3 um from the tomograms against 35.8 / 71.5 um from the
// truth, where the beads from one d out give 30.4 / 82.7 against 27.7 / 83.8 um.
struct Pooled {
  double min_radius = 0;
  std::vector<double> z, v, weight;
  void add(const analysis::AngularDisplacement& d) {
    for (std::size_t i = 0; i < d.z.size(); ++i)
      if (d.r[i] >= min_radius) z.push_back(d.z[i]), v.push_back(d.v[i]), weight.push_back(d.weight[i]);
  }
};

}  // namespace

SessionImaging session_imaging(const SessionInfo& info, const std::string& path) {
  SessionImaging imaging;
  TomogramGrid& grid = imaging.grid;
  grid.nx = static_cast<std::int64_t>(info.metadata.required_parameter("tomogram.nx", path));
  grid.nz = static_cast<std::int64_t>(info.metadata.required_parameter("tomogram.nz", path));
  grid.voxel_size = info.metadata.required_parameter("tomogram.voxel_size", path);
  grid.centre_z = info.metadata.required_parameter("tomogram.centre_z", path);
  imaging.particle_diameter = info.metadata.required_parameter("tomogram.particle_diameter", path);
  imaging.cell_radius = 0.5 * info.metadata.required_parameter("cell.diameter", path);
  const ProtocolResult protocol = parse_protocol(info.metadata.protocol_text, info.metadata.protocol_file);
  if (!protocol.is_valid()) throw SessionError(path + ": the session's protocol does not parse");
  analysis::SegmentParams& seg = imaging.segment;
  seg.particle_diameter = imaging.particle_diameter;
  seg.mask_diameter = dem_sizes(protocol.protocol.sample.size).smallest();
  seg.psf_sigma = 0.8 * grid.voxel_size;     // the detector's blur, one binned pixel a voxel
  seg.container_radius = imaging.cell_radius;  // the capillary's inside; the wall is not sample
  seg.background = 0;                          // tomograms in 1/m: the pores hold air
  // The lower piston's face bounds the sample (the instrument knows where it is; older sessions
  // did not record it): beads resting on the piston keep their grey-weighted centres up.
  if (const auto face = info.metadata.parameter("cell.lower_face")) seg.sample_z_min = *face;
  // The vanes (sessions before session 5 did not record them: flat faces). Their outline came
  // in session 6; before, the scene drew plates from the axis to the wall, the mask's defaults.
  const auto vanes = info.metadata.parameter("cell.vane_count");
  const auto height = info.metadata.parameter("cell.vane_height");
  const auto thickness = info.metadata.parameter("cell.vane_thickness");
  if (vanes && height && thickness && *vanes > 0) {
    seg.vane_count = static_cast<int>(std::lround(*vanes));
    seg.vane_height = *height, seg.vane_thickness = *thickness;
    const auto inner = info.metadata.parameter("cell.vane_inner_radius");
    const auto tip = info.metadata.parameter("cell.vane_tip_radius");
    const auto point = info.metadata.parameter("cell.vane_point_length");
    if (inner && tip && point) seg.vane_inner_radius = *inner, seg.vane_tip_radius = *tip, seg.vane_point_length = *point;
  }
  return imaging;
}

analysis::SegmentParams step_segment_params(const SessionImaging& imaging, const StepRecord& record) {
  analysis::SegmentParams seg = imaging.segment;
  auto scan_start = [&](SensorId id) -> std::optional<double> {
    const SensorSeries& series = record.sensors[static_cast<int>(id)];
    if (series.value.empty()) return std::nullopt;
    double sum = 0;
    std::size_t count = 0;
    for (std::size_t i = 0; i < series.value.size() && series.time[i] <= series.time.front() + 1.0; ++i)
      sum += series.value[i], ++count;
    return sum / static_cast<double>(count);
  };
  const auto gap = scan_start(SensorId::axial_position);
  if (gap && std::isfinite(seg.sample_z_min)) seg.sample_z_max = seg.sample_z_min + *gap;
  if (const auto angle = scan_start(SensorId::lower_angle)) seg.lower_vane_angle = *angle;
  if (const auto angle = scan_start(SensorId::upper_angle)) seg.upper_vane_angle = *angle;
  return seg;
}

analysis::Segmentation segment_step(const SessionImaging& imaging, const std::string& path, std::int64_t index) {
  const StepRecord record = read_step(path, index);
  if (!record.tomogram) throw SessionError(path + ": step " + std::to_string(index) + " holds no tomogram");
  return analysis::segment(imaging.grid.to_analysis(*record.tomogram), step_segment_params(imaging, record));
}

RoundTrip analyze_session(const std::string& path, bool with_truth) {
  const SessionInfo info = read_session_info(path);
  const SessionImaging imaging = session_imaging(info, path);
  const TomogramGrid& grid = imaging.grid;
  const double d = imaging.particle_diameter, radius = imaging.cell_radius;

  RoundTrip result;
  result.output_directory = (std::filesystem::path(info.directory) / "analysis").string();
  std::filesystem::create_directories(result.output_directory);
  const std::string out = result.output_directory + "/";
  analysis::LinkParams link_params{0.5 * d};

  std::vector<analysis::ParticleTable> frames, truths;
  std::vector<analysis::Links> links, true_links;
  std::vector<double> step_angles;
  analysis::Volume previous;
  Pooled pooled{.min_radius = d, .z = {}, .v = {}, .weight = {}},
      pooled_true{.min_radius = d, .z = {}, .v = {}, .weight = {}};
  std::vector<std::int64_t> previous_truth_id;
  double previous_angle = 0;
  for (const StepSummary& s : info.steps) {
    if (s.tomogram_dims.empty()) continue;
    const StepRecord record = read_step(path, s.index);
    analysis::Volume volume = grid.to_analysis(*record.tomogram);
    const analysis::Segmentation seg = analysis::segment(volume, step_segment_params(imaging, record));
    StepScore score;
    score.step = s.index;
    score.angle = s.angle;
    score.found = seg.particles.size();
    char name[64];
    std::snprintf(name, sizeof name, "particles_%04lld.csv", static_cast<long long>(s.index));
    analysis::write_particles_csv(out + name, seg, static_cast<int>(frames.size()));
    std::vector<std::int64_t> truth_id;
    if (with_truth) {
      truths.push_back(read_truth(path, s.index).particles);
      score.detection = analysis::score_detection(truths.back(), seg.particles, 0.5 * d);
      for (int k = 0; k < 3; ++k) score.rms_voxels[k] = score.detection.rms[k] / grid.voxel_size;
      truth_id = score.detection.truth_id;
    }
    if (!frames.empty()) {
      score.has_link = true;
      score.step_angle = s.angle - previous_angle;
      analysis::Links l;
      if (std::abs(score.step_angle) <= 1.0 * analysis::kDegree) {
        l = analysis::link_frames(frames.back(), seg.particles, link_params);
      } else {
        // Large steps: predict where each particle went from the image's local shear field.
        analysis::ShearDeformationParams shear;
        shear.rings = 5;
        shear.axis_x = 0, shear.axis_y = 0;
        shear.radius = radius;
        shear.applied_angle = score.step_angle;
        shear.z_step = 2;
        const auto field = analysis::local_shear_2d(previous, volume, shear);
        l = analysis::link_frames(analysis::predict(frames.back(), field), seg.particles, link_params);
      }
      const analysis::StepPairs pair{&frames.back(), &seg.particles, &l};
      const analysis::AxisFit axis = analysis::fit_axis(std::span(&pair, 1), 2 * d, 0.05 * d);
      pooled.add(analysis::normalized_angular_displacement(frames.back(), seg.particles, l, axis, 0,
                                                           score.step_angle));
      if (with_truth) {
        score.links = analysis::score_links(l, previous_truth_id, truth_id);
        true_links.push_back(links_by_id(truths[truths.size() - 2], truths.back()));
        pooled_true.add(analysis::normalized_angular_displacement(truths[truths.size() - 2], truths.back(),
                                                                  true_links.back(), analysis::AxisFit{}, 0,
                                                                  score.step_angle));
      }
      links.push_back(std::move(l));
    }
    frames.push_back(seg.particles);
    previous = std::move(volume);
    previous_truth_id = std::move(truth_id);
    previous_angle = s.angle;
    result.steps.push_back(std::move(score));
  }
  if (frames.empty()) throw SessionError(path + ": the session holds no tomogram");
  result.tracks = analysis::build_tracks(frames, links);
  analysis::write_tracks_csv(out + "tracks.csv", result.tracks);
  if (!pooled.z.empty()) result.band = analysis::fit_erf(pooled.z, pooled.v, pooled.weight);
  if (!pooled_true.z.empty()) result.true_band = analysis::fit_erf(pooled_true.z, pooled_true.v, pooled_true.weight);

  // Density of the last tomogram's particles, phi-averaged.
  analysis::DensityParams density;
  density.r = analysis::linspace(0, radius, 24);
  const double half = 0.5 * static_cast<double>(grid.nz) * grid.voxel_size;
  density.z = analysis::linspace(grid.centre_z - half, grid.centre_z + half, 40);
  const analysis::DensityField field = analysis::coarse_grain(frames.back(), density);
  {
    h5::File file(out + "analysis.h5", h5::Mode::create_truncate);
    analysis::write_h5(file.create_group("density"), field);
    analysis::ShearBandProfile band;
    band.r = {0.5 * radius};
    band.fit = {result.band};
    analysis::write_h5(file.create_group("shear_band"), band);
  }
  std::vector<double> r_um, z_um;
  for (double r : field.r) r_um.push_back(r * 1e6);
  for (double z : field.z) z_um.push_back(z * 1e6);
  analysis::plot_map(out + "density.png", {"packing fraction, last tomogram", "r [um]", "z [um]"}, r_um, z_um,
                     field.packing, "packing fraction [-]");
  analysis::Series points{"tomograms", {}, {}, true, {}};
  for (std::size_t i = 0; i < pooled.z.size(); ++i) points.x.push_back(pooled.z[i] * 1e6), points.y.push_back(pooled.v[i]);
  analysis::Series curve{"eq. 13 fit", {}, {}, false, {}};
  for (double z : field.z) {
    curve.x.push_back(z * 1e6);
    curve.y.push_back(0.5 + 0.5 * std::erf((z - result.band.z_sb) / result.band.w_sb));
  }
  const analysis::Series series[] = {points, curve};
  analysis::plot_lines(out + "band.png", {"normalized angular displacement", "z [um]", "v [-]"}, series);
  result.frames = std::move(frames);
  result.links = std::move(links);
  return result;
}

}  // namespace vmst::instrument::join
