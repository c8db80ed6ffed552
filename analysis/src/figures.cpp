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

using Ticks = std::vector<std::pair<double, std::string>>;  // position (axis units), label

Ticks numbered(std::span<const double> at) {
  Ticks t;
  for (double v : at) t.emplace_back(v, number(v));
  return t;
}

Ticks named(std::span<const std::string> names) {
  Ticks t;
  for (std::size_t i = 0; i < names.size(); ++i) t.emplace_back(double(i), names[i]);
  return t;
}

// Text turned a quarter counter-clockwise, its left end (now its bottom) at `bottom_left`.
void vertical_text(cv::Mat& img, const std::string& s, cv::Point bottom_left, double scale) {
  int base = 0;
  const cv::Size size = cv::getTextSize(s, kFont, scale, 1, &base);
  cv::Mat label(size.height + base + 4, size.width + 4, CV_8UC3, kWhite);
  cv::putText(label, s, {2, size.height + 2}, kFont, scale, kBlack, 1, cv::LINE_AA);
  cv::rotate(label, label, cv::ROTATE_90_COUNTERCLOCKWISE);
  const cv::Rect where(bottom_left.x, bottom_left.y - label.rows, label.cols, label.rows);
  if ((where & cv::Rect(0, 0, img.cols, img.rows)) == where) label.copyTo(img(where));
}

// The title broken at spaces into lines that fit the image's width.
std::vector<std::string> title_lines(const std::string& s, int image_width) {
  std::vector<std::string> lines(1);
  int base = 0;
  std::size_t from = 0;
  while (from < s.size()) {
    std::size_t to = s.find(' ', from);
    if (to == std::string::npos) to = s.size();
    const std::string word = s.substr(from, to - from);
    const std::string longer = lines.back().empty() ? word : lines.back() + " " + word;
    if (!lines.back().empty() && cv::getTextSize(longer, kFont, 0.7, 1, &base).width > image_width - 40)
      lines.push_back(word);
    else
      lines.back() = longer;
    from = to + 1;
  }
  return lines;
}

// Space the title's lines take above the plot area (one line: the 50 pixels every figure had).
int title_height(const Axes& axes) { return 50 + 24 * (int(title_lines(axes.title, axes.width).size()) - 1); }

// Axes box, ticks, tick labels, axis labels (y label rotated) and title. Ticks: the given ones,
// else numbers at round positions.
void draw_axes(cv::Mat& img, const Frame& f, const Axes& axes, Ticks x_ticks = {}, Ticks y_ticks = {}) {
  cv::rectangle(img, f.area, kBlack, 1);
  if (x_ticks.empty()) x_ticks = axes.x_categories.empty() ? numbered(ticks(f.x0, f.x1)) : named(axes.x_categories);
  if (y_ticks.empty()) y_ticks = axes.y_categories.empty() ? numbered(ticks(f.y0, f.y1)) : named(axes.y_categories);
  for (const auto& [t, name] : x_ticks) {
    const cv::Point p = f.at(t, f.y0);
    cv::line(img, p, p - cv::Point(0, 6), kBlack);
    text(img, name, p + cv::Point(0, 20), kScale, 1);
  }
  for (const auto& [t, name] : y_ticks) {
    const cv::Point p = f.at(f.x0, t);
    cv::line(img, p, p + cv::Point(6, 0), kBlack);
    text(img, name, p + cv::Point(-8, 5), kScale, 2);
  }
  text(img, axes.x_label, {f.area.x + f.area.width / 2, f.area.y + f.area.height + 45}, 0.6, 1);
  const std::vector<std::string> lines = title_lines(axes.title, img.cols);
  for (std::size_t i = 0; i < lines.size(); ++i)
    text(img, lines[i], {f.area.x + f.area.width / 2, f.area.y - 15 - 24 * int(lines.size() - 1 - i)}, 0.7, 1);
  int base = 0;
  const cv::Size size = cv::getTextSize(axes.y_label, kFont, 0.6, 1, &base);
  vertical_text(img, axes.y_label, {8, std::min(img.rows, f.area.y + f.area.height / 2 + size.width / 2)}, 0.6);
}

