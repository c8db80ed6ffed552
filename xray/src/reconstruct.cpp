#include "vmst/xray/reconstruct.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <stdexcept>

#include <omp.h>

#include "vmst/xray/backproject.h"

namespace vmst::xray {

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::string join(const std::vector<std::string>& problems) {
  std::string text;
  for (const auto& problem : problems) text += (text.empty() ? "" : "; ") + problem;
  return text;
}

}  // namespace

std::vector<std::string> ReconParams::validate() const {
  std::vector<std::string> problems = filter.validate();
  for (auto& problem : volume.validate()) problems.push_back(problem);
  if (slab_slices < 1) problems.push_back("recon: slab_slices must be >= 1");
  return problems;
}

ReconSummary reconstruct(const ScanGeometry& scan, const ReconParams& params, const ProjectionSource& source,
                         const SlabSink& sink) {
  std::vector<std::string> problems = params.validate();
  const int views = scan.view_count();
  if (views < 2) problems.push_back("recon: the scan needs at least 2 views");
  if (views >= 2) {
    const double step = scan.views[1].angle - scan.views[0].angle;
    const double range = step * views;
    const double turns = range / M_PI;
    if (scan.beam == Beam::cone && std::abs(range - 2 * M_PI) > 1e-6)
      problems.push_back("recon: FDK needs views over a full turn (2 pi)");
    if (scan.beam == Beam::parallel && (std::abs(turns - std::round(turns)) > 1e-6 || std::round(turns) < 1))
      problems.push_back("recon: parallel-beam FBP needs views over a multiple of pi");
  }
  if (!problems.empty()) throw std::invalid_argument(join(problems));

  const VolumeGeometry& volume = params.volume;
  const int columns = scan.columns;
  const RampFilter filter(columns, params.filter);
  // Each line is seen range/pi times over views spaced range/views: dtheta_eff = pi / views.
  const float scale = float(M_PI / views);
  const std::size_t slice_size = std::size_t(volume.nx) * volume.ny;

  // Per view: the filter's sample spacing in the object (1/m units) and, for FDK, the
  // cosine pre-weight D_sd / |pixel - source|.
  std::vector<double> inverse_spacing(views);
  for (int k = 0; k < views; ++k) {
    double spacing = scan.views[k].u.norm();
    if (scan.beam == Beam::cone) spacing *= scan.source_axis_distance(k) / scan.source_detector_distance(k);
    inverse_spacing[k] = 1.0 / spacing;
  }

  ReconSummary summary;
  std::vector<float> window, slab;
  std::vector<std::unique_ptr<RampFilter::Workspace>> workspaces;
  for (int t = 0; t < omp_get_max_threads(); ++t) workspaces.push_back(std::make_unique<RampFilter::Workspace>(filter));

  for (int z_begin = 0; z_begin < volume.nz; z_begin += params.slab_slices) {
    const int z_end = std::min(volume.nz, z_begin + params.slab_slices);
    const auto [row_begin, row_end] = rows_for_slices(scan, volume, z_begin, z_end);
    const int row_count = row_end - row_begin;
    const std::size_t view_size = std::size_t(row_count) * columns;

    // 1. Fetch (serially), weight and filter (in parallel) the rows of every view.
    auto start = std::chrono::steady_clock::now();
    window.resize(view_size * views);
    for (int k = 0; k < views && row_count > 0; ++k)
      source(k, row_begin, row_end, std::span<float>(window.data() + k * view_size, view_size));
#pragma omp parallel for schedule(dynamic, 4)
    for (int k = 0; k < views; ++k) {
      RampFilter::Workspace& workspace = *workspaces[omp_get_thread_num()];
      const View& view = scan.views[k];
      const double sdd = scan.beam == Beam::cone ? scan.source_detector_distance(k) : 0.0;
      for (int j = row_begin; j < row_end; ++j) {
        float* row = window.data() + k * view_size + std::size_t(j - row_begin) * columns;
        if (scan.beam == Beam::cone) {
          const Vec3 row_origin = view.origin + j * view.v - view.source;
          for (int i = 0; i < columns; ++i) row[i] *= float(sdd / (row_origin + i * view.u).norm());
        }
        filter.apply(std::span<float>(row, columns), workspace);
        const float to_per_metre = float(inverse_spacing[k]);
        for (int i = 0; i < columns; ++i) row[i] *= to_per_metre;
      }
    }
    summary.filter_seconds += seconds_since(start);

    // 2. Back-project the slab.
    start = std::chrono::steady_clock::now();
    slab.assign(slice_size * (z_end - z_begin), 0.0f);
    backproject(scan, volume, z_begin, z_end, RowWindow{row_begin, row_end, window}, scale, slab);
    summary.backproject_seconds += seconds_since(start);
    summary.updates += double(slice_size) * (z_end - z_begin) * views;
    summary.buffer_bytes = std::max(summary.buffer_bytes, (window.size() + slab.size()) * sizeof(float));
    sink(z_begin, z_end, slab);
  }
  return summary;
}

