#include "vmst/core/h5.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "temp_path.h"

namespace vmst::h5 {
namespace {

std::string temp_file(const std::string& name) {
  return vmst::test_support::temp_path("h5_test_" + name).string();
}

TEST(H5, DatasetsRoundTripWithShapeAndUnits) {
  const std::string file_name = temp_file("roundtrip.h5");
  std::vector<float> volume(4 * 5 * 6);
  for (std::size_t i = 0; i < volume.size(); ++i) volume[i] = 0.5f * static_cast<float>(i);
  {
    File file(file_name, Mode::create_truncate);
    Object entry = file.create_group("entry/sample");
    entry.set_attribute("NX_class", "NXsample");
    entry.write<float>("volume", volume, {4, 5, 6}, {.units = "1/m", .chunk = {1, 5, 6}});
    entry.write_scalar<double>("temperature", 296.5, "K");
    entry.write_string("name", "glass beads");
    std::vector<std::int64_t> ids{7, 3, 9};
    entry.write("id", ids);
  }
  File file(file_name, Mode::read_only);
  Object entry = file.group("entry/sample");
  EXPECT_EQ(entry.attribute_string("NX_class"), "NXsample");
  Array<float> read = entry.read<float>("volume");
  EXPECT_EQ(read.dims, (std::vector<hsize_t>{4, 5, 6}));
  EXPECT_EQ(read.data, volume);
  EXPECT_EQ(entry.dataset("volume").attribute_string("units"), "1/m");
  EXPECT_DOUBLE_EQ(entry.read_scalar<double>("temperature"), 296.5);
  EXPECT_EQ(entry.read_string("name"), "glass beads");
  EXPECT_EQ(entry.read<std::int64_t>("id").data, (std::vector<std::int64_t>{7, 3, 9}));
  EXPECT_TRUE(file.exists("entry/sample/volume"));
  EXPECT_FALSE(file.exists("entry/missing/volume"));
  std::filesystem::remove(file_name);
}

// Frames written one by one into a chunked, compressed dataset read back whole and as row
// blocks that cross chunk boundaries; a block outside the dataset is an error naming it.
TEST(H5, BlocksWriteAndReadPartsOfADataset) {
  const std::string file_name = temp_file("blocks.h5");
  const hsize_t frames = 3, rows = 10, columns = 7;
  auto value = [](hsize_t f, hsize_t r, hsize_t c) { return std::uint16_t(1000 * f + 10 * r + c); };
  {
    File file(file_name, Mode::create_truncate);
    file.create_dataset<std::uint16_t>("data", {frames, rows, columns}, {.units = "counts", .chunk = {1, 4, columns}});
    for (hsize_t f = 0; f < frames; ++f) {
      std::vector<std::uint16_t> frame;
      for (hsize_t r = 0; r < rows; ++r)
        for (hsize_t c = 0; c < columns; ++c) frame.push_back(value(f, r, c));
      file.write_block<std::uint16_t>("data", {f, 0, 0}, {1, rows, columns}, frame);
    }
  }
  File file(file_name, Mode::read_only);
  const Array<std::uint16_t> whole = file.read<std::uint16_t>("data");
  for (hsize_t f = 0; f < frames; ++f)
    for (hsize_t r = 0; r < rows; ++r)
      for (hsize_t c = 0; c < columns; ++c) ASSERT_EQ(whole.data[(f * rows + r) * columns + c], value(f, r, c));
  std::vector<std::uint16_t> block(5 * columns);
  file.read_block<std::uint16_t>("data", {2, 3, 0}, {1, 5, columns}, block);  // rows 3..7: chunks 0, 1
  for (hsize_t r = 0; r < 5; ++r)
    for (hsize_t c = 0; c < columns; ++c) EXPECT_EQ(block[r * columns + c], value(2, 3 + r, c));
  EXPECT_EQ(file.dataset("data").attribute_string("units"), "counts");
  try {
    file.read_block<std::uint16_t>("data", {2, 8, 0}, {1, 5, columns}, block);
    ADD_FAILURE() << "a block past the last row was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("data"), std::string::npos) << e.what();
  }
  std::filesystem::remove(file_name);
}

TEST(H5, LargeDataIsChunkedAndCompressed) {
  const std::string file_name = temp_file("compressed.h5");
  std::vector<std::uint16_t> zeros(256 * 256 * 16, 0);
  {
    File file(file_name, Mode::create_truncate);
    file.write<std::uint16_t>("zeros", zeros, {16, 256, 256});
  }
  // Two MiB of zeros must compress to a small fraction when chunking and deflate are on.
  EXPECT_LT(std::filesystem::file_size(file_name), zeros.size() * sizeof(std::uint16_t) / 20);
  std::filesystem::remove(file_name);
}

TEST(H5, ErrorsNameTheFileAndObject) {
  const std::string file_name = temp_file("errors.h5");
  { File file(file_name, Mode::create_truncate); }
  File file(file_name, Mode::read_only);
  try {
    file.read<double>("entry/none");
    FAIL() << "reading a missing dataset must throw";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find(file_name + ":/entry/none"), std::string::npos) << error.what();
  }
  std::filesystem::remove(file_name);
}

TEST(H5, RejectsAFileThatIsNotHdf5) {
  const std::string file_name = temp_file("not_hdf5.txt");
  std::ofstream(file_name) << "just text\n";
  EXPECT_FALSE(is_hdf5(file_name));
  EXPECT_THROW(File(file_name, Mode::read_only), Error);
  std::filesystem::remove(file_name);
}

TEST(H5, ShapeMismatchIsAnError) {
  const std::string file_name = temp_file("shape.h5");
  File file(file_name, Mode::create_truncate);
  std::vector<double> values(5);
  EXPECT_THROW(file.write<double>("x", values, {2, 3}), Error);
  std::filesystem::remove(file_name);
}

}  // namespace
}  // namespace vmst::h5

namespace vmst::h5 {
namespace {

TEST(H5, ExternalLinksResolveRelativeToTheLinkingFile) {
  const auto dir = vmst::test_support::temp_path("h5_test_links");
  std::filesystem::create_directories(dir / "parts");
  {
    File part((dir / "parts" / "one.h5").string(), Mode::create_truncate);
    part.create_group("step").write_scalar<double>("angle", 0.5, "deg");
    part.close();
    EXPECT_THROW(part.flush(), Error);  // closed: nothing left to flush
  }
  {
    File main((dir / "main.h5").string(), Mode::create_truncate);
    main.link_external("entry/steps/one", "parts/one.h5", "/step");
    main.close();
  }
  // Opened from another working directory: the link is found next to main.h5.
  File main((dir / "main.h5").string(), Mode::read_only);
  EXPECT_TRUE(main.exists("entry/steps/one"));
  EXPECT_DOUBLE_EQ(main.group("entry/steps").group("one").read_scalar<double>("angle"), 0.5);
  EXPECT_EQ(main.group("entry/steps").children(), std::vector<std::string>{"one"});
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace vmst::h5
