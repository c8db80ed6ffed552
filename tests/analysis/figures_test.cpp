// Figures: PNGs are written with the requested size, the colour map spans the value range
// (viridis: dark purple at the minimum, yellow at the maximum) and curves are drawn.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <filesystem>

#include "vmst/analysis/figures.h"

#include "temp_path.h"

namespace vmst::analysis {
namespace {

std::string temp(const std::string& name) {
  return vmst::test_support::temp_path("fig_" + name).string();
}

TEST(Figures, MapColoursFollowTheValues) {
  std::vector<double> x{0, 1, 2, 3}, y{0, 1, 2}, v;
  for (std::size_t row = 0; row < y.size(); ++row)
    for (double a : x) v.push_back(a);  // grows left to right
  const std::string path = temp("map.png");
  plot_map(path, Axes{"density", "r [mm]", "z [mm]"}, x, y, v, "n [1/mm^3]");
  const cv::Mat img = cv::imread(path);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 900);
  EXPECT_EQ(img.rows, 620);
  // Plot area spans x 90..760, y 50..550: left edge low (purple-blue), right edge high (yellow).
  const cv::Vec3b left = img.at<cv::Vec3b>(300, 100), right = img.at<cv::Vec3b>(300, 750);
  EXPECT_GT(left[0], left[1]);    // blue > green at the low end
  EXPECT_GT(right[1], right[0]);  // green > blue at the high end
  EXPECT_GT(right[2], 150);       // and red high: yellow
  std::filesystem::remove(path);
}

TEST(Figures, LinePlotDrawsTheSeries) {
  Series s{"fit", {0, 1, 2, 3}, {0, 1, 0, 1}, false, {}};
  const std::string path = temp("lines.png");
  const Series all[] = {s};
  plot_lines(path, Axes{"profile", "z [mm]", "v [-]"}, all);
  const cv::Mat img = cv::imread(path, cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(img.empty());
  int dark = 0;
  for (int r = 60; r < 540; ++r)
    for (int c = 100; c < 760; ++c) dark += img.at<unsigned char>(r, c) < 200;
  EXPECT_GT(dark, 1000);  // the zig-zag line, not an empty frame
  std::filesystem::remove(path);
}

// A curve over a map is drawn where it lies on the grid and nowhere else: its point beyond
// the grid's top would land in the title's room.
TEST(Figures, CurvesOverAMapStayInsideThePlotArea) {
  const std::vector<double> x{0, 1, 2, 3}, y{0, 1, 2}, v(12, 0.5);
  Series band{"band", {1, 2}, {1, 2.1}, true, {}};  // y = 2.1 is above the grid's last row
  const std::string path = temp("map_curve.png");
  const Series curves[] = {band};
  plot_map(path, Axes{"map", "x", "y"}, x, y, v, "v", curves);
  const cv::Mat img = cv::imread(path, cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(img.empty());
  // Plot area y 50..550 spans y = 0..2, so y = 2.1 maps to row 25, 0.05 * 500 px above it,
  // at the column of x = 2 (90 + 2/3 of 670).
  const int column = 90 + 2 * 670 / 3;
  int dark = 0;
  for (int r = 5; r < 48; ++r)
    for (int c = column - 6; c <= column + 6; ++c) dark += img.at<unsigned char>(r, c) < 200;
  EXPECT_EQ(dark, 0);
  // The point at y = 1 is drawn: a black-ringed marker at row 300.
  int ring = 0;
  for (int r = 294; r <= 306; ++r)
    for (int c = 90 + 670 / 3 - 6; c <= 90 + 670 / 3 + 6; ++c) ring += img.at<unsigned char>(r, c) < 40;
  EXPECT_GT(ring, 0);
  std::filesystem::remove(path);
}

// A categorical axis of one column draws its cells whole: the plot area (left margin widened
// for the row names) is painted from edge to edge.
TEST(Figures, ACategoricalMapOfOneColumnFillsThePlotArea) {
  Axes axes{"map", "step", "", 900, 620};
  axes.x_categories = {"step 0"};
  axes.y_categories = {"a long group name", "b", "c"};
  const std::vector<double> x{0}, y{0, 1, 2}, v{0, 1, 2};
  const std::string path = temp("categorical.png");
  plot_map(path, axes, x, y, v, "chi^2");
  const cv::Mat img = cv::imread(path);
  ASSERT_FALSE(img.empty());
  // Plot area x from the margin (> 90: the names) to 760; a cell's colour just inside both ends.
  const auto painted = [&](int column) {
    const cv::Vec3b c = img.at<cv::Vec3b>(300, column);
    return c[0] < 250 || c[1] < 250 || c[2] < 250;
  };
  EXPECT_FALSE(painted(120));  // inside the widened margin: the names' room
  EXPECT_TRUE(painted(755));
  std::filesystem::remove(path);
  axes.x_categories.clear();
  EXPECT_THROW(plot_map(path, axes, x, y, v, "chi^2"), std::invalid_argument);  // 1 column, not categorical
}

// A symmetric log axis shows 1 sigma and 300 sigma both: the small values are not flattened.
TEST(Figures, ASymmetricLogAxisKeepsSmallValuesApartFromZero) {
  const auto rows_spanned = [](bool log_axis) {
    Axes axes{"residuals", "index", "r [-]"};
    axes.y_symmetric_log = log_axis;
    const Series s{"", {0, 1, 2, 3}, {0, 1, -1, 300}, true, {}};
    const std::string path = temp(log_axis ? "symlog.png" : "linear.png");
    const Series all[] = {s};
    plot_lines(path, axes, all);
    const cv::Mat img = cv::imread(path, cv::IMREAD_GRAYSCALE);
    std::filesystem::remove(path);
    // The markers of x = 1 and x = 2 (+-1): their vertical distance in pixels.
    const auto marker_row = [&](int column) {
      for (int r = 55; r < 545; ++r)
        if (img.at<unsigned char>(r, column) < 200) return r;
      return -1;
    };
    const int column_1 = 90 + (770 - 1) / 3, column_2 = 90 + 2 * (770 - 1) / 3;
    return marker_row(column_2) - marker_row(column_1);
  };
  // The plot area is 500 pixels high and spans the data's range plus 5 % each side: +-1 lie
  // 2 / (1.1 * 301) of it apart on a linear axis, 2 log10 2 / (1.1 (log10 301 + log10 2)) on the
  // symmetric log one.
  EXPECT_NEAR(rows_spanned(false), 500 * 2 / (1.1 * 301), 1.5);
  EXPECT_NEAR(rows_spanned(true), 500 * 2 * std::log10(2.0) / (1.1 * (std::log10(301.0) + std::log10(2.0))), 1.5);
}

}  // namespace
}  // namespace vmst::analysis
