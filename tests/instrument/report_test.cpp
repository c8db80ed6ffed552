// vmst report on a tiny synthetic session: every figure the page names is a readable PNG, the
// per-step band fits recover the band the beads were sheared through, the round-trip table is
// there with the truth and absent without it, a radiograph is shown where projections were kept
// and its absence said elsewhere; the 3D views show displacement colours above the band of a
// sheared sample and none in an unsheared one, and particles only where the cell is.
#include "vmst/instrument/report/report.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <regex>
#include <sstream>

#include "report_session.h"
#include "vmst/instrument/report/views.h"
#include "vmst/instrument/session.h"

namespace vmst::instrument::report {
namespace {

namespace fs = std::filesystem;

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> image_sources(const std::string& html) {
  std::vector<std::string> out;
  const std::regex img("<img src=\"([^\"]+)\"");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), img); it != std::sregex_iterator(); ++it)
    out.push_back((*it)[1]);
  return out;
}

class ReportOnTinySession : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = (fs::temp_directory_path() / ("vmst_report_test_" + std::to_string(::getpid()))).string();
    testing::write_tiny_session(dir_);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static std::string dir_;
};
std::string ReportOnTinySession::dir_;

TEST_F(ReportOnTinySession, EveryImageIsAReadablePngAndTheBandIsRecovered) {
  ReportParams params;
  params.view_width = 240, params.view_height = 340;  // small figures: the time goes into drawing them
  params.max_map_cells = 40;
  const ReportSummary summary = write_report(dir_, params);
  EXPECT_EQ(summary.directory, dir_ + "/report");
  EXPECT_EQ(summary.tomograms, 3u);
  EXPECT_TRUE(summary.with_truth);
  const std::string html = read_text(summary.index);
  const auto sources = image_sources(html);
  // 4 log plots, band, band over angle, density; per scan 2 slices, 2 views; 2 profiles; 1 radiograph.
  EXPECT_EQ(sources.size(), 4u + 3 + 3 * 4 + 2 + 1);
  EXPECT_EQ(sources.size(), summary.images);
  for (const auto& s : sources) {
    SCOPED_TRACE(s);
    EXPECT_EQ(s.find('/'), std::string::npos) << "images are files in the report folder";
    const cv::Mat image = cv::imread(summary.directory + "/" + s);
    ASSERT_FALSE(image.empty());
    EXPECT_GT(image.cols, 100);
    EXPECT_GT(image.rows, 100);
  }
  EXPECT_EQ(html.find("http://"), std::string::npos) << "offline: nothing fetched";
  EXPECT_EQ(html.find("https://"), std::string::npos);
  EXPECT_NE(html.find("Round trip"), std::string::npos);
  EXPECT_NE(html.find("step_0001_radiograph.png"), std::string::npos);
  EXPECT_NE(html.find("No radiograph"), std::string::npos);  // the later scans kept no projections
  EXPECT_NE(html.find("set_load: {mode: stress, target: 0.5 kPa,"), std::string::npos);

  // The beads turned by angle * v(z) with v the erf of z_sb = 30, w_sb = 14 voxels of the bed,
  // which sits centred on the tomogram: z_sb at centre_z.
  const testing::TinySession t;
  ASSERT_EQ(summary.step_bands.size(), 2u);
  for (const auto& b : summary.step_bands) {
    SCOPED_TRACE("step " + std::to_string(b.step));
    ASSERT_TRUE(b.fit.converged);
    EXPECT_NEAR(b.step_angle, t.step_deg * std::numbers::pi / 180, 1e-12);
    EXPECT_NEAR(b.fit.z_sb, t.centre_z, 0.5 * t.d * t.voxel);
    EXPECT_NEAR(b.fit.w_sb, t.w_sb * t.voxel, 0.25 * t.w_sb * t.voxel);
  }
  // The colour scale: the 99th percentile of the displacement since the first scan, at least the
  // outer beads' arc above the band at 2 deg; above it by no more than the centre jitter of the
  // segmentation of these touching 10-voxel beads (a few interior beads move 1-3 voxels between
  // frames), far below what composing the wrong frames would give (tens of voxels).
  EXPECT_GT(summary.max_displacement, 0.6 * (t.radius - 0.5 * t.d) * t.voxel * 2 * std::numbers::pi / 180);
  EXPECT_LT(summary.max_displacement, 3 * t.voxel);
}

