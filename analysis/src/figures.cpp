#include "vmst/analysis/figures.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace vmst::analysis {
namespace {

const cv::Scalar kBlack(0, 0, 0), kGrey(150, 150, 150), kWhite(255, 255, 255);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kScale = 0.5;

// Round tick positions covering [lo, hi] (about n of them).
std::vector<double> ticks(double lo, double hi, int n = 6) {
  if (!(hi > lo)) hi = lo + 1;
  const double raw = (hi - lo) / n, mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double f : {1.0, 2.0, 2.5, 5.0, 10.0})
    if (f * mag >= raw) {
      step = f * mag;
      break;
    }
  std::vector<double> t;
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step)
    t.push_back(std::abs(v) < 1e-12 * step ? 0.0 : v);
  return t;
}

std::string number(double v) {
  char s[32];
  std::snprintf(s, sizeof s, "%.4g", v);
  return s;
}

struct Frame {
  cv::Rect area;  // plot area in pixels
  double x0, x1, y0, y1;
  cv::Point at(double x, double y) const {
    return {area.x + int(std::lround((x - x0) / (x1 - x0) * area.width)),
            area.y + area.height - int(std::lround((y - y0) / (y1 - y0) * area.height))};
  }
};

void text(cv::Mat& img, const std::string& s, cv::Point p, double scale = kScale, int align = 0) {
  int base = 0;
  const cv::Size size = cv::getTextSize(s, kFont, scale, 1, &base);
  if (align == 1) p.x -= size.width / 2;
  if (align == 2) p.x -= size.width;
  cv::putText(img, s, p, kFont, scale, kBlack, 1, cv::LINE_AA);
}

// Axes box, ticks, tick labels, axis labels (y label rotated) and title.
void draw_axes(cv::Mat& img, const Frame& f, const Axes& axes) {
  cv::rectangle(img, f.area, kBlack, 1);
  for (double t : ticks(f.x0, f.x1)) {
    const cv::Point p = f.at(t, f.y0);
    cv::line(img, p, p - cv::Point(0, 6), kBlack);
    text(img, number(t), p + cv::Point(0, 20), kScale, 1);
  }
  for (double t : ticks(f.y0, f.y1)) {
    const cv::Point p = f.at(f.x0, t);
    cv::line(img, p, p + cv::Point(6, 0), kBlack);
    text(img, number(t), p + cv::Point(-8, 5), kScale, 2);
  }
  text(img, axes.x_label, {f.area.x + f.area.width / 2, f.area.y + f.area.height + 45}, 0.6, 1);
  text(img, axes.title, {f.area.x + f.area.width / 2, f.area.y - 15}, 0.7, 1);
  int base = 0;
  const cv::Size size = cv::getTextSize(axes.y_label, kFont, 0.6, 1, &base);
  cv::Mat label(size.height + base + 4, size.width + 4, CV_8UC3, kWhite);
  cv::putText(label, axes.y_label, {2, size.height + 2}, kFont, 0.6, kBlack, 1, cv::LINE_AA);
  cv::rotate(label, label, cv::ROTATE_90_COUNTERCLOCKWISE);
  const int x = 8, y = std::max(0, f.area.y + f.area.height / 2 - label.rows / 2);
  if (y + label.rows <= img.rows) label.copyTo(img(cv::Rect(x, y, label.cols, label.rows)));
}

// Viridis for t in [0, 1]. OpenCV builds its colour map object on every applyColorMap call
// (85 % of a report's CPU when called per pixel), so its 256 entries are looked up once, on
// first use (a function-local static: initialised once, thread-safe, immutable after).
cv::Scalar colour(double t) {
  static const cv::Mat table = [] {
    cv::Mat ramp(1, 256, CV_8UC1), c;
    for (int i = 0; i < 256; ++i) ramp.at<unsigned char>(0, i) = static_cast<unsigned char>(i);
    cv::applyColorMap(ramp, c, cv::COLORMAP_VIRIDIS);
    return c;
  }();
  const int i = static_cast<int>(std::lround(std::clamp(t, 0.0, 1.0) * 255.0));  // as the 8-bit cast rounds
  const cv::Vec3b v = table.at<cv::Vec3b>(0, i);
  return {double(v[0]), double(v[1]), double(v[2])};
}

