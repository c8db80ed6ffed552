#include "vmst/xray/io.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

namespace vmst::xray {

namespace {
constexpr double kDegree = M_PI / 180;
}

void write_nxtomo(const h5::Object& parent, std::string_view entry_name, const Radiographs& r,
                  const CtParams& params) {
  const ScanParams& scan = params.scan;
  const std::size_t frame = std::size_t(r.rows) * r.columns;
  const std::size_t flats = r.flats.size() / frame, darks = r.darks.size() / frame;
  const std::size_t frames = flats + darks + r.projection_count();
  std::vector<std::uint16_t> data(frames * frame);
  std::vector<std::int32_t> image_key;
  std::vector<double> angle;
  auto append = [&](const std::vector<float>& source, std::size_t count, int key, std::size_t& at) {
    for (std::size_t k = 0; k < count; ++k) {
      for (std::size_t p = 0; p < frame; ++p)
        data[at * frame + p] = std::uint16_t(std::clamp(std::lround(source[k * frame + p]), 0L, 65535L));
      image_key.push_back(key);
      angle.push_back(key == 0 ? r.angles[k] / kDegree : 0.0);
      ++at;
    }
  };
  std::size_t at = 0;
  append(r.flats, flats, 1, at);
  append(r.darks, darks, 2, at);
  append(r.projections, r.projection_count(), 0, at);

  const h5::Object entry = parent.create_group(entry_name);
  entry.set_attribute("NX_class", "NXentry");
  entry.write_string("definition", "NXtomo");
  const h5::Object instrument = entry.create_group("instrument");
  instrument.set_attribute("NX_class", "NXinstrument");
  const h5::Object source = instrument.create_group("source");
  source.set_attribute("NX_class", "NXsource");
  source.write_string("type", "Fixed Tube X-ray");
  source.write_string("probe", "x-ray");
  if (params.beam.spectral == Spectral::polychromatic)
    source.write_scalar("voltage", params.beam.spectrum.tube_voltage_kV * 1e3, "V");
  else
    source.write_scalar("energy", params.beam.effective_energy_keV, "keV");
  const bool is_cone = scan.beam == Beam::cone;
  if (is_cone) {
    source.write_scalar("distance", -scan.source_object_distance, "m");  // NeXus: upstream is negative
    source.write_scalar("source_object_distance", scan.source_object_distance, "m");
  }
  const h5::Object detector = instrument.create_group("detector");
  detector.set_attribute("NX_class", "NXdetector");
  h5::WriteOptions counts;
  counts.units = "counts";
  counts.chunk = {1, hsize_t(r.rows), hsize_t(r.columns)};
  detector.write<std::uint16_t>("data", data, {frames, hsize_t(r.rows), hsize_t(r.columns)}, counts);
  detector.write("image_key", image_key);
  detector.write_scalar("x_pixel_size", scan.pixel_size(), "m");
  detector.write_scalar("y_pixel_size", scan.pixel_size(), "m");
  detector.write_scalar("distance", is_cone ? scan.source_detector_distance - scan.source_object_distance : 0.0, "m");
  detector.write_scalar("x_rotation_axis_pixel_position",
                        0.5 * (r.columns - 1) + scan.axis_offset / scan.object_pixel_size(), "pixel");
  detector.write_scalar("y_rotation_axis_pixel_position", 0.5 * (r.rows - 1), "pixel");
  detector.write_scalar("object_pixel_size", scan.object_pixel_size(), "m");
  detector.write_scalar("binning", std::int32_t(scan.binning));
  const h5::Object sample = entry.create_group("sample");
  sample.set_attribute("NX_class", "NXsample");
  sample.write_string("name", "virtual micro shear tester cell");
  h5::WriteOptions degrees;
  degrees.units = "degree";
  sample.write("rotation_angle", angle, degrees);
  if (!scan.sample_shifts.empty()) {
    std::vector<double> x(frames, 0.0), z(frames, 0.0);
    for (int k = 0; k < r.projection_count(); ++k) {
      x[flats + darks + k] = scan.sample_shifts[k].x();
      z[flats + darks + k] = scan.sample_shifts[k].z();
    }
    h5::WriteOptions metres;
    metres.units = "m";
    sample.write("x_translation", x, metres);
    sample.write("z_translation", z, metres);
  }
  const h5::Object nxdata = entry.create_group("data");
  nxdata.set_attribute("NX_class", "NXdata");
  nxdata.set_attribute("signal", "data");
  nxdata.link("data", detector.path() + "/data");
  nxdata.link("image_key", detector.path() + "/image_key");
  nxdata.link("rotation_angle", sample.path() + "/rotation_angle");
}

void write_volume(const h5::Object& group, std::string_view name, std::span<const float> volume,
                  const VolumeGeometry& g, VolumeEncoding encoding) {
  if (volume.size() != g.voxel_count()) throw std::invalid_argument("write_volume: size does not match the geometry");
  const std::vector<hsize_t> dims{hsize_t(g.nz), hsize_t(g.ny), hsize_t(g.nx)};
  h5::WriteOptions options;
  options.units = "1/m";
  options.chunk = {hsize_t(std::min(g.nz, 32)), hsize_t(std::min(g.ny, 64)), hsize_t(std::min(g.nx, 64))};
  double scale = 1, offset = 0;
  if (encoding == VolumeEncoding::float32) {
    group.write<float>(name, volume, dims, options);
  } else {
    const auto [lo, hi] = std::minmax_element(volume.begin(), volume.end());
    offset = *lo;
    scale = *hi > *lo ? (double(*hi) - *lo) / 65535.0 : 1.0;
    std::vector<std::uint16_t> stored(volume.size());
    for (std::size_t k = 0; k < volume.size(); ++k)
      stored[k] = std::uint16_t(std::clamp(std::lround((volume[k] - offset) / scale), 0L, 65535L));
    group.write<std::uint16_t>(name, stored, dims, options);
  }
  const h5::Object dataset = group.dataset(name);
  dataset.set_attribute("voxel_size", g.voxel_size);
  const Vec3 origin = g.voxel_centre(0, 0, 0);
  const double xyz[3] = {origin.x(), origin.y(), origin.z()};
  dataset.set_attribute("origin", std::span<const double>(xyz, 3));
  if (encoding == VolumeEncoding::uint16) {
    dataset.set_attribute("scale_factor", scale);
    dataset.set_attribute("add_offset", offset);
  }
}

std::vector<float> read_volume(const h5::Object& group, std::string_view name) {
  const h5::Object dataset = group.dataset(name);
  if (!dataset.has_attribute("scale_factor")) return group.read<float>(name).data;
  const double scale = dataset.attribute_double("scale_factor"), offset = dataset.attribute_double("add_offset");
  const h5::Array<std::uint16_t> stored = group.read<std::uint16_t>(name);
  std::vector<float> volume(stored.size());
  for (std::size_t k = 0; k < volume.size(); ++k) volume[k] = float(stored.data[k] * scale + offset);
  return volume;
}

int write_tiff_stack(const std::string& directory, const std::string& prefix, std::span<const float> volume,
                     const VolumeGeometry& g) {
  if (volume.size() != g.voxel_count()) throw std::invalid_argument("write_tiff_stack: size does not match the geometry");
  std::filesystem::create_directories(directory);
  const std::size_t slice = std::size_t(g.nx) * g.ny;
  for (int iz = 0; iz < g.nz; ++iz) {
    // OpenCV wants a non-const pointer; the slice is only read.
    const cv::Mat image(g.ny, g.nx, CV_32F, const_cast<float*>(volume.data() + iz * slice));
    char file[32];
    std::snprintf(file, sizeof file, "_%04d.tif", iz);
    const std::string path = (std::filesystem::path(directory) / (prefix + file)).string();
    if (!cv::imwrite(path, image)) throw std::runtime_error("write_tiff_stack: cannot write " + path);
  }
  return g.nz;
}

}  // namespace vmst::xray
