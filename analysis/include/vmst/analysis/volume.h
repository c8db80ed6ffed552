// A tomogram as analysis/ sees it: plain float32 voxels on an isotropic grid. Voxel (i, j, k)
// has its centre at origin + (i, j, k) * voxel_size; x runs fastest in memory.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

namespace vmst::analysis {

struct Volume {
  std::array<std::size_t, 3> dims{};  // nx, ny, nz
  double voxel_size = 0.0;            // edge of a voxel [m]
  std::array<double, 3> origin{};     // centre of voxel (0, 0, 0) [m]
  std::vector<float> data;            // attenuation or grey value, size nx*ny*nz

  std::size_t size() const { return dims[0] * dims[1] * dims[2]; }
  std::size_t index(std::size_t i, std::size_t j, std::size_t k) const {
    return (k * dims[1] + j) * dims[0] + i;
  }
  float at(std::size_t i, std::size_t j, std::size_t k) const { return data[index(i, j, k)]; }
  // Position [m] of a (possibly fractional) voxel coordinate along one axis.
  double position(int axis, double voxel) const { return origin[axis] + voxel * voxel_size; }
  // Every problem with the shape, one message each; empty when the volume is usable.
  std::vector<std::string> validate() const;
};

// A volume of the given shape filled with `value`.
Volume make_volume(std::array<std::size_t, 3> dims, double voxel_size, std::array<double, 3> origin = {},
                   float value = 0.0f);

}  // namespace vmst::analysis
