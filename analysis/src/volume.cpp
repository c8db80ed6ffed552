#include "vmst/analysis/volume.h"

#include <cmath>

namespace vmst::analysis {

std::vector<std::string> Volume::validate() const {
  std::vector<std::string> problems;
  for (int axis = 0; axis < 3; ++axis)
    if (dims[axis] == 0) problems.push_back("volume: dims[" + std::to_string(axis) + "] is zero");
  if (!(voxel_size > 0.0) || !std::isfinite(voxel_size))
    problems.push_back("volume: voxel_size must be > 0 [m]");
  if (data.size() != size())
    problems.push_back("volume: data has " + std::to_string(data.size()) + " values, dims need " +
                       std::to_string(size()));
  return problems;
}

Volume make_volume(std::array<std::size_t, 3> dims, double voxel_size, std::array<double, 3> origin,
                   float value) {
  Volume volume{dims, voxel_size, origin, {}};
  volume.data.assign(volume.size(), value);
  return volume;
}

}  // namespace vmst::analysis
