#include <gtest/gtest.h>

#include <filesystem>

#include "vmst/core/h5.h"

#include "temp_path.h"

namespace vmst::h5 {
namespace {

TEST(H5Link, HardLinkReadsTheSameDataAndBadTargetsNameTheFile) {
  const std::string file_name = vmst::test_support::temp_path("h5_link_test.h5").string();
  {
    File file(file_name, Mode::create_truncate);
    Object detector = file.create_group("entry/instrument/detector");
    WriteOptions options;
    options.units = "counts";
    detector.write<float>("data", std::vector<float>{1, 2, 3}, options);
    file.create_group("entry/data").link("data", "/entry/instrument/detector/data");
    EXPECT_THROW(file.link("entry/broken", "/entry/missing"), Error);
    try {
      file.link("entry/broken", "/entry/missing");
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(file_name), std::string::npos);
    }
  }
  File file(file_name, Mode::read_only);
  EXPECT_EQ(file.group("entry/data").read<float>("data").data, (std::vector<float>{1, 2, 3}));
  EXPECT_EQ(file.dataset("entry/data/data").attribute_string("units"), "counts");
  std::filesystem::remove(file_name);
}

}  // namespace
}  // namespace vmst::h5
