// The report in a real browser: headless Chromium opens index.html from disk (file://, no
// network), every <img> has loaded (naturalWidth > 0, counted by a script in a copy of the page,
// since the report itself carries no script), and a screenshot is taken and is not blank.
// Its own program (registered in tests/CMakeLists.txt): skipped, with a message, without chromium.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "report_session.h"
#include "vmst/instrument/report/report.h"

// Mesa's OSMesa keeps every framebuffer it made in its own list, for reuse, and never frees it:
// LeakSanitizer (debug builds) reports those few kB at exit. They are the library's, not ours.
extern "C" const char* __lsan_default_suppressions() { return "leak:libOSMesa.so\n"; }

namespace vmst::instrument::report {
namespace {

namespace fs = std::filesystem;

std::string find_chromium() {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "/usr/bin:/bin");
  for (std::string dir; std::getline(dirs, dir, ':');)
    for (const char* name : {"chromium", "chromium-browser", "google-chrome"})
      if (fs::exists(fs::path(dir) / name)) return (fs::path(dir) / name).string();
  return {};
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(ReportBrowser, HeadlessChromiumLoadsEveryImageAndTheScreenshotIsNotBlank) {
  const std::string chromium = find_chromium();
  if (chromium.empty()) GTEST_SKIP() << "chromium is not installed (apt-get install -y chromium): browser test skipped";

  const fs::path dir = fs::temp_directory_path() / ("vmst_report_browser_" + std::to_string(::getpid()));
  testing::write_tiny_session(dir.string());
  ReportParams params;
  params.view_width = 300, params.view_height = 440;
  params.max_map_cells = 48;
  const ReportSummary summary = write_report(dir.string(), params);
  const std::string html = read_text(summary.index);
  std::size_t images = 0;
  for (std::size_t at = html.find("<img "); at != std::string::npos; at = html.find("<img ", at + 1)) ++images;
  ASSERT_GT(images, 10u);

  // A copy of the page with a check that runs once everything has loaded.
  const std::string check = summary.directory + "/browser_check.html";
  {
    std::string page = html;
    const std::string script =
        "<script>window.addEventListener('load',function(){var a=document.images,ok=0,bad=[];"
        "for(var i=0;i<a.length;i++){if(a[i].complete&&a[i].naturalWidth>0)ok++;else bad.push(a[i].src);}"
        "var d=document.createElement('div');d.id='vmst-image-check';"
        "d.textContent='images '+a.length+' loaded '+ok+' failed '+bad.join(' ');document.body.appendChild(d);});"
        "</script>";
    page.insert(page.rfind("</body>"), script);
    std::ofstream(check) << page;
  }
  const fs::path profile = dir / "chromium-profile";
  const std::string common = "'" + chromium + "' --headless --disable-gpu --no-sandbox --no-first-run " +
                             "--user-data-dir='" + profile.string() + "' --virtual-time-budget=10000 ";
  const std::string dom = (dir / "dom.html").string();
  const std::string dump = common + "--dump-dom 'file://" + check + "' > '" + dom + "' 2> '" + (dir / "dump.log").string() + "'";
  ASSERT_EQ(std::system(dump.c_str()), 0) << dump << "\n" << read_text((dir / "dump.log").string());
  const std::string after = read_text(dom);
  const std::regex result("images ([0-9]+) loaded ([0-9]+) failed ([^<]*)<");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(after, m, result)) << "the check did not run; DOM starts:\n" << after.substr(0, 500);
  EXPECT_EQ(std::stoul(m[1]), images);
  EXPECT_EQ(std::stoul(m[2]), images) << "failed to load: " << m[3];

  const std::string shot = (dir / "screenshot.png").string();
  const std::string screenshot = common + "--window-size=1400,4000 --screenshot='" + shot + "' 'file://" +
                                 summary.index + "' > '" + (dir / "shot.log").string() + "' 2>&1";
  ASSERT_EQ(std::system(screenshot.c_str()), 0) << screenshot << "\n" << read_text((dir / "shot.log").string());
  const cv::Mat image = cv::imread(shot);
  ASSERT_FALSE(image.empty()) << "no screenshot at " << shot;
  EXPECT_EQ(image.cols, 1400);
  // Not blank: a good share of the page is not background, in many colours (text, plots, 3D views).
  cv::Mat grey;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  const double inked = double(cv::countNonZero(grey < 240)) / double(grey.total());
  std::set<int> colours;
  for (int r = 0; r < image.rows; r += 3)
    for (int c = 0; c < image.cols; c += 3) {
      const cv::Vec3b v = image.at<cv::Vec3b>(r, c);
      colours.insert((v[0] >> 3) << 10 | (v[1] >> 3) << 5 | (v[2] >> 3));
    }
  std::printf("screenshot %s: %.1f %% inked, %zu colours (5 bits a channel)\n", shot.c_str(), 100 * inked, colours.size());
  // A blank page is one colour and no ink; this one has text, plots, maps and 3D views.
  EXPECT_GT(inked, 0.03);
  EXPECT_GT(colours.size(), 150u);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace vmst::instrument::report
