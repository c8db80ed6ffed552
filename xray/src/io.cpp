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

NxtomoWriter::NxtomoWriter(const h5::Object& parent, std::string_view entry_name, const CtParams& params,
                           CountEncoding encoding)
    : rows_(params.scan.rows()),
      columns_(params.scan.columns()),
      flat_count_(params.detector.flat_count),
      dark_count_(params.detector.dark_count),
      view_count_(params.scan.view_count),
      encoding_(encoding),
      detector_(parent.create_group(std::string(entry_name) + "/instrument/detector")),
      buffer_(encoding == CountEncoding::uint16 ? std::size_t(rows_) * columns_ : 0) {
  const ScanParams& scan = params.scan;
  const std::size_t flats = flat_count_, darks = dark_count_;
  const std::size_t frames = flats + darks + view_count_;
  const ScanGeometry geometry = make_geometry(scan);
  std::vector<std::int32_t> image_key(flats, 1);
  image_key.resize(flats + darks, 2);
  image_key.resize(frames, 0);
  std::vector<double> angle(flats + darks, 0.0);
  for (const View& view : geometry.views) angle.push_back(view.angle / kDegree);

  const h5::Object entry = parent.group(entry_name);
  entry.set_attribute("NX_class", "NXentry");
  entry.write_string("definition", "NXtomo");
  const h5::Object instrument = entry.group("instrument");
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
  const h5::Object& detector = detector_;
  detector.set_attribute("NX_class", "NXdetector");
  // Chunks of 16 rows: a reconstruction slab reads only the chunks of the rows it needs.
  h5::WriteOptions counts;
  counts.units = "counts";
  counts.chunk = {1, hsize_t(std::min(rows_, kChunkRows)), hsize_t(columns_)};
  if (encoding_ == CountEncoding::float32)
    detector.create_dataset<float>("data", {frames, hsize_t(rows_), hsize_t(columns_)}, counts);
  else
    detector.create_dataset<std::uint16_t>("data", {frames, hsize_t(rows_), hsize_t(columns_)}, counts);
  detector.write("image_key", image_key);
  detector.write_scalar("x_pixel_size", scan.pixel_size(), "m");
  detector.write_scalar("y_pixel_size", scan.pixel_size(), "m");
  detector.write_scalar("distance", is_cone ? scan.source_detector_distance - scan.source_object_distance : 0.0, "m");
  detector.write_scalar("x_rotation_axis_pixel_position",
                        0.5 * (columns_ - 1) + scan.axis_offset / scan.object_pixel_size(), "pixel");
  detector.write_scalar("y_rotation_axis_pixel_position", 0.5 * (rows_ - 1), "pixel");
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
    for (int k = 0; k < view_count_; ++k) {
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


void NxtomoWriter::write_frame(std::size_t frame, std::span<const float> counts) {
  if (counts.size() != std::size_t(rows_) * columns_)
    throw std::invalid_argument("NxtomoWriter: frame size does not match the detector");
  if (encoding_ == CountEncoding::float32)
    return detector_.write_block<float>("data", {frame, 0, 0}, {1, hsize_t(rows_), hsize_t(columns_)}, counts);
  for (std::size_t p = 0; p < buffer_.size(); ++p)
    buffer_[p] = std::uint16_t(std::clamp(std::lround(counts[p]), 0L, 65535L));
  detector_.write_block<std::uint16_t>("data", {frame, 0, 0}, {1, hsize_t(rows_), hsize_t(columns_)}, buffer_);
}

void NxtomoWriter::write_flat(int index, std::span<const float> counts) {
  if (index < 0 || index >= flat_count_) throw std::invalid_argument("NxtomoWriter: flat index out of range");
  write_frame(index, counts);
}

void NxtomoWriter::write_dark(int index, std::span<const float> counts) {
  if (index < 0 || index >= dark_count_) throw std::invalid_argument("NxtomoWriter: dark index out of range");
  write_frame(flat_count_ + index, counts);
}

void NxtomoWriter::write_projection(int view, std::span<const float> counts) {
  if (view < 0 || view >= view_count_) throw std::invalid_argument("NxtomoWriter: view out of range");
  write_frame(std::size_t(flat_count_) + dark_count_ + view, counts);
}

void write_nxtomo(const h5::Object& parent, std::string_view entry_name, const Radiographs& r,
                  const CtParams& params) {
  const std::size_t frame = std::size_t(r.rows) * r.columns;
  if (r.rows != params.scan.rows() || r.columns != params.scan.columns() ||
      r.projection_count() != params.scan.view_count || r.flats.size() != frame * params.detector.flat_count ||
      r.darks.size() != frame * params.detector.dark_count)
    throw std::invalid_argument("write_nxtomo: the radiographs do not match the parameters");
  NxtomoWriter writer(parent, entry_name, params);
  auto at = [frame](const std::vector<float>& frames, int k) { return std::span<const float>(frames.data() + k * frame, frame); };
  for (int k = 0; k < params.detector.flat_count; ++k) writer.write_flat(k, at(r.flats, k));
  for (int k = 0; k < params.detector.dark_count; ++k) writer.write_dark(k, at(r.darks, k));
  for (int k = 0; k < r.projection_count(); ++k) writer.write_projection(k, at(r.projections, k));
}

NxtomoReader::NxtomoReader(const h5::Object& entry) : detector_(entry.group("instrument/detector")) {
  const std::vector<hsize_t> dims = detector_.dims("data");
  if (dims.size() != 3) throw std::invalid_argument("NxtomoReader: " + detector_.path() + "/data is not [frame][row][column]");
  rows_ = int(dims[1]);
  columns_ = int(dims[2]);
  const std::vector<std::int32_t> keys = detector_.read<std::int32_t>("image_key").data;
  if (keys.size() != dims[0]) throw std::invalid_argument("NxtomoReader: image_key and data differ in frame count");
  const std::size_t frame = std::size_t(rows_) * columns_;
  mean_flat_.assign(frame, 0.0f);
  mean_dark_.assign(frame, 0.0f);
  const auto flats = float(std::count(keys.begin(), keys.end(), 1)), darks = float(std::count(keys.begin(), keys.end(), 2));
  if (flats == 0 || darks == 0) throw std::invalid_argument("NxtomoReader: the entry needs flat and dark frames");
  std::vector<float> counts(frame);  // HDF5 converts uint16 counts exactly
  for (std::size_t f = 0; f < keys.size(); ++f) {
    if (keys[f] == 0) projection_frames_.push_back(f);
    if (keys[f] != 1 && keys[f] != 2) continue;
    detector_.read_block<float>("data", {f, 0, 0}, {1, hsize_t(rows_), hsize_t(columns_)}, counts);
    // Summed as corrected_line_integrals does, so that float32 counts give its line integrals exactly.
    std::vector<float>& mean = keys[f] == 1 ? mean_flat_ : mean_dark_;
    const float count = keys[f] == 1 ? flats : darks;
    for (std::size_t p = 0; p < frame; ++p) mean[p] += counts[p] / count;
  }
}

void NxtomoReader::line_integrals(int view, int row_begin, int row_end, std::span<float> out) const {
  if (view < 0 || view >= projection_count() || row_begin < 0 || row_end > rows_ || row_begin > row_end)
    throw std::invalid_argument("NxtomoReader: view or rows out of range");
  const std::size_t count = std::size_t(row_end - row_begin) * columns_, first = std::size_t(row_begin) * columns_;
  if (out.size() < count) throw std::invalid_argument("NxtomoReader: output too small");
  std::vector<float> values(count);
  detector_.read_block<float>("data", {projection_frames_[view], hsize_t(row_begin), 0},
                              {1, hsize_t(row_end - row_begin), hsize_t(columns_)}, values);
  flat_dark_correct(values, std::span<const float>(mean_flat_).subspan(first, count),
                    std::span<const float>(mean_dark_).subspan(first, count), out.first(count));
}

namespace {

std::vector<hsize_t> volume_dims(const VolumeGeometry& g) { return {hsize_t(g.nz), hsize_t(g.ny), hsize_t(g.nx)}; }

h5::WriteOptions volume_options(const VolumeGeometry& g) {
  h5::WriteOptions options;
  options.units = "1/m";
  options.chunk = {hsize_t(std::min(g.nz, 32)), hsize_t(std::min(g.ny, 64)), hsize_t(std::min(g.nx, 64))};
  return options;
}

void set_volume_attributes(const h5::Object& dataset, const VolumeGeometry& g) {
  dataset.set_attribute("voxel_size", g.voxel_size);
  const Vec3 origin = g.voxel_centre(0, 0, 0);
  const double xyz[3] = {origin.x(), origin.y(), origin.z()};
  dataset.set_attribute("origin", std::span<const double>(xyz, 3));
}

}  // namespace

VolumeWriter::VolumeWriter(const h5::Object& group, std::string_view name, const VolumeGeometry& geometry)
    : geometry_(geometry), group_(group.group(".")), name_(name) {
  set_volume_attributes(group_.create_dataset<float>(name_, volume_dims(geometry_), volume_options(geometry_)), geometry_);
}

void VolumeWriter::write_slab(int z_begin, int z_end, std::span<const float> slab) const {
  const std::size_t slice = std::size_t(geometry_.nx) * geometry_.ny;
  if (z_begin < 0 || z_end > geometry_.nz || z_begin >= z_end || slab.size() != slice * (z_end - z_begin))
    throw std::invalid_argument("VolumeWriter: slab does not match the volume");
  group_.write_block<float>(name_, {hsize_t(z_begin), 0, 0},
                              {hsize_t(z_end - z_begin), hsize_t(geometry_.ny), hsize_t(geometry_.nx)}, slab);
}

void write_volume(const h5::Object& group, std::string_view name, std::span<const float> volume,
                  const VolumeGeometry& g, VolumeEncoding encoding) {
  if (volume.size() != g.voxel_count()) throw std::invalid_argument("write_volume: size does not match the geometry");
  const std::vector<hsize_t> dims = volume_dims(g);
  const h5::WriteOptions options = volume_options(g);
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
  set_volume_attributes(dataset, g);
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
