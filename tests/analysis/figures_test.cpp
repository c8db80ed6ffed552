// Figures: PNGs are written with the requested size, the colour map spans the value range
// (viridis: dark purple at the minimum, yellow at the maximum) and curves are drawn.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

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

}  // namespace
}  // namespace vmst::analysis