TEST_F(ReportOnTinySession, WithoutTruthThereIsNoScoreTableAndOutputGoesWhereAsked) {
  ReportParams params;
  params.use_truth = false;
  params.view_width = 160, params.view_height = 220;
  params.max_map_cells = 24;
  params.output = dir_ + "/elsewhere";
  const ReportSummary summary = write_report(dir_, params);
  EXPECT_FALSE(summary.with_truth);
  EXPECT_EQ(summary.index, dir_ + "/elsewhere/index.html");
  EXPECT_EQ(read_text(summary.index).find("Round trip"), std::string::npos);
}

TEST(Report, RefusesWhatIsNotASessionAndBadParameters) {
  const std::string dir = (fs::temp_directory_path() / ("vmst_report_empty_" + std::to_string(::getpid()))).string();
  fs::create_directories(dir);
  EXPECT_THROW(write_report(dir), SessionError);
  fs::remove_all(dir);
  ReportParams params;
  params.view_width = 10;
  params.view_height = 100000;
  params.max_map_cells = 0;
  EXPECT_EQ(params.validate().size(), 3u);
  EXPECT_THROW(write_report("/nonexistent", params), std::invalid_argument);
}

// The chapter's Fig. 5 in 3D: beads of a sheared sample are coloured by their displacement, so
// the view of a sample turned above a band is bright (high displacement) in its upper part and
// dark below, and an unsheared sample is dark everywhere; every coloured pixel lies within the
// projection of the cell.
struct ViewStats {
  double bright_top = 0, bright_bottom = 0;  // fraction of particle pixels with high displacement colour
  std::size_t outside = 0;                   // non-background pixels outside the cell's projected box
  std::size_t particle_pixels = 0;
};

ViewStats view_stats(bool sheared) {
  namespace syn = analysis::synthetic;
  const double voxel = 2.2e-6, radius = 40, height = 100, d = 10;
  const auto bed = syn::pack_cylinder(radius, height, d, 0.45, 5);
  syn::Torsion torsion;
  torsion.dtheta = sheared ? 10 * std::numbers::pi / 180 : 0, torsion.z_sb = 50, torsion.w_sb = 8;
  analysis::ParticleTable now;
  std::vector<double> displacement;
  for (std::size_t i = 0; i < bed.size(); ++i) {
    const auto q = torsion.apply(bed[i].x, bed[i].y, bed[i].z);
    now.id.push_back(std::int64_t(i));
    now.x.push_back(q[0] * voxel), now.y.push_back(q[1] * voxel), now.z.push_back(q[2] * voxel);
    now.radius.push_back(bed[i].r * voxel), now.material.push_back(0);
    displacement.push_back(std::hypot(q[0] - bed[i].x, q[1] - bed[i].y, q[2] - bed[i].z) * voxel);
  }
  const CellOutline cell{radius * voxel, 0, height * voxel};
  PackingView view;
  view.width = 240, view.height = 320;
  view.max_displacement = 2 * std::sin(5 * std::numbers::pi / 180) * radius * voxel;  // the same scale for both
  const ViewScene scene = packing_scene(now, displacement, cell, std::nullopt, view);
  EXPECT_EQ(scene.scene.spheres.size(), bed.size());
  const Image image = render(scene.scene, scene.camera);

  // The cell's projected box and the rows of the band's centre line at the front of the cell.
  double lo_c = 1e9, hi_c = -1e9, lo_r = 1e9, hi_r = -1e9;
  for (int k = 0; k < 128; ++k)
    for (double z : {cell.z0, cell.z1}) {
      const double phi = 2 * std::numbers::pi * k / 128;
      const ImagePoint p = project(scene.camera, {cell.radius * std::cos(phi), cell.radius * std::sin(phi), z});
      lo_c = std::min(lo_c, p.column), hi_c = std::max(hi_c, p.column), lo_r = std::min(lo_r, p.row),
      hi_r = std::max(hi_r, p.row);
    }
  const Vec3 front{cell.radius * std::cos(view.azimuth), cell.radius * std::sin(view.azimuth), 0};
  const double band_row = project(scene.camera, {front[0], front[1], 50 * voxel}).row;
  const double top_row = project(scene.camera, {front[0], front[1], 80 * voxel}).row;
  const double bottom_row = project(scene.camera, {front[0], front[1], 20 * voxel}).row;
  EXPECT_LT(top_row, band_row);
  EXPECT_GT(bottom_row, band_row);

  ViewStats s;
  std::size_t top = 0, bottom = 0;
  for (int row = 0; row < image.height; ++row)
    for (int col = 0; col < image.width; ++col) {
      const auto p = image.at(col, row);
      if (p[0] == 255 && p[1] == 255 && p[2] == 255) continue;
      if (col < lo_c - 2 || col > hi_c + 2 || row < lo_r - 2 || row > hi_r + 2) ++s.outside;
      const bool outline = p[2] > p[0] + 40 && p[2] > p[1] + 20 && p[0] < 120;  // the blue capillary lines
      if (outline) continue;
      ++s.particle_pixels;
      // Viridis above ~0.55 (green to yellow); white specular highlights are not counted.
      const bool bright = p[1] > 150 && p[1] > p[2] + 40;
      if (row < top_row) ++top, s.bright_top += bright;
      if (row > bottom_row) ++bottom, s.bright_bottom += bright;
    }
  s.bright_top /= std::max<std::size_t>(1, top);
  s.bright_bottom /= std::max<std::size_t>(1, bottom);
  return s;
}