void colour_bar(cv::Mat& img, cv::Rect bar, double lo, double hi, const std::string& label) {
  for (int r = 0; r < bar.height; ++r)
    cv::line(img, {bar.x, bar.y + r}, {bar.x + bar.width, bar.y + r},
             colour(1.0 - double(r) / (bar.height - 1)));
  cv::rectangle(img, bar, kBlack);
  for (double t : ticks(lo, hi, 5)) {
    const int y = bar.y + bar.height - int(std::lround((t - lo) / (hi - lo) * bar.height));
    cv::line(img, {bar.x + bar.width, y}, {bar.x + bar.width + 5, y}, kBlack);
    text(img, number(t), {bar.x + bar.width + 8, y + 5});
  }
  text(img, label, {bar.x + bar.width / 2, bar.y - 10}, kScale, 1);
}

void save(const std::string& path, const cv::Mat& img) {
  if (!cv::imwrite(path, img)) throw std::runtime_error(path + ": cannot write PNG");
}

void draw_series(cv::Mat& img, const Frame& f, std::span<const Series> series) {
  int legend = 0;
  for (std::size_t s = 0; s < series.size(); ++s) {
    const Series& se = series[s];
    const cv::Scalar c =
        series.size() > 1 ? colour(double(s) / double(series.size() - 1) * 0.9) : cv::Scalar(120, 60, 0);
    std::vector<cv::Point> line;
    for (std::size_t i = 0; i < se.x.size() && i < se.y.size(); ++i) {
      if (!std::isfinite(se.x[i]) || !std::isfinite(se.y[i])) continue;
      const cv::Point p = f.at(se.x[i], se.y[i]);
      if (se.points) {
        cv::circle(img, p, 3, c, cv::FILLED, cv::LINE_AA);
        if (i < se.y_error.size())
          cv::line(img, f.at(se.x[i], se.y[i] - se.y_error[i]), f.at(se.x[i], se.y[i] + se.y_error[i]), c);
      } else {
        line.push_back(p);
      }
    }
    if (line.size() > 1) cv::polylines(img, line, false, c, 2, cv::LINE_AA);
    if (!se.name.empty()) {
      const cv::Point p(f.area.x + 15, f.area.y + 20 + 20 * legend++);  // top left: empty for rising profiles
      cv::line(img, p, p + cv::Point(25, 0), c, 2);
      text(img, se.name, p + cv::Point(32, 5));
    }
  }
}

}  // namespace

void plot_lines(const std::string& path, const Axes& axes, std::span<const Series> series) {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const auto& s : series)
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      x0 = std::min(x0, s.x[i]), x1 = std::max(x1, s.x[i]), y0 = std::min(y0, s.y[i]),
      y1 = std::max(y1, s.y[i]);
    }
  if (x0 > x1) x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  const double py = 0.05 * std::max(1e-300, y1 - y0);
  cv::Mat img(axes.height, axes.width, CV_8UC3, kWhite);
  const Frame f{cv::Rect(90, 50, axes.width - 130, axes.height - 120), x0, x1 > x0 ? x1 : x0 + 1, y0 - py,
                y1 + py};
  draw_axes(img, f, axes);
  draw_series(img, f, series);
  save(path, img);
}