// Left margin wide enough for the widest y tick label (90 pixels for numbers).
int left_margin(const Axes& axes) {
  int widest = 0, base = 0;
  for (const std::string& s : axes.y_categories) widest = std::max(widest, cv::getTextSize(s, kFont, kScale, 1, &base).width);
  return std::max(90, widest + 45);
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

// The bar's label sits above it, clear of the plot frame that ends at `frame_right`; a label too
// wide for the margin is broken at its middle space onto two lines.
void colour_bar(cv::Mat& img, cv::Rect bar, int frame_right, double lo, double hi, const std::string& label) {
  for (int r = 0; r < bar.height; ++r)
    cv::line(img, {bar.x, bar.y + r}, {bar.x + bar.width, bar.y + r},
             colour(1.0 - double(r) / (bar.height - 1)));
  cv::rectangle(img, bar, kBlack);
  for (double t : ticks(lo, hi, 5)) {
    const int y = bar.y + bar.height - int(std::lround((t - lo) / (hi - lo) * bar.height));
    cv::line(img, {bar.x + bar.width, y}, {bar.x + bar.width + 5, y}, kBlack);
    text(img, number(t), {bar.x + bar.width + 8, y + 5});
  }
  const int room = img.cols - 4 - (frame_right + 6);
  const auto width = [](const std::string& s) {
    int base = 0;
    return cv::getTextSize(s, kFont, kScale, 1, &base).width;
  };
  std::vector<std::string> lines{label};
  if (width(label) > room) {
    std::size_t cut = std::string::npos;
    for (std::size_t i = label.find(' '); i != std::string::npos; i = label.find(' ', i + 1))
      if (cut == std::string::npos || std::abs(int(i) - int(label.size() / 2)) < std::abs(int(cut) - int(label.size() / 2)))
        cut = i;
    if (cut != std::string::npos) lines = {label.substr(0, cut), label.substr(cut + 1)};
  }
  for (std::size_t k = 0; k < lines.size(); ++k) {
    const int half = width(lines[k]) / 2;
    const int centre = std::clamp(bar.x + bar.width / 2, frame_right + 6 + half, std::max(frame_right + 6 + half, img.cols - 4 - half));
    text(img, lines[k], {centre, bar.y - 10 - 22 * int(lines.size() - 1 - k)}, kScale, 1);
  }
}

void save(const std::string& path, const cv::Mat& img) {
  if (!cv::imwrite(path, img)) throw std::runtime_error(path + ": cannot write PNG");
}

// Over a map the data are clipped to the plot area (curves may reach beyond its grid), drawn in
// colours off its scale, markers with a black ring and lines with a black edge. A line plot's frame
// holds its data, and markers at its edges are drawn whole.
void draw_series(cv::Mat& img, const Frame& f, std::span<const Series> series, Axes::Legend place = Axes::Legend::top_left,
                 bool over_map = false) {
  cv::Mat plot = over_map ? img(f.area) : img;
  const cv::Point origin = over_map ? f.area.tl() : cv::Point(0, 0);
  int legend = 0;
  const auto named_count = static_cast<int>(std::count_if(series.begin(), series.end(), [](const Series& se) { return !se.name.empty(); }));
  for (std::size_t s = 0; s < series.size(); ++s) {
    const Series& se = series[s];
    // Over a map white, red, cyan, magenta (BGR), none of them on the viridis scale.
    static const cv::Scalar kOverMap[] = {kWhite, {40, 40, 230}, {230, 230, 0}, {230, 0, 230}};
    const cv::Scalar c = over_map            ? kOverMap[s % 4]
                         : series.size() > 1 ? colour(double(s) / double(series.size() - 1) * 0.9)
                                             : cv::Scalar(120, 60, 0);
    std::vector<cv::Point> line;
    for (std::size_t i = 0; i < se.x.size() && i < se.y.size(); ++i) {
      if (!std::isfinite(se.x[i]) || !std::isfinite(se.y[i])) continue;
      const cv::Point p = f.at(se.x[i], se.y[i]);
      if (se.points) {
        if (over_map) cv::circle(plot, p - origin, 4, kBlack, cv::FILLED, cv::LINE_AA);
        cv::circle(plot, p - origin, 3, c, cv::FILLED, cv::LINE_AA);
        if (i < se.y_error.size())
          cv::line(plot, f.at(se.x[i], se.y[i] - se.y_error[i]) - origin, f.at(se.x[i], se.y[i] + se.y_error[i]) - origin, c);
      } else {
        line.push_back(p - origin);
      }
    }
    if (line.size() > 1) {
      if (over_map) cv::polylines(plot, line, false, kBlack, 4, cv::LINE_AA);
      cv::polylines(plot, line, false, c, 2, cv::LINE_AA);
    }
    if (!se.name.empty()) {
      // On the right the text ends at the line.
      const int row = legend++;
      const bool right = place != Axes::Legend::top_left;
      const int x = right ? f.area.x + f.area.width - 40 : f.area.x + 15;
      const int y = place == Axes::Legend::bottom_right ? f.area.y + f.area.height - 20 * (named_count - row)
                                                        : f.area.y + 20 + 20 * row;
      const cv::Point p(x, y);
      cv::line(img, p, p + cv::Point(25, 0), c, 2);
      if (right) text(img, se.name, p + cv::Point(-7, 5), kScale, 2);
      else text(img, se.name, p + cv::Point(32, 5));
    }
  }
}

}  // namespace