TEST(ReportViews, ShearedSampleIsColouredAboveTheBandUnshearedIsNot) {
  const ViewStats sheared = view_stats(true), still = view_stats(false);
  std::printf("bright fraction: sheared top %.3f bottom %.3f; unsheared top %.3f bottom %.3f\n", sheared.bright_top,
              sheared.bright_bottom, still.bright_top, still.bright_bottom);
  EXPECT_GT(sheared.particle_pixels, 5000u);
  EXPECT_GT(sheared.bright_top, 0.4);
  EXPECT_LT(sheared.bright_bottom, 0.05);
  EXPECT_LT(still.bright_top, 0.01);
  EXPECT_LT(still.bright_bottom, 0.01);
  EXPECT_EQ(sheared.outside, 0u);
  EXPECT_EQ(still.outside, 0u);
}

TEST(ReportViews, CutViewKeepsOnlyTheFarHalfAndBandIsDrawn) {
  analysis::ParticleTable t;
  for (int i = 0; i < 2; ++i) {
    t.id.push_back(i), t.x.push_back(i == 0 ? -1e-5 : 1e-5), t.y.push_back(0), t.z.push_back(5e-5);
    t.radius.push_back(5e-6), t.material.push_back(0);
  }
  PackingView view;
  view.azimuth = 0;  // the camera on +x: the cut keeps x < 0
  view.cut = true;
  const std::vector<double> displacement = {1e-6, std::nan("")};
  const ViewScene s = packing_scene(t, displacement, {4e-5, 0, 1e-4}, std::array<double, 2>{5e-5, 2e-5}, view);
  ASSERT_EQ(s.scene.spheres.size(), 1u);
  EXPECT_DOUBLE_EQ(s.scene.spheres.x[0], -1e-5);
  ASSERT_EQ(s.scene.bands.size(), 1u);
  EXPECT_DOUBLE_EQ(s.scene.bands[0].z0, 4e-5);
  EXPECT_DOUBLE_EQ(s.scene.bands[0].z1, 6e-5);
  view.cut = false;
  const ViewScene all = packing_scene(t, displacement, {4e-5, 0, 1e-4}, std::nullopt, view);
  ASSERT_EQ(all.scene.spheres.size(), 2u);
  EXPECT_EQ(all.scene.spheres.colour[1], kUntracked);
  EXPECT_TRUE(all.scene.bands.empty());
  EXPECT_THROW(packing_scene(t, std::vector<double>{1.0}, {4e-5, 0, 1e-4}, std::nullopt, view), std::invalid_argument);
}

}  // namespace
}  // namespace vmst::instrument::report
