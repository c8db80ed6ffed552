// Writing what the virtual CT produces, readable without vmst:
// - projections as an NXtomo entry (NeXus application definition): detector `data` (uint16
//   counts, chunks of 16 rows, compressed, written whole or frame by frame) with `image_key` 0/1/2 = projection/flat/dark,
//   `sample/rotation_angle` in degrees, pixel sizes, distances and the rotation-axis column;
// - volumes as chunked, compressed HDF5 datasets with `units` (float32 1/m, or uint16 with
//   value = stored * scale_factor + add_offset stored as attributes);
// - a volume as a TIFF stack (one float32 TIFF per slice) for Fiji/ImageJ.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "vmst/core/h5.h"
#include "vmst/xray/acquire.h"
#include "vmst/xray/geometry.h"
#include "vmst/xray/scene.h"

namespace vmst::xray {

// How NXtomo `data` stores counts: uint16, as a camera writes them (rounded, clamped to
// 0..65535), or float32, the detector model's counts exactly (a gain x photons above 65535 ADU
// saturates uint16; an instrument that must reproduce its in-memory scan stores float32).
enum class CountEncoding { uint16, float32 };

// Writes group `entry_name` (an NXentry with definition NXtomo) under `parent` frame by frame,
// as a scan acquires them: the metadata and an empty `data` [flats + darks + views][row][column]
// (counts as `encoding` says, chunks of 16 rows, compressed) first, then each frame when it is written.
class NxtomoWriter {
 public:
  NxtomoWriter(const h5::Object& parent, std::string_view entry_name, const CtParams& params,
               CountEncoding encoding = CountEncoding::uint16);
  // Counts [ADU] of one frame (rows x columns), rounded and clamped to uint16.
  void write_flat(int index, std::span<const float> counts);
  void write_dark(int index, std::span<const float> counts);
  void write_projection(int view, std::span<const float> counts);

 private:
  static constexpr int kChunkRows = 16;
  void write_frame(std::size_t frame, std::span<const float> counts);
  int rows_, columns_, flat_count_, dark_count_, view_count_;
  CountEncoding encoding_;
  h5::Object detector_;
  std::vector<std::uint16_t> buffer_;
};

// The whole NXtomo entry from radiographs held in memory: frames in the order flats, darks,
// projections.
void write_nxtomo(const h5::Object& parent, std::string_view entry_name, const Radiographs& radiographs,
                  const CtParams& params);

// Flat/dark-corrected line integrals read from an NXtomo entry row window by row window: the
// mean flat and dark frames are read once; each call reads only the rows asked for (uint16 or
// float32 counts alike). Its
// line_integrals has the shape of a ProjectionSource (reconstruct.h), so a reconstruction from
// the file holds a slab and its rows, never all projections.
class NxtomoReader {
 public:
  explicit NxtomoReader(const h5::Object& entry);
  int rows() const { return rows_; }
  int columns() const { return columns_; }
  int projection_count() const { return static_cast<int>(projection_frames_.size()); }
  // Rows [row_begin, row_end) of projection `view` (image_key 0 frames in file order),
  // layout [row - row_begin][column].
  void line_integrals(int view, int row_begin, int row_end, std::span<float> out) const;

 private:
  h5::Object detector_;
  int rows_ = 0, columns_ = 0;
  std::vector<std::size_t> projection_frames_;
  std::vector<float> mean_flat_, mean_dark_;
};

// The scan of acquire() written frame by frame into an NXtomo entry: memory is a few frames,
// not the whole scan. Same frames as acquire() for the same parameters (rounded to uint16, or
// exactly as float32).
void acquire_nxtomo(const Scene& scene, const CtParams& params, const h5::Object& parent, std::string_view entry_name,
                    CountEncoding encoding = CountEncoding::uint16);

enum class VolumeEncoding { float32, uint16 };

// Writes dataset `name` [nz][ny][nx] under `group` with attributes units = "1/m",
// voxel_size [m] and origin (centre of voxel 0,0,0) [m]. uint16 maps [min, max] onto [0, 65535].
void write_volume(const h5::Object& group, std::string_view name, std::span<const float> volume,
                  const VolumeGeometry& geometry, VolumeEncoding encoding = VolumeEncoding::float32);

// A float32 volume written slab by slab as reconstruct delivers it (its write_slab has the shape
// of a SlabSink), with the dataset and attributes of write_volume.
class VolumeWriter {
 public:
  VolumeWriter(const h5::Object& group, std::string_view name, const VolumeGeometry& geometry);
  void write_slab(int z_begin, int z_end, std::span<const float> slab) const;

 private:
  VolumeGeometry geometry_;
  h5::Object group_;
  std::string name_;
};

// Reads a volume written by write_volume or VolumeWriter (either encoding) back in 1/m.
std::vector<float> read_volume(const h5::Object& group, std::string_view name);

// Writes directory/prefix_0000.tif ... one float32 slice (1/m) per file; returns the count.
int write_tiff_stack(const std::string& directory, const std::string& prefix, std::span<const float> volume,
                     const VolumeGeometry& geometry);

}  // namespace vmst::xray
