#include "vmst/instrument/report/views.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace vmst::instrument::report {
namespace {

constexpr Rgb kOutline{0.25f, 0.35f, 0.55f};
constexpr Rgb kBandColour{0.9f, 0.1f, 0.1f};

cv::Scalar bgr(const Rgb& c) { return {255.0 * c[2], 255.0 * c[1], 255.0 * c[0]}; }

}  // namespace

std::array<Rgb, 256> viridis_table() {
  cv::Mat ramp(256, 1, CV_8UC1), c;
  for (int i = 0; i < 256; ++i) ramp.at<std::uint8_t>(i) = std::uint8_t(i);
  cv::applyColorMap(ramp, c, cv::COLORMAP_VIRIDIS);  // one call: OpenCV builds its table on each
  std::array<Rgb, 256> table;
  for (int i = 0; i < 256; ++i) {
    const cv::Vec3b v = c.at<cv::Vec3b>(i);
    table[std::size_t(i)] = {float(v[2]) / 255.0f, float(v[1]) / 255.0f, float(v[0]) / 255.0f};
  }
  return table;
}

Rgb displacement_colour(const std::array<Rgb, 256>& table, double t) {
  return table[std::size_t(std::lround(std::clamp(std::isfinite(t) ? t : 0.0, 0.0, 1.0) * 255.0))];
}

ViewScene packing_scene(const analysis::ParticleTable& particles, std::span<const double> displacement,
                        const CellOutline& cell, std::optional<std::array<double, 2>> band, const PackingView& view) {
  if (displacement.size() != particles.size())
    throw std::invalid_argument("packing_scene: one displacement per particle expected (got " +
                                std::to_string(displacement.size()) + " for " + std::to_string(particles.size()) + ")");
  if (!(cell.radius > 0 && cell.z1 > cell.z0)) throw std::invalid_argument("packing_scene: empty cell outline");
  ViewScene out;
  out.camera = frame_cylinder(cell.radius, cell.z0, cell.z1, view.azimuth, view.elevation, view.width, view.height);
  out.max_displacement = view.max_displacement;
  if (!(out.max_displacement > 0))
    for (double d : displacement)
      if (std::isfinite(d)) out.max_displacement = std::max(out.max_displacement, d);
  if (!(out.max_displacement > 0)) out.max_displacement = 1;  // nothing moved: everything at the bottom of the scale

  const auto viridis = viridis_table();
  const double toward[2] = {std::cos(view.azimuth), std::sin(view.azimuth)};
  for (std::size_t i = 0; i < particles.size(); ++i) {
    if (view.cut && particles.x[i] * toward[0] + particles.y[i] * toward[1] > 0) continue;
    const Rgb c = std::isfinite(displacement[i]) ? displacement_colour(viridis, displacement[i] / out.max_displacement)
                                                 : kUntracked;
    out.scene.spheres.add({particles.x[i], particles.y[i], particles.z[i]}, particles.radius[i], c);
  }
  out.scene.lines = cylinder_outline(cell.radius, cell.z0, cell.z1, out.camera, kOutline);
  if (band && std::isfinite((*band)[0]) && (*band)[1] > 0) {
    const double lo = (*band)[0] - 0.5 * (*band)[1], hi = (*band)[0] + 0.5 * (*band)[1];
    // Just outside the wall, so the band tints the particles at the wall instead of cutting them.
    out.scene.bands.push_back({1.01 * cell.radius, std::max(lo, cell.z0), std::min(hi, cell.z1), kBandColour, 0.18f});
    for (double z : {lo, hi})
      if (z > cell.z0 && z < cell.z1) {
        const auto rim = cylinder_outline(1.01 * cell.radius, z, z, out.camera, kBandColour);
        out.scene.lines.insert(out.scene.lines.end(), rim.begin(), rim.end());
      }
  }
  return out;
}

void write_packing_view(const std::string& path, const ViewScene& view, const std::string& title) {
  const Image image = render(view.scene, view.camera);
  const int bar_panel = 130, header = 34;
  cv::Mat canvas(image.height + header, image.width + bar_panel, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.rgb.data()));
  cv::Mat bgr_view;
  cv::cvtColor(rgb, bgr_view, cv::COLOR_RGB2BGR);
  bgr_view.copyTo(canvas(cv::Rect(0, header, image.width, image.height)));
  cv::putText(canvas, title, {10, 24}, cv::FONT_HERSHEY_SIMPLEX, 0.6, {0, 0, 0}, 1, cv::LINE_AA);

  // Colour bar: displacement since the first scan, in um.
  const auto viridis = viridis_table();
  const cv::Rect bar(image.width + 20, header + 40, 22, image.height - 120);
  for (int r = 0; r < bar.height; ++r)
    cv::line(canvas, {bar.x, bar.y + r}, {bar.x + bar.width, bar.y + r},
             bgr(displacement_colour(viridis, 1.0 - double(r) / (bar.height - 1))));
  cv::rectangle(canvas, bar, {0, 0, 0});
  for (int k = 0; k <= 4; ++k) {
    const double value = view.max_displacement * 1e6 * k / 4;
    const int y = bar.y + bar.height - bar.height * k / 4;
    char label[32];
    std::snprintf(label, sizeof label, "%.3g", value);
    cv::line(canvas, {bar.x + bar.width, y}, {bar.x + bar.width + 5, y}, {0, 0, 0});
    cv::putText(canvas, label, {bar.x + bar.width + 8, y + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0}, 1,
                cv::LINE_AA);
  }
  cv::putText(canvas, "|d| [um]", {bar.x - 8, bar.y - 12}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0}, 1, cv::LINE_AA);
  const int legend = bar.y + bar.height + 30;
  cv::rectangle(canvas, {bar.x, legend - 10}, {bar.x + 22, legend}, bgr(kUntracked), cv::FILLED);
  cv::putText(canvas, "untracked", {bar.x + 28, legend}, cv::FONT_HERSHEY_SIMPLEX, 0.4, {0, 0, 0}, 1, cv::LINE_AA);
  cv::rectangle(canvas, {bar.x, legend + 8}, {bar.x + 22, legend + 18}, bgr(kBandColour), cv::FILLED);
  cv::putText(canvas, "band", {bar.x + 28, legend + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.4, {0, 0, 0}, 1, cv::LINE_AA);
  if (!cv::imwrite(path, canvas)) throw std::runtime_error(path + ": cannot write PNG");
}

}  // namespace vmst::instrument::report
