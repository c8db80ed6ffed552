// NXtomo, volume and TIFF round trips.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "vmst/xray/io.h"
#include "vmst/xray/materials.h"
#include "vmst/xray/reconstruct.h"

#include "temp_path.h"

namespace vmst::xray {
namespace {

std::string temp(const std::string& name) {
  return vmst::test_support::temp_path("xray_io_" + name).string();
}

TEST(NXtomo, FramesKeysAndAnglesRoundTrip) {
  CtParams ct;
  ct.scan.beam = Beam::cone;
  ct.scan.detector_columns = 24;
  ct.scan.detector_rows = 16;
  ct.scan.view_count = 6;
  ct.scan.axis_offset = 2 * ct.scan.object_pixel_size();
  ct.detector.flat_count = 3;
  ct.detector.dark_count = 2;
  Scene scene;
  scene.materials.push_back(borosilicate());
  scene.spheres.push_back({0, 0, 0, 5e-6, 0, 0});
  const Radiographs r = acquire(scene, ct);
  const std::string file_name = temp("nxtomo.h5");
  {
    h5::File file(file_name, h5::Mode::create_truncate);
    write_nxtomo(file, "entry", r, ct);
  }
  h5::File file(file_name, h5::Mode::read_only);
  EXPECT_EQ(file.group("entry").read_string("definition"), "NXtomo");
  const auto keys = file.group("entry/instrument/detector").read<std::int32_t>("image_key").data;
  EXPECT_EQ(keys, (std::vector<std::int32_t>{1, 1, 1, 2, 2, 0, 0, 0, 0, 0, 0}));
  const auto data = file.group("entry/data").read<std::uint16_t>("data");  // through the NXdata link
  EXPECT_EQ(data.dims, (std::vector<hsize_t>{11, 8, 12}));  // 2x2 binning
  // Frame 5 is projection 0; its counts are the rounded ADU.
  EXPECT_EQ(data.data[5 * 96 + 70], std::uint16_t(std::lround(r.projections[70])));
  const auto angles = file.group("entry/sample").read<double>("rotation_angle").data;
  EXPECT_DOUBLE_EQ(angles[5 + 3], 180.0);
  EXPECT_EQ(file.dataset("entry/sample/rotation_angle").attribute_string("units"), "degree");
  EXPECT_DOUBLE_EQ(file.group("entry/instrument/detector").read_scalar<double>("x_rotation_axis_pixel_position"),
                   5.5 + 2);
  EXPECT_DOUBLE_EQ(file.group("entry/instrument/source").read_scalar<double>("distance"), -50e-3);
  std::filesystem::remove(file_name);
}

// The streamed path (frames written as acquired, slabs reconstructed from only the rows they
// need, written slab by slab) gives the file and the volume of the in-memory path.
TEST(NXtomo, StreamedScanAndSlabReconstructionMatchTheInMemoryPath) {
  CtParams ct;
  ct.scan.beam = Beam::cone;
  ct.scan.detector_columns = ct.scan.detector_rows = 64;  // 32 x 32 binned
  ct.scan.view_count = 48;
  ct.detector.flat_count = 3;
  ct.detector.dark_count = 2;
  const double pixel = ct.scan.object_pixel_size();
  Scene scene;
  scene.materials.push_back(borosilicate());
  scene.spheres.push_back({1.5 * pixel, -pixel, 2 * pixel, 9 * pixel, 0, 0});
  const std::string file_name = temp("streamed.h5");
  Radiographs r = acquire(scene, ct);
  {
    h5::File file(file_name, h5::Mode::create_truncate);
    acquire_nxtomo(scene, ct, file, "entry");
  }
  // Same frames as the in-memory scan, as stored (uint16).
  for (auto* frames : {&r.flats, &r.darks, &r.projections})
    for (float& c : *frames) c = float(std::clamp(std::lround(c), 0L, 65535L));
  h5::File file(file_name, h5::Mode::read_write);
  const auto data = file.group("entry/instrument/detector").read<std::uint16_t>("data").data;
  const std::size_t frame = 32 * 32;
  ASSERT_EQ(data.size(), frame * (3 + 2 + 48));
  for (std::size_t p = 0; p < frame * 48; ++p) ASSERT_EQ(data[5 * frame + p], std::uint16_t(r.projections[p]));

  const std::vector<float> lines = corrected_line_integrals(r);
  const NxtomoReader reader(file.group("entry"));
  ASSERT_EQ(reader.projection_count(), 48);
  std::vector<float> rows(5 * 32);
  reader.line_integrals(17, 11, 16, rows);
  for (std::size_t q = 0; q < rows.size(); ++q) ASSERT_NEAR(rows[q], lines[17 * frame + 11 * 32 + q], 1e-5);

  ReconParams recon;
  recon.volume = {24, 24, 20, pixel, Vec3::Zero()};
  recon.slab_slices = 6;  // four slabs, the last one short
  const ScanGeometry geometry = make_geometry(ct.scan);
  const std::vector<float> expected = reconstruct_volume(geometry, recon, lines);
  {
    const VolumeWriter writer(file, "volume", recon.volume);
    reconstruct(
        geometry, recon,
        [&](int view, int row_begin, int row_end, std::span<float> out) {
          reader.line_integrals(view, row_begin, row_end, out);
        },
        [&](int z_begin, int z_end, std::span<const float> slab) { writer.write_slab(z_begin, z_end, slab); });
  }
  const std::vector<float> streamed = read_volume(file, "volume");
  ASSERT_EQ(streamed.size(), expected.size());
  double worst = 0, peak = 0;
  for (std::size_t k = 0; k < expected.size(); ++k) {
    worst = std::max(worst, double(std::abs(streamed[k] - expected[k])));
    peak = std::max(peak, double(std::abs(expected[k])));
  }
  EXPECT_GT(peak, 100.0);  // the sphere is there (glass: 220 /m)
  EXPECT_LT(worst, 1e-4 * peak);
  EXPECT_DOUBLE_EQ(file.dataset("volume").attribute_double("voxel_size"), pixel);
  std::filesystem::remove(file_name);
}

// Float32 counts keep what uint16 would clamp: 2e4 photons x 10 ADU per quantum is 2e5 ADU.
TEST(NXtomo, Float32CountsAreTheDetectorsExactlyAboveTheUint16Range) {
  CtParams ct;
  ct.scan.beam = Beam::parallel;
  ct.scan.detector_columns = ct.scan.detector_rows = 32;  // 16 x 16 binned
  ct.scan.view_count = 12;
  ct.detector.photons = 2e4;
  ct.detector.flat_count = 2;
  ct.detector.dark_count = 2;
  Scene scene;
  scene.materials.push_back(borosilicate());
  scene.spheres.push_back({0, 0, 0, 4 * ct.scan.object_pixel_size(), 0, 0});
  const Radiographs r = acquire(scene, ct);
  EXPECT_GT(*std::max_element(r.flats.begin(), r.flats.end()), 65535.0f);
  const std::string file_name = temp("float32.h5");
  {
    h5::File file(file_name, h5::Mode::create_truncate);
    acquire_nxtomo(scene, ct, file, "entry", CountEncoding::float32);
  }
  h5::File file(file_name, h5::Mode::read_only);
  const auto data = file.group("entry/instrument/detector").read<float>("data").data;
  std::vector<float> expected = r.flats;
  expected.insert(expected.end(), r.darks.begin(), r.darks.end());
  expected.insert(expected.end(), r.projections.begin(), r.projections.end());
  EXPECT_EQ(data, expected);
  // The reader's line integrals are corrected_line_integrals', bit for bit.
  const std::vector<float> lines = corrected_line_integrals(r);
  const NxtomoReader reader(file.group("entry"));
  std::vector<float> rows(16 * 16);
  for (int view = 0; view < 12; ++view) {
    reader.line_integrals(view, 0, 16, rows);
    EXPECT_TRUE(std::equal(rows.begin(), rows.end(), lines.begin() + view * rows.size())) << view;
  }
  std::filesystem::remove(file_name);
}

TEST(Volume, Float32IsExactAndUint16KeepsItsScale) {
  const VolumeGeometry g{5, 4, 3, 2.2e-6, Vec3(1e-6, 0, 0)};
  std::vector<float> v(g.voxel_count());
  for (std::size_t k = 0; k < v.size(); ++k) v[k] = 220.0f * std::sin(0.3f * k) - 10;
  const std::string file_name = temp("volume.h5");
  {
    h5::File file(file_name, h5::Mode::create_truncate);
    write_volume(file, "float", v, g);
    write_volume(file, "quantized", v, g, VolumeEncoding::uint16);
  }
  h5::File file(file_name, h5::Mode::read_only);
  EXPECT_EQ(read_volume(file, "float"), v);
  const std::vector<float> q = read_volume(file, "quantized");
  const double step = 440.0 / 65535;
  for (std::size_t k = 0; k < v.size(); ++k) ASSERT_NEAR(q[k], v[k], 0.51 * step + 1e-4);
  EXPECT_EQ(file.dataset("quantized").attribute_string("units"), "1/m");
  EXPECT_DOUBLE_EQ(file.dataset("float").attribute_double("voxel_size"), 2.2e-6);
  std::filesystem::remove(file_name);
}

TEST(Tiff, StackHoldsOneFloatSlicePerFile) {
  const VolumeGeometry g{7, 5, 3, 1e-6, Vec3::Zero()};
  std::vector<float> v(g.voxel_count());
  for (std::size_t k = 0; k < v.size(); ++k) v[k] = 0.5f * k;
  const std::string directory = temp("tiff");
  EXPECT_EQ(write_tiff_stack(directory, "slice", v, g), 3);
  const cv::Mat slice = cv::imread(directory + "/slice_0002.tif", cv::IMREAD_UNCHANGED);
  ASSERT_EQ(slice.type(), CV_32F);
  ASSERT_EQ(slice.rows, 5);
  ASSERT_EQ(slice.cols, 7);
  EXPECT_EQ(slice.at<float>(3, 4), v[2 * 35 + 3 * 7 + 4]);
  std::filesystem::remove_all(directory);
}

}  // namespace
}  // namespace vmst::xray
