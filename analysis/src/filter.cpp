#include "vmst/analysis/filter.h"

#include <algorithm>
#include <cmath>
#include <span>
#include <vector>

namespace vmst::analysis {

void gaussian_blur(Volume& volume, double sigma_voxels) {
  gaussian_blur(std::span<float>(volume.data), volume.dims, sigma_voxels);
}

void gaussian_blur(std::span<float> voxels, std::array<std::size_t, 3> dims, double sigma_voxels) {
  if (!(sigma_voxels > 0.0)) return;
  const int radius = static_cast<int>(std::ceil(3.5 * sigma_voxels));
  std::vector<float> kernel(2 * radius + 1);
  double sum = 0.0;
  for (int t = -radius; t <= radius; ++t)
    sum += kernel[t + radius] = static_cast<float>(std::exp(-0.5 * t * t / (sigma_voxels * sigma_voxels)));
  for (float& w : kernel) w = static_cast<float>(w / sum);

  const auto [nx, ny, nz] = dims;
  const std::size_t strides[3] = {1, nx, nx * ny};
  const std::size_t lengths[3] = {nx, ny, nz};
  float* data = voxels.data();
  for (int axis = 0; axis < 3; ++axis) {
    const std::size_t n = lengths[axis], stride = strides[axis];
    const std::size_t lines = nx * ny * nz / n;
    // Line starts: all voxels whose coordinate along `axis` is zero.
    const std::size_t a0 = axis == 0 ? ny : nx;
    const std::size_t s0 = axis == 0 ? nx : 1, s1 = axis == 2 ? nx : nx * ny;
#pragma omp parallel
    {
      std::vector<float> line(n + 2 * radius);
#pragma omp for schedule(static)
      for (std::size_t l = 0; l < lines; ++l) {
        const std::size_t start = (l % a0) * s0 + (l / a0) * s1;
        for (std::size_t t = 0; t < n; ++t) line[t + radius] = data[start + t * stride];
        for (int t = 0; t < radius; ++t) {
          line[t] = line[radius];
          line[n + radius + t] = line[n + radius - 1];
        }
        for (std::size_t t = 0; t < n; ++t) {
          float acc = 0.0f;
          const float* src = &line[t];
          for (int u = 0; u <= 2 * radius; ++u) acc += kernel[u] * src[u];
          data[start + t * stride] = acc;
        }
      }
    }
  }
}

}  // namespace vmst::analysis
