#include "vmst/instrument/join/ct_scanner.h"

#include <bit>
#include <cmath>

#include "vmst/xray/acquire.h"
#include "vmst/xray/materials.h"
#include "vmst/xray/reconstruct.h"

namespace vmst::instrument::join {

analysis::Volume TomogramGrid::to_analysis(const Volume& volume) const {
  analysis::Volume v;
  v.dims = {volume.dims[2], volume.dims[1], volume.dims[0]};
  v.voxel_size = volume.voxel_size;
  const double half_x = 0.5 * static_cast<double>(volume.dims[2] - 1) * volume.voxel_size;
  const double half_y = 0.5 * static_cast<double>(volume.dims[1] - 1) * volume.voxel_size;
  const double half_z = 0.5 * static_cast<double>(volume.dims[0] - 1) * volume.voxel_size;
  v.origin = {-half_x, -half_y, centre_z - half_z};
  v.data = volume.data;
  return v;
}

TomogramGrid tomogram_grid(const ScaledExperiment& scaled, const DemCell& cell) {
  TomogramGrid grid;
  grid.nx = scaled.voxels_x;
  grid.voxel_size = scaled.voxel_size;
  // The bed as settled plus the vanes of both pistons, with a margin of 15 %.
  const double height = 1.15 * (cell.piston_gap() + 2 * cell.geometry().vane_height);
  grid.nz = std::max<std::int64_t>(16, std::llround(std::ceil(height / grid.voxel_size)));
  grid.centre_z = 0.5 * (cell.lower_face() + cell.upper_face());
  return grid;
}

xray::Scene CtScanner::scene(const analysis::ParticleTable& particles) const {
  xray::Scene scene;
  const bool is_kcl = cell_.figures().material == MaterialKind::kcl;
  scene.materials = {is_kcl ? xray::potassium_chloride() : xray::soda_lime_glass(), xray::borosilicate(),
                     xray::peek()};
  constexpr int kBead = 0, kWall = 1, kPiston = 2;
  for (std::size_t i = 0; i < particles.size(); ++i)
    scene.spheres.push_back({particles.x[i], particles.y[i], particles.z[i], particles.radius[i], 0, kBead});
  const dem::TorsionCellGeometry& g = cell_.geometry();
  const double length = grid_.voxel_size * static_cast<double>(grid_.nz);
  const double bottom = grid_.centre_z - length, top = grid_.centre_z + length;
  scene.tubes.push_back({0, 0, g.cylinder_radius, g.cylinder_radius + wall_thickness_, bottom, top, kWall});
  xray::Piston lower;
  lower.radius = g.cylinder_radius;
  lower.z_min = bottom, lower.z_max = cell_.lower_face();
  lower.faces_up = true;
  lower.vane_count = g.vane_count, lower.vane_height = g.vane_height, lower.vane_thickness = g.vane_thickness;
  lower.angle = cell_.lower_angle();
  lower.material = kPiston;
  xray::Piston upper = lower;
  upper.z_min = cell_.upper_face(), upper.z_max = top;
  upper.faces_up = false;
  upper.angle = cell_.upper_angle();
  scene.pistons = {lower, upper};
  return scene;
}

void CtScanner::keep_radiographs(const xray::Radiographs& frames, bool keep_all, double pixel_pitch) {
  // NXtomo order: projections (image_key 0), then flats (1), then darks (2).
  const std::size_t frame = static_cast<std::size_t>(frames.rows) * static_cast<std::size_t>(frames.columns);
  const std::size_t projections = keep_all ? frames.angles.size() : std::min<std::size_t>(1, frames.angles.size());
  const std::size_t flats = keep_all ? frames.flats.size() / frame : std::min<std::size_t>(1, frames.flats.size() / frame);
  const std::size_t darks = keep_all ? frames.darks.size() / frame : std::min<std::size_t>(1, frames.darks.size() / frame);
  ProjectionStack& r = radiographs_;
  r.dims = {projections + flats + darks, static_cast<std::uint64_t>(frames.rows), static_cast<std::uint64_t>(frames.columns)};
  r.pixel_size = pixel_pitch;
  r.data.assign(frames.projections.begin(), frames.projections.begin() + static_cast<std::ptrdiff_t>(projections * frame));
  r.data.insert(r.data.end(), frames.flats.begin(), frames.flats.begin() + static_cast<std::ptrdiff_t>(flats * frame));
  r.data.insert(r.data.end(), frames.darks.begin(), frames.darks.begin() + static_cast<std::ptrdiff_t>(darks * frame));
  r.rotation_angle.assign(frames.angles.begin(), frames.angles.begin() + static_cast<std::ptrdiff_t>(projections));
  r.rotation_angle.resize(projections + flats + darks, 0.0);
  r.image_key.assign(projections, 0);
  r.image_key.resize(projections + flats, 1);
  r.image_key.resize(projections + flats + darks, 2);
}

Volume CtScanner::scan(const analysis::ParticleTable& particles, const ScanSettings& settings,
                       std::int64_t projections, const RotationAxis& axis, const ImagingErrors& errors) {
  xray::CtParams ct;
  xray::ScanParams& s = ct.scan;
  s.beam = settings.is_cone_beam ? xray::Beam::cone : xray::Beam::parallel;
  // The detector is binned to the grid's voxel at the axis: one binned pixel per voxel.
  s.binning = 1;
  s.detector_columns = static_cast<int>(grid_.nx);
  s.detector_rows = static_cast<int>(grid_.nz);
  if (settings.is_cone_beam) {
    s.source_object_distance = settings.source_distance;
    s.source_detector_distance = settings.source_distance + settings.detector_distance;
  }
  s.detector_pixel_pitch = grid_.voxel_size * s.magnification();
  s.view_count = static_cast<int>(projections);
  s.angle_range = settings.arc;
  s.axis_offset = axis.offset_x;
  s.axis_tilt = axis.tilt;
  // The detector's row 0 is the top; its centre row looks at the grid's centre height.
  s.detector_shift_v = -grid_.centre_z * s.magnification();
  ct.detector.photons = settings.photons;
  // Resume-safe noise: the seed follows from the sample as scanned, not from a counter.
  std::uint64_t seed = seed_;
  for (std::size_t i = 0; i < particles.size(); i += 97) seed = seed * 1099511628211ull ^ std::bit_cast<std::uint64_t>(particles.z[i]);
  ct.detector.seed = seed;
  const xray::Scene sample = scene(particles);
  const xray::Radiographs frames = xray::acquire(sample, with_imaging_errors(ct, errors));
  keep_radiographs(frames, settings.keep_projections, s.detector_pixel_pitch);
  const std::vector<float> lines = xray::corrected_line_integrals(frames);
  xray::ReconParams recon;
  recon.volume.nx = recon.volume.ny = static_cast<int>(grid_.nx);
  recon.volume.nz = static_cast<int>(grid_.nz);
  recon.volume.voxel_size = grid_.voxel_size;
  recon.volume.centre = xray::Vec3(0, 0, grid_.centre_z);
  Volume volume;
  volume.data = xray::reconstruct_volume(xray::make_geometry(s), recon, lines);
  volume.dims = {static_cast<std::uint64_t>(grid_.nz), static_cast<std::uint64_t>(grid_.nx),
                 static_cast<std::uint64_t>(grid_.nx)};
  volume.voxel_size = grid_.voxel_size;
  return volume;
}

}  // namespace vmst::instrument::join