std::vector<float> reconstruct_volume(const ScanGeometry& scan, const ReconParams& params,
                                      std::span<const float> line_integrals) {
  const std::size_t frame = std::size_t(scan.rows) * scan.columns;
  if (line_integrals.size() < frame * scan.view_count())
    throw std::invalid_argument("reconstruct_volume: fewer line integrals than views x rows x columns");
  std::vector<float> volume(params.volume.voxel_count());
  const std::size_t slice_size = std::size_t(params.volume.nx) * params.volume.ny;
  reconstruct(
      scan, params,
      [&](int view, int row_begin, int row_end, std::span<float> out) {
        const float* first = line_integrals.data() + view * frame + std::size_t(row_begin) * scan.columns;
        std::copy(first, first + std::size_t(row_end - row_begin) * scan.columns, out.begin());
      },
      [&](int z_begin, int, std::span<const float> slab) {
        std::copy(slab.begin(), slab.end(), volume.begin() + z_begin * slice_size);
      });
  return volume;
}

double estimate_axis_column(std::span<const float> row, std::span<const float> opposite_row) {
  const int n = static_cast<int>(row.size());
  // Mismatch of row[i] against opposite_row[2c - i], mean over the overlap.
  auto mismatch = [&](double c) {
    double sum = 0;
    int count = 0;
    for (int i = 0; i < n; ++i) {
      const double mirrored = 2 * c - i;
      const int m0 = static_cast<int>(std::floor(mirrored));
      if (m0 < 0 || m0 + 1 >= n) continue;
      const double f = mirrored - m0;
      const double value = (1 - f) * opposite_row[m0] + f * opposite_row[m0 + 1];
      sum += (row[i] - value) * (row[i] - value);
      ++count;
    }
    return count > n / 4 ? sum / count : 1e300;
  };
  // Coarse search over half-pixel steps, then golden-section refinement.
  double best = 0.5 * (n - 1), best_value = 1e300;
  for (double c = 0.25 * n; c <= 0.75 * n; c += 0.5) {
    const double value = mismatch(c);
    if (value < best_value) best_value = value, best = c;
  }
  double lo = best - 0.5, hi = best + 0.5;
  const double ratio = 0.5 * (std::sqrt(5.0) - 1);
  double x1 = hi - ratio * (hi - lo), x2 = lo + ratio * (hi - lo);
  double f1 = mismatch(x1), f2 = mismatch(x2);
  for (int iteration = 0; iteration < 40; ++iteration) {
    if (f1 < f2) {
      hi = x2, x2 = x1, f2 = f1, x1 = hi - ratio * (hi - lo), f1 = mismatch(x1);
    } else {
      lo = x1, x1 = x2, f1 = f2, x2 = lo + ratio * (hi - lo), f2 = mismatch(x2);
    }
  }
  return 0.5 * (lo + hi);
}

double estimate_axis_column(const ScanGeometry& scan, std::span<const float> line_integrals) {
  const int views = scan.view_count();
  const double step = views > 1 ? scan.views[1].angle - scan.views[0].angle : 0.0;
  const int half_turn = static_cast<int>(std::lround(M_PI / step));
  if (views < 2 || std::abs(half_turn * step - M_PI) > 1e-6 || half_turn >= views)
    throw std::invalid_argument("estimate_axis_column: the scan has no views half a turn apart");
  const std::size_t frame = std::size_t(scan.rows) * scan.columns;
  const std::size_t central = std::size_t(scan.rows / 2) * scan.columns;
  const int pairs = std::min(views - half_turn, 16);
  double sum = 0;
  for (int p = 0; p < pairs; ++p) {
    const int k = p * (views - half_turn) / pairs;
    sum += estimate_axis_column(line_integrals.subspan(k * frame + central, scan.columns),
                                line_integrals.subspan((k + half_turn) * frame + central, scan.columns));
  }
  return sum / pairs;
}

}  // namespace vmst::xray
