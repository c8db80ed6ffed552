#include "vmst/instrument/report/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "vmst/analysis/figures.h"
#include "vmst/analysis/kinematics.h"
#include "vmst/instrument/join/ct_scanner.h"
#include "vmst/instrument/join/round_trip.h"
#include "vmst/instrument/report/views.h"
#include "vmst/instrument/session.h"

namespace vmst::instrument::report {
namespace {

namespace fs = std::filesystem;
constexpr double kDeg = std::numbers::pi / 180;

// ---- reading what the session and its analysis hold ----

// The tracked particles of every tomogram, as the analysis returned them: tables per frame and
// track ids per row.
struct Frames {
  const std::vector<analysis::ParticleTable>& tables;
  const std::vector<std::vector<std::int64_t>>& track;  // [frame][row]: track id
};

// Links a -> b of the rows that carry the same track.
analysis::Links links_between(const Frames& f, std::size_t a, std::size_t b) {
  std::unordered_map<std::int64_t, std::int64_t> row_of;
  for (std::size_t j = 0; j < f.track[b].size(); ++j)
    if (f.track[b][j] >= 0) row_of[f.track[b][j]] = static_cast<std::int64_t>(j);
  analysis::Links links;
  for (const std::int64_t id : f.track[a]) {
    const auto it = id >= 0 ? row_of.find(id) : row_of.end();
    links.target.push_back(it == row_of.end() ? -1 : it->second);
    links.linked += it != row_of.end();
  }
  return links;
}

// |position now - position at the first scan| per row of frame k; NaN when not tracked since then.
std::vector<double> displacement_since_first(const Frames& f, std::size_t k) {
  const analysis::Links links = links_between(f, k, 0);
  const analysis::ParticleTable &now = f.tables[k], &first = f.tables[0];
  std::vector<double> d(now.size(), std::nan(""));
  for (std::size_t i = 0; i < now.size(); ++i) {
    const std::int64_t j = links.target[i];
    if (j < 0) continue;
    const auto u = static_cast<std::size_t>(j);
    d[i] = std::sqrt(std::pow(now.x[i] - first.x[u], 2) + std::pow(now.y[i] - first.y[u], 2) +
                     std::pow(now.z[i] - first.z[u], 2));
  }
  return d;
}

// ---- figures ----

// Every stride-th sample, so that a plot holds at most `limit` points.
analysis::Series decimated(std::string name, const std::vector<double>& t, const std::vector<double>& v, double t_scale,
                           double v_scale, std::size_t limit = 4000) {
  analysis::Series s{std::move(name), {}, {}, false, {}};
  const std::size_t stride = std::max<std::size_t>(1, t.size() / limit);
  for (std::size_t i = 0; i < t.size(); i += stride) s.x.push_back(t[i] * t_scale), s.y.push_back(v[i] * v_scale);
  return s;
}

// Grid positions in um for plot_map.
std::vector<double> positions_um(const analysis::Volume& v, int axis, std::size_t count, std::size_t stride) {
  std::vector<double> out;
  for (std::size_t i = 0; i < count; i += stride) out.push_back(v.position(axis, double(i)) * 1e6);
  return out;
}

analysis::Axes map_axes(std::string title, std::string x, std::string y, std::size_t nx, std::size_t ny) {
  analysis::Axes axes{std::move(title), std::move(x), std::move(y)};
  // The plot area (the figure less 230 x 120 pixels of margins) keeps the grid's aspect ratio.
  const double area_h = 500, area_w = std::clamp(area_h * double(nx) / double(ny), 300.0, 900.0);
  axes.width = int(area_w) + 230, axes.height = int(area_h) + 120;
  return axes;
}

// The vertical slice through the axis (x-z at y = 0) and a horizontal one at height z.
void plot_slices(const std::string& vertical, const std::string& horizontal, const analysis::Volume& v, double z,
                 std::size_t max_cells) {
  const std::size_t nx = v.dims[0], ny = v.dims[1], nz = v.dims[2];
  const std::size_t stride = std::max<std::size_t>(1, (std::max(nx, nz) + max_cells - 1) / max_cells);
  const std::size_t j = ny / 2;
  std::vector<double> values;
  for (std::size_t k = 0; k < nz; k += stride)
    for (std::size_t i = 0; i < nx; i += stride) values.push_back(v.at(i, j, k));
  const auto xs = positions_um(v, 0, nx, stride), zs = positions_um(v, 2, nz, stride);
  analysis::plot_map(vertical, map_axes("tomogram, vertical slice through the axis", "x [um]", "z [um]", xs.size(), zs.size()),
                     xs, zs, values, "mu [1/m]");
  const double kf = std::clamp((z - v.origin[2]) / v.voxel_size, 0.0, double(nz - 1));
  const auto k = static_cast<std::size_t>(std::lround(kf));
  values.clear();
  for (std::size_t jj = 0; jj < ny; jj += stride)
    for (std::size_t i = 0; i < nx; i += stride) values.push_back(v.at(i, jj, k));
  const auto ys = positions_um(v, 1, ny, stride);
  char title[96];
  std::snprintf(title, sizeof title, "tomogram, horizontal slice at z = %.0f um", v.position(2, double(k)) * 1e6);
  analysis::plot_map(horizontal, map_axes(title, "x [um]", "y [um]", xs.size(), ys.size()), xs, ys, values, "mu [1/m]");
}

// The first projection as -ln of the flat- and dark-corrected transmission (raw counts without flats).
void plot_radiograph(const std::string& path, const ProjectionStack& stack, std::size_t max_cells) {
  const std::size_t frames = stack.dims[0], rows = stack.dims[1], cols = stack.dims[2], pixels = rows * cols;
  std::vector<double> flat(pixels, 0), dark(pixels, 0);
  std::size_t flats = 0, darks = 0, first = frames;
  for (std::size_t f = 0; f < frames; ++f) {
    const std::int32_t key = f < stack.image_key.size() ? stack.image_key[f] : 0;
    if (key == 0 && first == frames) first = f;
    std::vector<double>* sum = key == 1 ? &flat : key == 2 ? &dark : nullptr;
    if (!sum) continue;
    for (std::size_t p = 0; p < pixels; ++p) (*sum)[p] += stack.data[f * pixels + p];
    ++(key == 1 ? flats : darks);
  }
  if (first == frames) throw std::runtime_error("radiograph: the stack holds no projection");
  const std::size_t stride = std::max<std::size_t>(1, (std::max(rows, cols) + max_cells - 1) / max_cells);
  std::vector<double> xs, ys, values;
  for (std::size_t c = 0; c < cols; c += stride) xs.push_back(double(c) * stack.pixel_size * 1e6);
  for (std::size_t r = 0; r < rows; r += stride) ys.push_back(double(r) * stack.pixel_size * 1e6);
  for (std::size_t yi = 0; yi < ys.size(); ++yi)
    for (std::size_t c = 0; c < cols; c += stride) {
      const std::size_t row = rows - 1 - yi * stride;  // row 0 is the top of the image, the plot's y rises
      const std::size_t p = row * cols + c;
      const double counts = stack.data[first * pixels + p];
      const double d = darks ? dark[p] / double(darks) : 0;
      values.push_back(flats ? -std::log(std::max(1e-6, (counts - d) / std::max(1e-6, flat[p] / double(flats) - d)))
                             : counts);
    }
  char title[96];
  std::snprintf(title, sizeof title, "radiograph at %.1f deg", first < stack.rotation_angle.size() ? stack.rotation_angle[first] / kDeg : 0.0);
  analysis::plot_map(path, map_axes(title, "u [um]", "v [um]", xs.size(), ys.size()), xs, ys, values,
                     flats ? "-ln(I/I0)" : "counts");
}

// ---- HTML ----

std::string escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

std::string figure(const std::string& file, const std::string& caption, bool is_view = false) {
  return std::string(is_view ? "<figure class=\"view\">" : "<figure>") + "<img src=\"" + escape(file) + "\" alt=\"" + escape(caption) + "\"><figcaption>" + escape(caption) +
         "</figcaption></figure>\n";
}

const char* kStyle = R"(body{font-family:sans-serif;margin:2em auto;max-width:1400px;color:#222;padding:0 1em}
h1{font-size:1.6em}h2{border-bottom:1px solid #bbb;padding-bottom:.2em;margin-top:2em}
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:.25em .6em;text-align:right}
th{background:#eee}td:first-child,th:first-child{text-align:left}
pre{background:#f6f6f6;padding:.8em;overflow-x:auto;font-size:.85em;max-height:30em}
.figs{display:flex;flex-wrap:wrap;gap:1em;align-items:flex-start}
figure{margin:0;flex:0 1 440px}figure img{width:100%;height:auto;border:1px solid #ddd}
figure.view{flex:0 1 300px}
figcaption{font-size:.85em;color:#555}.note{color:#a40;font-style:italic}
)";

struct StepFigures {
  std::int64_t step = 0;
  double angle = 0, step_angle = 0;
  std::size_t found = 0;
  std::vector<std::string> html;  // figures
  bool has_fit = false;
  analysis::ErfFit fit;
  bool is_band = false;  // the fit is a band in the bed (analysis::is_band_in_bed)
};

}  // namespace

std::vector<std::string> ReportParams::validate() const {
  std::vector<std::string> problems;
  if (view_width < 64 || view_width > 4096) problems.push_back("view_width must be 64 to 4096 pixels");
  if (view_height < 64 || view_height > 4096) problems.push_back("view_height must be 64 to 4096 pixels");
  if (max_map_cells < 16) problems.push_back("max_map_cells must be >= 16");
  return problems;
}

ReportSummary write_report(const std::string& session, const ReportParams& params) {
  if (const auto problems = params.validate(); !problems.empty()) {
    std::string message = "report:";
    for (const auto& p : problems) message += " " + p + ";";
    throw std::invalid_argument(message);
  }
  const SessionInfo info = read_session_info(session);
  join::TomogramGrid grid;
  grid.nx = static_cast<std::int64_t>(info.metadata.required_parameter("tomogram.nx", session));
  grid.nz = static_cast<std::int64_t>(info.metadata.required_parameter("tomogram.nz", session));
  grid.voxel_size = info.metadata.required_parameter("tomogram.voxel_size", session);
  grid.centre_z = info.metadata.required_parameter("tomogram.centre_z", session);
  const double cell_radius = 0.5 * info.metadata.required_parameter("cell.diameter", session);

  std::vector<std::int64_t> tomogram_steps;
  for (const StepSummary& s : info.steps)
    if (!s.tomogram_dims.empty()) tomogram_steps.push_back(s.index);
  if (tomogram_steps.empty()) throw SessionError(session + ": the session holds no tomogram");
  char truth_name[64];
  std::snprintf(truth_name, sizeof truth_name, "truth/step_%04lld.h5", static_cast<long long>(tomogram_steps[0]));
  ReportSummary summary;
  summary.with_truth = params.use_truth && fs::exists(fs::path(info.directory) / truth_name);

  // The analysis, exactly as `vmst analyze` runs it: its figures and its tables are the report's inputs.
  const join::RoundTrip analysis = join::analyze_session(info.directory, summary.with_truth);
  summary.directory = params.output.empty() ? (fs::path(info.directory) / "report").string() : params.output;
  fs::create_directories(summary.directory);
  const std::string out = summary.directory + "/";
  for (const char* name : {"band.png", "density.png"}) {
    fs::copy_file(fs::path(analysis.output_directory) / name, out + name, fs::copy_options::overwrite_existing);
    ++summary.images;
  }
  summary.tomograms = tomogram_steps.size();

  // Tracked particles, their displacement since the first scan and one colour scale for all views.
  const Frames frames{analysis.frames, analysis.tracks.ids};
  std::vector<std::vector<double>> displacement;
  std::vector<double> last;
  for (std::size_t k = 0; k < frames.tables.size(); ++k) displacement.push_back(displacement_since_first(frames, k));
  for (double d : displacement.back())
    if (std::isfinite(d)) last.push_back(d);
  double max_displacement = 0;
  if (!last.empty()) {
    // The 99th percentile: a few mislinked particles must not wash out the scale.
    const auto q = last.begin() + static_cast<std::ptrdiff_t>(0.99 * double(last.size() - 1));
    std::nth_element(last.begin(), q, last.end());
    max_displacement = *q;
  }
  CellOutline cell{cell_radius, 1e300, -1e300};
  for (std::size_t i = 0; i < frames.tables[0].size(); ++i) {
    cell.z0 = std::min(cell.z0, frames.tables[0].z[i] - frames.tables[0].radius[i]);
    cell.z1 = std::max(cell.z1, frames.tables[0].z[i] + frames.tables[0].radius[i]);
  }
  const double half = 0.5 * static_cast<double>(grid.nz) * grid.voxel_size;
  if (!(cell.z1 > cell.z0)) cell.z0 = grid.centre_z - half, cell.z1 = grid.centre_z + half;
  const bool has_band = analysis.band.converged && analysis.band.w_sb > 0;
  const std::optional<std::array<double, 2>> band =
      has_band ? std::optional<std::array<double, 2>>({analysis.band.z_sb, analysis.band.w_sb}) : std::nullopt;
  const double slice_z = has_band ? analysis.band.z_sb : grid.centre_z;
  const auto max_cells = static_cast<std::size_t>(params.max_map_cells);

  // Every step once: the sensor log of all, the images of those with a tomogram.
  std::array<std::vector<double>, kSensorCount> sensor_t, sensor_v;
  std::vector<StepFigures> steps;
  std::size_t frame = 0;
  bool any_radiograph = false;
  for (const StepSummary& s : info.steps) {
    const StepRecord record = read_step(info.directory, s.index);
    for (int k = 0; k < kSensorCount; ++k) {
      const SensorSeries& series = record.sensors[static_cast<std::size_t>(k)];
      sensor_t[k].insert(sensor_t[k].end(), series.time.begin(), series.time.end());
      sensor_v[k].insert(sensor_v[k].end(), series.value.begin(), series.value.end());
    }
    if (!record.tomogram) continue;
    StepFigures f;
    f.step = s.index, f.angle = s.angle, f.found = frames.tables[frame].size();
    char stem[32];
    std::snprintf(stem, sizeof stem, "step_%04lld_", static_cast<long long>(s.index));
    const std::string prefix = stem;

    if (record.projections) {
      plot_radiograph(out + prefix + "radiograph.png", *record.projections, max_cells);
      f.html.push_back(figure(prefix + "radiograph.png", "radiograph, first projection"));
      ++summary.images;
      any_radiograph = true;
    } else {
      f.html.push_back("<p class=\"note\">No radiograph: this session did not keep the projections "
                       "(the protocol's scan did not ask to store them).</p>\n");
    }
    plot_slices(out + prefix + "slice_xz.png", out + prefix + "slice_xy.png", grid.to_analysis(*record.tomogram),
                slice_z, max_cells);
    f.html.push_back(figure(prefix + "slice_xz.png", "reconstructed slice through the axis"));
    f.html.push_back(figure(prefix + "slice_xy.png", has_band ? "reconstructed slice at z_sb" : "reconstructed slice, mid height"));
    summary.images += 2;

    // Velocity profile of this step: tracked pairs from the previous tomogram, eq. 13 fitted.
    if (frame > 0) {
      f.step_angle = s.angle - steps.back().angle;
      const analysis::Links links = links_between(frames, frame - 1, frame);
      const analysis::StepPairs pair{&frames.tables[frame - 1], &frames.tables[frame], &links};
      const double d = 2 * info.metadata.required_parameter("tomogram.particle_diameter", session);
      const analysis::AxisFit axis = analysis::fit_axis(std::span(&pair, 1), d, 0.025 * d);
      const analysis::AngularDisplacement v = analysis::normalized_angular_displacement(
          frames.tables[frame - 1], frames.tables[frame], links, axis, 0, f.step_angle);
      // The fit takes the outer half of the radius, where a turn is the longest arc and the
      // angle is best resolved (near the axis centre noise alone gives |v| >> 1); all are plotted.
      std::vector<double> outer_z, outer_v, outer_weight;
      for (std::size_t i = 0; i < v.z.size(); ++i)
        if (v.r[i] >= 0.5 * cell_radius)
          outer_z.push_back(v.z[i]), outer_v.push_back(v.v[i]), outer_weight.push_back(v.weight[i]);
      if (outer_z.size() >= 10 && std::abs(f.step_angle) > 0) {
        f.fit = analysis::fit_erf(outer_z, outer_v, outer_weight);
        f.has_fit = f.fit.converged;
        const auto [low, high] = std::minmax_element(outer_z.begin(), outer_z.end());
        f.is_band = analysis::is_band_in_bed(f.fit, *low, *high);
        analysis::Series points{"tracked particles, r >= R/2 (fitted)", {}, {}, true, {}};
        analysis::Series inner{"r < R/2", {}, {}, true, {}};
        for (std::size_t i = 0; i < v.z.size(); ++i) {
          analysis::Series& to = v.r[i] >= 0.5 * cell_radius ? points : inner;
          // Inner points far off the scale are left out of the plot so that the profile stays readable.
          if (std::abs(v.v[i]) > 3) continue;
          to.x.push_back(v.z[i] * 1e6), to.y.push_back(v.v[i]);
        }
        analysis::Series curve{"eq. 13 fit", {}, {}, false, {}};
        for (int i = 0; i <= 200; ++i) {
          const double z = cell.z0 + (cell.z1 - cell.z0) * i / 200;
          curve.x.push_back(z * 1e6);
          curve.y.push_back(0.5 + 0.5 * std::erf((z - f.fit.z_sb) / f.fit.w_sb));
        }
        std::vector<analysis::Series> series = {inner, points};
        if (f.has_fit) series.push_back(curve);
        char title[128];
        std::snprintf(title, sizeof title, "velocity profile, step %+.2f deg", f.step_angle / kDeg);
        analysis::plot_lines(out + prefix + "profile.png", {title, "z [um]", "normalized angular displacement [-]"},
                             series);
        f.html.push_back(figure(prefix + "profile.png", "velocity profile with the fitted band"));
        ++summary.images;
      }
    }

    // 3D views: the whole cell and a cut through the axis.
    for (const bool cut : {false, true}) {
      PackingView view;
      view.cut = cut;
      view.max_displacement = max_displacement;
      view.width = params.view_width, view.height = params.view_height;
      const ViewScene scene = packing_scene(frames.tables[frame], displacement[frame], cell, band, view);
      const std::string file = prefix + (cut ? "view_cut.png" : "view.png");
      char title[96];
      std::snprintf(title, sizeof title, "%.2f deg, %s", s.angle / kDeg, cut ? "cut through the axis" : "the cell");
      write_packing_view(out + file, scene, title);
      f.html.push_back(figure(file,
                              cut ? "3D, cut through the axis: displacement since the first scan"
                                  : "3D, the packing in the cell: displacement since the first scan",
                              true));
      ++summary.images;
    }
    steps.push_back(std::move(f));
    ++frame;
  }
  for (const StepFigures& f : steps)
    if (f.step_angle != 0) summary.step_bands.push_back({f.step, f.angle, f.step_angle, f.fit});
  summary.max_displacement = max_displacement;
  if (!any_radiograph) summary.missing.push_back("radiographs (the session kept no projections)");

  // The instrument log over instrument time.
  double t_end = 0;
  for (const auto& t : sensor_t)
    if (!t.empty()) t_end = std::max(t_end, t.back());
  const bool hours = t_end > 3 * 3600;
  const double t_scale = hours ? 1.0 / 3600 : 1.0 / 60;
  const std::string t_label = hours ? "instrument time [h]" : "instrument time [min]";
  struct LogPlot {
    const char* file;
    const char* title;
    const char* y_label;
    double scale;
    std::vector<SensorId> sensors;
  };
  const LogPlot logs[] = {
      {"log_force.png", "normal force", "F [mN]", 1e3, {SensorId::normal_force}},
      {"log_torque.png", "torque", "T [uN m]", 1e6, {SensorId::torque}},
      {"log_position.png", "axial position of the upper piston", "position [um]", 1e6, {SensorId::axial_position}},
      {"log_angles.png", "piston angles", "angle [deg]", 1 / kDeg, {SensorId::upper_angle, SensorId::lower_angle}},
  };
  std::string log_html;
  for (const LogPlot& l : logs) {
    std::vector<analysis::Series> series;
    for (const SensorId id : l.sensors) {
      const auto k = static_cast<std::size_t>(id);
      series.push_back(decimated(sensor_name(id), sensor_t[k], sensor_v[k], t_scale, l.scale));
    }
    analysis::plot_lines(out + l.file, {l.title, t_label, l.y_label}, series);
    log_html += figure(l.file, l.title);
    ++summary.images;
  }

  // The band over the shear angle (the chapter's Fig. 11).
  std::string band_html;
  {
    analysis::Series z_sb{"z_sb", {}, {}, true, {}}, w_sb{"w_sb", {}, {}, true, {}};
    std::string outside;
    for (const StepFigures& f : steps) {
      if (f.has_fit && !f.is_band) {
        char angle[32];
        std::snprintf(angle, sizeof angle, "%s%.2f deg", outside.empty() ? "" : ", ", f.angle / kDeg);
        outside += angle;
      }
      if (!f.is_band) continue;
      z_sb.x.push_back(f.angle / kDeg), z_sb.y.push_back(f.fit.z_sb * 1e6), z_sb.y_error.push_back(f.fit.sigma_z_sb * 1e6);
      w_sb.x.push_back(f.angle / kDeg), w_sb.y.push_back(f.fit.w_sb * 1e6), w_sb.y_error.push_back(f.fit.sigma_w_sb * 1e6);
    }
    if (!z_sb.x.empty()) {
      const analysis::Series series[] = {z_sb, w_sb};
      analysis::plot_lines(out + "band_vs_angle.png", {"shear band over the shear angle", "shear angle [deg]", "[um]"},
                           series);
      band_html += figure("band_vs_angle.png", "z_sb and w_sb per step (one-sigma error bars)" +
                                                   (outside.empty() ? std::string()
                                                                    : "; no band inside the bed, not drawn: " + outside));
      ++summary.images;
    }
  }

  // The page.
  const SessionMetadata& m = info.metadata;
  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>vmst report: " << escape(m.name)
       << "</title>\n<style>" << kStyle << "</style></head><body>\n";
  html << "<h1>vmst session report: " << escape(m.name) << "</h1>\n<table>\n";
  auto row = [&](const std::string& k, const std::string& v) { html << "<tr><th>" << escape(k) << "</th><td>" << escape(v) << "</td></tr>\n"; };
  row("session", fs::absolute(info.directory).string());
  row("protocol file", m.protocol_file);
  row("preset", m.preset);
  row("seed", std::to_string(m.seed));
  row("vmst version", m.vmst_version);
  row("time compression", fmt("%.4g", m.time_compression));
  row("steps / tomograms", std::to_string(info.steps.size()) + " / " + std::to_string(tomogram_steps.size()));
  row("instrument time", fmt("%.2f h", t_end / 3600));
  html << "</table>\n";

  html << "<h2>Protocol</h2>\n<pre>" << escape(m.protocol_text) << "</pre>\n";
  html << "<details><summary>expanded timeline</summary><pre>" << escape(m.protocol_expanded) << "</pre></details>\n";
  html << "<details><summary>every parameter of the run</summary><pre>" << escape(m.parameters) << "</pre></details>\n";

  html << "<h2>Instrument log</h2>\n<div class=\"figs\">\n" << log_html << "</div>\n";
  html << "<table><tr><th>step</th><th>action</th><th>start [min]</th><th>end [min]</th><th>angle [deg]</th>"
          "<th>stress setpoint [kPa]</th><th>tomogram</th></tr>\n";
  for (const StepSummary& s : info.steps)
    html << "<tr><td>" << s.index << "</td><td>" << escape(s.action) << "</td><td>" << fmt("%.1f", s.instrument_start / 60)
         << "</td><td>" << fmt("%.1f", s.instrument_end / 60) << "</td><td>" << fmt("%.3f", s.angle / kDeg) << "</td><td>"
         << fmt("%.3f", s.stress_setpoint / 1e3) << "</td><td>" << (s.tomogram_dims.empty() ? "" : "yes") << "</td></tr>\n";
  html << "</table>\n";

  html << "<h2>Shear band and density</h2>\n";
  if (has_band)
    html << "<p>All linked steps together, eq. 13: z_sb = " << fmt("%.1f", analysis.band.z_sb * 1e6) << " &plusmn; "
         << fmt("%.1f", analysis.band.sigma_z_sb * 1e6) << " um, w_sb = " << fmt("%.1f", analysis.band.w_sb * 1e6)
         << " &plusmn; " << fmt("%.1f", analysis.band.sigma_w_sb * 1e6) << " um (drawn in the 3D views as the red band "
         << "between z_sb &minus; w_sb/2 and z_sb + w_sb/2).</p>\n";
  else
    html << "<p class=\"note\">No shear band could be fitted (fewer than two tomograms, or the fit did not converge).</p>\n";
  html << "<div class=\"figs\">\n" << figure("band.png", "normalized angular displacement, all steps, eq. 13 fit")
       << band_html << figure("density.png", "packing fraction, last tomogram (phi-averaged)") << "</div>\n";
  html << "<table><tr><th>step</th><th>angle [deg]</th><th>step [deg]</th><th>particles</th><th>z_sb [um]</th><th>w_sb [um]</th></tr>\n";
  for (const StepFigures& f : steps)
    html << "<tr><td>" << f.step << "</td><td>" << fmt("%.3f", f.angle / kDeg) << "</td><td>" << fmt("%.3f", f.step_angle / kDeg)
         << "</td><td>" << f.found << "</td><td>" << (f.has_fit ? fmt("%.1f", f.fit.z_sb * 1e6) : "")
         << "</td><td>" << (f.has_fit ? fmt("%.1f", f.fit.w_sb * 1e6) : "") << "</td></tr>\n";
  html << "</table>\n";

  if (summary.with_truth) {
    html << "<h2>Round trip: the analysis against the ground truth</h2>\n<table><tr><th>step</th><th>angle [deg]</th>"
            "<th>found</th><th>recall</th><th>precision</th><th>RMS x / y / z [voxel]</th><th>link efficiency</th>"
            "<th>link purity</th></tr>\n";
    for (const join::StepScore& s : analysis.steps) {
      html << "<tr><td>" << s.step << "</td><td>" << fmt("%.3f", s.angle / kDeg) << "</td><td>" << s.found << "</td><td>"
           << fmt("%.2f %%", 100 * s.detection.recall) << "</td><td>" << fmt("%.2f %%", 100 * s.detection.precision)
           << "</td><td>" << fmt("%.2f", s.rms_voxels[0]) << " / " << fmt("%.2f", s.rms_voxels[1]) << " / "
           << fmt("%.2f", s.rms_voxels[2]) << "</td><td>" << (s.has_link ? fmt("%.2f %%", 100 * s.links.efficiency) : "")
           << "</td><td>" << (s.has_link ? fmt("%.2f %%", 100 * s.links.purity) : "") << "</td></tr>\n";
    }
    html << "</table>\n<table><tr><th>shear band</th><th>z_sb [um]</th><th>w_sb [um]</th></tr>\n<tr><td>from the tomograms</td><td>"
         << fmt("%.1f", analysis.band.z_sb * 1e6) << "</td><td>" << fmt("%.1f", analysis.band.w_sb * 1e6)
         << "</td></tr>\n<tr><td>from the true trajectories</td><td>" << fmt("%.1f", analysis.true_band.z_sb * 1e6)
         << "</td><td>" << fmt("%.1f", analysis.true_band.w_sb * 1e6) << "</td></tr>\n</table>\n";
  }

  html << "<h2>Per tomogram</h2>\n<p>3D views: the particles found in each tomogram, coloured by their "
          "displacement since the first scan (grey: not tracked back to it; one colour scale for all steps), "
          "the capillary outline in blue and the fitted shear band in red.</p>\n";
  for (const StepFigures& f : steps) {
    html << "<h3>Step " << f.step << ": " << fmt("%.3f", f.angle / kDeg) << " deg, " << f.found << " particles";
    if (f.has_fit) html << ", z_sb " << fmt("%.1f", f.fit.z_sb * 1e6) << " um, w_sb " << fmt("%.1f", f.fit.w_sb * 1e6) << " um";
    html << "</h3>\n<div class=\"figs\">\n";
    for (const auto& h : f.html) html << h;
    html << "</div>\n";
  }
  html << "<hr><p style=\"font-size:.8em;color:#777\">written by vmst report; the analysis is the one of "
          "<code>vmst analyze</code> (files in " << escape(analysis.output_directory) << ").</p>\n</body></html>\n";

  summary.index = out + "index.html";
  std::ofstream file(summary.index);
  file << html.str();
  file.close();
  if (!file) throw std::runtime_error(summary.index + ": cannot write");
  return summary;
}

}  // namespace vmst::instrument::report