void plot_map(const std::string& path, const Axes& axes, std::span<const double> x, std::span<const double> y,
              std::span<const double> values, const std::string& colour_label,
              std::span<const Series> curves) {
  if (x.size() < 2 || y.size() < 2 || values.size() != x.size() * y.size())
    throw std::invalid_argument("plot_map: need a grid of at least 2 x 2 and one value per cell");
  double lo = 1e300, hi = -1e300;
  for (double v : values)
    if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  if (!(hi > lo)) hi = lo + 1;
  cv::Mat img(axes.height, axes.width, CV_8UC3, kWhite);
  const Frame f{cv::Rect(90, 50, axes.width - 230, axes.height - 120), x.front(), x.back(), y.front(),
                y.back()};
  // Each cell painted as the rectangle between the midpoints to its neighbours.
  auto edge = [](std::span<const double> g, std::size_t i, bool upper) {
    if (upper) return i + 1 < g.size() ? 0.5 * (g[i] + g[i + 1]) : g[i];
    return i > 0 ? 0.5 * (g[i - 1] + g[i]) : g[i];
  };
  for (std::size_t iy = 0; iy < y.size(); ++iy)
    for (std::size_t ix = 0; ix < x.size(); ++ix) {
      const double v = values[iy * x.size() + ix];
      if (!std::isfinite(v)) continue;
      const cv::Point a = f.at(edge(x, ix, false), edge(y, iy, true)),
                      b = f.at(edge(x, ix, true), edge(y, iy, false));
      cv::rectangle(img, a, b, colour((v - lo) / (hi - lo)), cv::FILLED);
    }
  draw_axes(img, f, axes);
  draw_series(img, f, curves);
  colour_bar(img, cv::Rect(axes.width - 100, 80, 22, axes.height - 170), lo, hi, colour_label);
  save(path, img);
}

void plot_slice_values(const std::string& path, const Axes& axes, const Volume& volume,
                       std::span<const std::int32_t> labels, std::size_t k,
                       std::span<const double> value_of_label, const std::string& colour_label) {
  if (k >= volume.dims[2] || labels.size() != volume.size())
    throw std::invalid_argument("plot_slice_values: bad slice or labels");
  const std::size_t nx = volume.dims[0], ny = volume.dims[1];
  double glo = 1e300, ghi = -1e300, lo = 1e300, hi = -1e300;
  for (std::size_t p = k * nx * ny; p < (k + 1) * nx * ny; ++p)
    glo = std::min(glo, double(volume.data[p])), ghi = std::max(ghi, double(volume.data[p]));
  for (double v : value_of_label)
    if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  if (!(hi > lo)) hi = lo + 1;
  cv::Mat slice(int(ny), int(nx), CV_8UC3);
  for (std::size_t j = 0; j < ny; ++j)
    for (std::size_t i = 0; i < nx; ++i) {
      const std::size_t p = volume.index(i, j, k);
      const std::int32_t l = labels[p];
      cv::Scalar c;
      if (l > 0 && std::size_t(l) < value_of_label.size() && std::isfinite(value_of_label[std::size_t(l)])) {
        c = colour((value_of_label[std::size_t(l)] - lo) / (hi - lo));
      } else {
        const double g = 255.0 * (volume.data[p] - glo) / std::max(1e-30, ghi - glo);
        c = cv::Scalar(g, g, g);
      }
      slice.at<cv::Vec3b>(int(ny - 1 - j), int(i)) = cv::Vec3b(
          cv::saturate_cast<uchar>(c[0]), cv::saturate_cast<uchar>(c[1]), cv::saturate_cast<uchar>(c[2]));
    }
  cv::Mat img(axes.height, axes.width, CV_8UC3, kWhite);
  const int side = std::min(axes.width - 230, axes.height - 120);
  const Frame f{cv::Rect(90, 50, side, side), volume.position(0, -0.5) * 1e3,
                volume.position(0, double(nx) - 0.5) * 1e3, volume.position(1, -0.5) * 1e3,
                volume.position(1, double(ny) - 0.5) * 1e3};
  cv::Mat scaled;
  cv::resize(slice, scaled, f.area.size(), 0, 0, cv::INTER_NEAREST);
  scaled.copyTo(img(f.area));
  draw_axes(img, f, axes);
  colour_bar(img, cv::Rect(axes.width - 100, 80, 22, axes.height - 170), lo, hi, colour_label);
  save(path, img);
}

}  // namespace vmst::analysis
