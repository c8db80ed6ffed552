#include "vmst/analysis/filter.h"

#include <algorithm>
#include <cmath>
#include <span>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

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
  if (nx == 0 || ny == 0 || nz == 0) return;
  const std::size_t plane = nx * ny, r = std::size_t(radius), taps = kernel.size();
  float* data = voxels.data();
  // One pass through memory: each slice blurred along x and y into a ring of the 2 r + 1
  // slices the z blur of a slice needs, the z blur written back in place. Three passes over
  // the volume, the z pass on gathered rows, had cost 23-26 ms of 200^3, most of it memory.
  // Each thread blurs a slab of slices; the r slices beyond each end of its slab, which other
  // threads overwrite, it blurs first, before any thread writes (a barrier between).
#pragma omp parallel
  {
#ifdef _OPENMP
    const std::size_t t = std::size_t(omp_get_thread_num()), team = std::size_t(omp_get_num_threads());
#else
    const std::size_t t = 0, team = 1;
#endif
    const std::size_t k0 = nz * t / team, k1 = nz * (t + 1) / team;
    std::vector<float> line(nx + 2 * r), along_x(plane), ring(taps * plane), beyond(2 * r * plane);
    // Slice k blurred along x (each row on a padded copy, tap by tap over the whole row), then
    // along y (whole rows weighted and summed), edges replicated; into dst.
    auto blur_xy = [&](std::size_t k, float* dst) {
      const float* in = data + k * plane;
      for (std::size_t j = 0; j < ny; ++j) {
        const float* row = in + j * nx;
        std::copy(row, row + nx, line.begin() + std::ptrdiff_t(r));
        std::fill(line.begin(), line.begin() + std::ptrdiff_t(r), row[0]);
        std::fill(line.end() - std::ptrdiff_t(r), line.end(), row[nx - 1]);
        float* acc = along_x.data() + j * nx;
        std::fill(acc, acc + nx, 0.0f);
        for (std::size_t u = 0; u < taps; ++u) {
          const float w = kernel[u], *src = line.data() + u;
          for (std::size_t i = 0; i < nx; ++i) acc[i] += w * src[i];
        }
      }
      for (std::size_t j = 0; j < ny; ++j) {
        float* acc = dst + j * nx;
        std::fill(acc, acc + nx, 0.0f);
        for (std::size_t u = 0; u < taps; ++u) {
          const std::size_t s = std::size_t(std::clamp(long(j) + long(u) - long(r), 0L, long(ny) - 1));
          const float w = kernel[u], *src = along_x.data() + s * nx;
          for (std::size_t i = 0; i < nx; ++i) acc[i] += w * src[i];
        }
      }
    };
    // Where slice k (clamped into the volume) blurred along x and y is: the ring for the
    // slab's own slices, `beyond` for the r below it and the r above it.
    auto blurred = [&](long k) -> const float* {
      const std::size_t c = std::size_t(std::clamp(k, 0L, long(nz) - 1));
      if (c >= k0 && c < k1) return ring.data() + (c % taps) * plane;
      return beyond.data() + (c < k0 ? k0 - 1 - c : r + c - k1) * plane;
    };
    if (k1 > k0) {
      for (std::size_t c = k0 > r ? k0 - r : 0; c < k0; ++c) blur_xy(c, beyond.data() + (k0 - 1 - c) * plane);
      for (std::size_t c = k1; c < std::min(nz, k1 + r); ++c) blur_xy(c, beyond.data() + (r + c - k1) * plane);
    }
#pragma omp barrier
    constexpr std::size_t kChunk = 4096;  // of a slice's output, kept in L1 over the taps
    for (std::size_t c = k0; c < std::min(k1, k0 + r); ++c) blur_xy(c, ring.data() + (c % taps) * plane);
    for (std::size_t k = k0; k < k1; ++k) {
      if (k + r < k1) blur_xy(k + r, ring.data() + ((k + r) % taps) * plane);  // (slice k - r - 1's slot)
      float* out = data + k * plane;
      for (std::size_t q0 = 0; q0 < plane; q0 += kChunk) {
        const std::size_t q1 = std::min(plane, q0 + kChunk);
        std::fill(out + q0, out + q1, 0.0f);
        for (std::size_t u = 0; u < taps; ++u) {
          const float w = kernel[u], *src = blurred(long(k) + long(u) - long(r));
          for (std::size_t q = q0; q < q1; ++q) out[q] += w * src[q];
        }
      }
    }
  }
}

}  // namespace vmst::analysis
