#include "vmst/xray/workload.h"

#include <random>

#include "vmst/xray/backproject.h"

namespace vmst::xray {

ScanParams instrument_scan(Beam beam, int views) {
  ScanParams p;  // defaults: 2048^2 camera, 2x binning, 2.2 um at the axis
  p.beam = beam;
  p.view_count = views;
  if (beam == Beam::parallel) p.detector_pixel_pitch = 1.1e-6;
  return p;
}

Scene bead_pack(int count) {
  Scene scene;
  scene.materials.push_back({"glass", "Glass, Pyrex", 2230, 220});
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> unit(-1, 1);
  while (static_cast<int>(scene.spheres.size()) < count) {
    const double x = unit(rng) * 1e-3, y = unit(rng) * 1e-3, z = unit(rng) * 1.05e-3;
    if (x * x + y * y < 0.97e-6) scene.spheres.push_back({x, y, z, 15e-6, 0, 0});
  }
  return scene;
}

BackprojectionWorkload backprojection_workload(Beam beam, int n, int views, int slices) {
  ScanParams p = instrument_scan(beam, views);
  p.detector_columns = p.detector_rows = 2 * n;  // n binned pixels
  BackprojectionWorkload w;
  w.scan = make_geometry(p);
  w.volume = {n, n, n, p.object_pixel_size(), Vec3::Zero()};
  w.z_begin = n - slices - n / 16;
  w.z_end = w.z_begin + slices;
  std::tie(w.row_begin, w.row_end) = rows_for_slices(w.scan, w.volume, w.z_begin, w.z_end);
  w.window.resize(std::size_t(views) * (w.row_end - w.row_begin) * w.scan.columns);
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> unit(0, 1);
  for (float& v : w.window) v = unit(rng);
  return w;
}

void BackprojectionWorkload::run(std::span<float> slab) const {
  backproject(scan, volume, z_begin, z_end, RowWindow{row_begin, row_end, window}, 1.0f, slab);
}

}  // namespace vmst::xray