void plot_lines(const std::string& path, const Axes& axes, std::span<const Series> series) {
  // A symmetric log axis: the data drawn transformed, the ticks at 0, +-1, +-10, ... named in y.
  const auto drawn = [&](double y) { return axes.y_symmetric_log ? std::copysign(std::log10(1 + std::abs(y)), y) : y; };
  std::vector<Series> shown(series.begin(), series.end());
  for (Series& s : shown) {
    for (std::size_t i = 0; i < s.y.size(); ++i) {
      if (i < s.y_error.size() && axes.y_symmetric_log)  // half the transformed bar, drawn about the point
        s.y_error[i] = 0.5 * (drawn(s.y[i] + s.y_error[i]) - drawn(s.y[i] - s.y_error[i]));
      s.y[i] = drawn(s.y[i]);
    }
  }
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const auto& s : shown)
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      x0 = std::min(x0, s.x[i]), x1 = std::max(x1, s.x[i]), y0 = std::min(y0, s.y[i]),
      y1 = std::max(y1, s.y[i]);
    }
  if (x0 > x1) x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  const double py = 0.05 * std::max(1e-300, y1 - y0);
  cv::Mat img(axes.height, axes.width, CV_8UC3, kWhite);
  const int top = title_height(axes);
  const Frame f{cv::Rect(90, top, axes.width - 130, axes.height - 70 - top), x0, x1 > x0 ? x1 : x0 + 1, y0 - py,
                y1 + py};
  Ticks y_ticks;
  if (axes.y_symmetric_log)
    for (double decade = 1; decade < 1e15; decade *= 10)
      for (double v : {-decade, decade})
        if (drawn(v) >= f.y0 && drawn(v) <= f.y1) y_ticks.emplace_back(drawn(v), number(v));
  if (axes.y_symmetric_log && f.y0 <= 0 && f.y1 >= 0) y_ticks.emplace_back(0.0, "0");
  for (const auto& [x, name] : axes.x_marks) {
    cv::line(img, f.at(x, f.y0), f.at(x, f.y1), kGrey, 1);
    vertical_text(img, name, f.at(x, f.y0) + cv::Point(2, -4), 0.45);  // at the bottom: the legend is top left
  }
  draw_axes(img, f, axes, {}, y_ticks);
  draw_series(img, f, shown, axes.legend);
  save(path, img);
}

void plot_map(const std::string& path, const Axes& axes, std::span<const double> x, std::span<const double> y,
              std::span<const double> values, const std::string& colour_label,
              std::span<const Series> curves) {
  const std::size_t least_x = axes.x_categories.empty() ? 2 : 1, least_y = axes.y_categories.empty() ? 2 : 1;
  if (x.size() < least_x || y.size() < least_y || values.size() != x.size() * y.size())
    throw std::invalid_argument("plot_map: need a grid of at least 2 x 2 (1 along a categorical axis) and one value per cell");
  double lo = 1e300, hi = -1e300;
  for (double v : values)
    if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  if (!(hi > lo)) hi = lo + 1;
  cv::Mat img(axes.height, axes.width, CV_8UC3, kWhite);
  // A categorical axis (or any, with whole_cells) shows its first and last cells whole.
  const auto half_cell = [](std::span<const double> g) { return g.size() > 1 ? 0.5 * (g[1] - g[0]) : 0.5; };
  const double px = axes.x_categories.empty() && !axes.whole_cells ? 0 : half_cell(x);
  const double py = axes.y_categories.empty() && !axes.whole_cells ? 0 : half_cell(y);
  const int left = left_margin(axes), top = title_height(axes);
  const Frame f{cv::Rect(left, top, axes.width - 140 - left, axes.height - 70 - top), x.front() - px,
                x.back() + px, y.front() - py, y.back() + py};
  // Each cell painted as the rectangle between the midpoints to its neighbours.
  auto edge = [](std::span<const double> g, std::size_t i, bool upper, double pad) {
    if (upper) return i + 1 < g.size() ? 0.5 * (g[i] + g[i + 1]) : g[i] + pad;
    return i > 0 ? 0.5 * (g[i - 1] + g[i]) : g[i] - pad;
  };
  for (std::size_t iy = 0; iy < y.size(); ++iy)
    for (std::size_t ix = 0; ix < x.size(); ++ix) {
      const double v = values[iy * x.size() + ix];
      if (!std::isfinite(v)) continue;
      const cv::Point a = f.at(edge(x, ix, false, px), edge(y, iy, true, py)),
                      b = f.at(edge(x, ix, true, px), edge(y, iy, false, py));
      cv::rectangle(img, a, b, colour((v - lo) / (hi - lo)), cv::FILLED);
    }
  draw_axes(img, f, axes);
  draw_series(img, f, curves, Axes::Legend::top_left, true);
  colour_bar(img, cv::Rect(axes.width - 100, top + 30, 22, axes.height - 120 - top), f.area.br().x, lo, hi, colour_label);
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
  colour_bar(img, cv::Rect(axes.width - 100, 80, 22, axes.height - 170), f.area.br().x, lo, hi, colour_label);
  save(path, img);
}

}  // namespace vmst::analysis
