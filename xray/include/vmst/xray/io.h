// Writing what the virtual CT produces, readable without vmst:
// - projections as an NXtomo entry (NeXus application definition): detector `data` (uint16
//   counts, one chunk per frame, compressed) with `image_key` 0/1/2 = projection/flat/dark,
//   `sample/rotation_angle` in degrees, pixel sizes, distances and the rotation-axis column;
// - volumes as chunked, compressed HDF5 datasets with `units` (float32 1/m, or uint16 with
//   value = stored * scale_factor + add_offset stored as attributes);
// - a volume as a TIFF stack (one float32 TIFF per slice) for Fiji/ImageJ.
#pragma once

#include <span>
#include <string>
#include <string_view>

#include "vmst/core/h5.h"
#include "vmst/xray/acquire.h"
#include "vmst/xray/geometry.h"

namespace vmst::xray {

// Writes group `entry_name` (an NXentry with definition NXtomo) under `parent`: frames in the
// order flats, darks, projections.
void write_nxtomo(const h5::Object& parent, std::string_view entry_name, const Radiographs& radiographs,
                  const CtParams& params);

enum class VolumeEncoding { float32, uint16 };

// Writes dataset `name` [nz][ny][nx] under `group` with attributes units = "1/m",
// voxel_size [m] and origin (centre of voxel 0,0,0) [m]. uint16 maps [min, max] onto [0, 65535].
void write_volume(const h5::Object& group, std::string_view name, std::span<const float> volume,
                  const VolumeGeometry& geometry, VolumeEncoding encoding = VolumeEncoding::float32);

// Reads a volume written by write_volume (either encoding) back in 1/m.
std::vector<float> read_volume(const h5::Object& group, std::string_view name);

// Writes directory/prefix_0000.tif ... one float32 slice (1/m) per file; returns the count.
int write_tiff_stack(const std::string& directory, const std::string& prefix, std::span<const float> volume,
                     const VolumeGeometry& geometry);

}  // namespace vmst::xray
