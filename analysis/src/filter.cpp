#include "vmst/analysis/filter.h"

#include <algorithm>
#include <cmath>
#include <span>
#include <vector>

namespace vmst::analysis {

void gaussian_blur(Volume& volume, double sigma_voxels) {
  gaussian_blur(std::span<float>(volume.data), volume.dims, sigma_voxels);
}

namespace {

// Blur across rows: `in` holds n rows of nx values, one step apart along the blurred axis;
// row r of the result goes to out + r * out_stride. Whole rows are weighted and summed, so the
// inner loop runs along x, contiguous and vectorized (line by line along a strided axis, each
// voxel was a cache miss).
void blur_rows(const float* in, float* out, std::size_t out_stride, std::size_t n, std::size_t nx,
               std::span<const float> kernel, float* acc) {
  const long radius = long(kernel.size() / 2);
  for (std::size_t r = 0; r < n; ++r) {
    std::fill(acc, acc + nx, 0.0f);
    for (long u = -radius; u <= radius; ++u) {
      const long s = std::clamp(long(r) + u, 0L, long(n) - 1);  // edges replicated
      const float w = kernel[std::size_t(u + radius)];
      const float* row = in + std::size_t(s) * nx;
      for (std::size_t i = 0; i < nx; ++i) acc[i] += w * row[i];
    }
    std::copy(acc, acc + nx, out + r * out_stride);
  }
}

}  // namespace

void gaussian_blur(std::span<float> voxels, std::array<std::size_t, 3> dims, double sigma_voxels) {
  if (!(sigma_voxels > 0.0)) return;
  const int radius = static_cast<int>(std::ceil(3.5 * sigma_voxels));
  std::vector<float> kernel(2 * radius + 1);
  double sum = 0.0;
  for (int t = -radius; t <= radius; ++t)
    sum += kernel[t + radius] = static_cast<float>(std::exp(-0.5 * t * t / (sigma_voxels * sigma_voxels)));
  for (float& w : kernel) w = static_cast<float>(w / sum);

  const auto [nx, ny, nz] = dims;
  float* data = voxels.data();
#pragma omp parallel
  {
    std::vector<float> block(std::max(ny, nz) * nx), acc(nx);
    // x: each row on a padded copy, tap by tap over the whole row (vectorized along x).
    std::vector<float> line(nx + 2 * radius);
#pragma omp for schedule(static)
    for (std::size_t l = 0; l < ny * nz; ++l) {
      float* row = data + l * nx;
      std::copy(row, row + nx, line.begin() + radius);
      for (int t = 0; t < radius; ++t) {
        line[t] = line[radius];
        line[nx + radius + t] = line[nx + radius - 1];
      }
      std::fill(acc.begin(), acc.end(), 0.0f);
      for (int u = 0; u <= 2 * radius; ++u) {
        const float w = kernel[u], *src = line.data() + u;
        for (std::size_t t = 0; t < nx; ++t) acc[t] += w * src[t];
      }
      std::copy(acc.begin(), acc.end(), row);
    }
    // y: a slice's rows, on a copy of the slice.
#pragma omp for schedule(static)
    for (std::size_t k = 0; k < nz; ++k) {
      float* slice = data + k * nx * ny;
      std::copy(slice, slice + nx * ny, block.begin());
      blur_rows(block.data(), slice, nx, ny, nx, kernel, acc.data());
    }
    // z: the rows of index j of every slice, gathered.
#pragma omp for schedule(static)
    for (std::size_t j = 0; j < ny; ++j) {
      for (std::size_t k = 0; k < nz; ++k)
        std::copy_n(data + (k * ny + j) * nx, nx, block.begin() + std::ptrdiff_t(k * nx));
      blur_rows(block.data(), data + j * nx, nx * ny, nz, nx, kernel, acc.data());
    }
  }
}

}  // namespace vmst::analysis
