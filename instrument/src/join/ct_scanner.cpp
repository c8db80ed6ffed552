#include "vmst/instrument/join/ct_scanner.h"

#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <filesystem>

#include "vmst/xray/acquire.h"
#include "vmst/xray/io.h"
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
  // Capillary and upper piston where they are: off the cell axis once they have turned about
  // an axis that is off it (the CT's own axis stays on the cell axis).
  const auto [cx, cy] = cell_.cylinder_centre();
  scene.tubes.push_back({cx, cy, g.cylinder_radius, g.cylinder_radius + wall_thickness_, bottom, top, kWall});
  xray::Piston lower;
  lower.radius = g.cylinder_radius;
  lower.z_min = bottom, lower.z_max = cell_.lower_face();
  lower.faces_up = true;
  // The vanes as the DEM builds them: stopping the gap short of the wall, pointed or flat.
  const dem::VaneOutline vane = dem::vane_outline(g);
  lower.vane_count = g.vane_count, lower.vane_height = vane.height, lower.vane_thickness = vane.thickness;
  lower.vane_inner_radius = vane.inner_radius, lower.vane_tip_radius = vane.tip_radius;
  lower.vane_point_length = vane.point_length;
  lower.angle = cell_.lower_angle();
  lower.material = kPiston;
  xray::Piston upper = lower;
  upper.z_min = cell_.upper_face(), upper.z_max = top;
  upper.faces_up = false;
  upper.angle = cell_.upper_angle();
  const auto [ux, uy] = cell_.upper_centre();
  upper.x = ux, upper.y = uy;
  scene.pistons = {lower, upper};
  return scene;
}

void CtScanner::keep_radiographs(const h5::Object& entry, const xray::CtParams& acquisition, bool keep_all) {
  // The file's order is flats, darks, projections; the session's (NXtomo as it stores it)
  // projections (image_key 0), flats (1), darks (2).
  const xray::ScanGeometry geometry = xray::make_geometry(acquisition.scan);
  const auto rows = static_cast<std::uint64_t>(geometry.rows), columns = static_cast<std::uint64_t>(geometry.columns);
  const std::uint64_t frame = rows * columns;
  const auto flats_in = static_cast<std::uint64_t>(acquisition.detector.flat_count);
  const auto darks_in = static_cast<std::uint64_t>(acquisition.detector.dark_count);
  const auto views = static_cast<std::uint64_t>(geometry.view_count());
  const std::uint64_t projections = keep_all ? views : std::min<std::uint64_t>(1, views);
  const std::uint64_t flats = keep_all ? flats_in : std::min<std::uint64_t>(1, flats_in);
  const std::uint64_t darks = keep_all ? darks_in : std::min<std::uint64_t>(1, darks_in);
  ProjectionStack& r = radiographs_;
  r.dims = {projections + flats + darks, rows, columns};
  r.pixel_size = acquisition.scan.detector_pixel_pitch;
  r.data.resize(r.dims[0] * frame);
  const h5::Object detector = entry.group("instrument/detector");
  const auto read = [&](std::uint64_t first, std::uint64_t count, std::uint64_t at) {
    if (count > 0)
      detector.read_block<float>("data", {first, 0, 0}, {count, rows, columns},
                                 std::span<float>(r.data.data() + at * frame, count * frame));
  };
  read(flats_in + darks_in, projections, 0);
  read(0, flats, projections);
  read(flats_in, darks, projections + flats);
  r.rotation_angle.clear();
  for (std::uint64_t k = 0; k < projections; ++k) r.rotation_angle.push_back(geometry.views[k].angle);
  r.rotation_angle.resize(projections + flats + darks, 0.0);
  r.image_key.assign(projections, 0);
  r.image_key.resize(projections + flats, 1);
  r.image_key.resize(projections + flats + darks, 2);
}

ScanRecipe CtScanner::recipe(const analysis::ParticleTable& particles, const ScanSettings& settings,
                             std::int64_t projections, const ImagingErrors& errors) const {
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
  // The detector's row 0 is the top; its centre row looks at the grid's centre height.
  s.detector_shift_v = -grid_.centre_z * s.magnification();
  ct.detector.photons = settings.photons;
  // Resume-safe noise: the seed follows from the sample as scanned, not from a counter.
  std::uint64_t seed = seed_;
  for (std::size_t i = 0; i < particles.size(); i += 97) seed = seed * 1099511628211ull ^ std::bit_cast<std::uint64_t>(particles.z[i]);
  ct.detector.seed = seed;
  ScanRecipe recipe{scene(particles), with_imaging_errors(ct, errors), xray::make_geometry(s), {}};
  xray::ReconParams& recon = recipe.reconstruction;
  recon.volume.nx = recon.volume.ny = static_cast<int>(grid_.nx);
  recon.volume.nz = static_cast<int>(grid_.nz);
  recon.volume.voxel_size = grid_.voxel_size;
  recon.volume.centre = xray::Vec3(0, 0, grid_.centre_z);
  return recipe;
}

Volume CtScanner::scan(const analysis::ParticleTable& particles, const ScanSettings& settings,
                       std::int64_t projections, const ImagingErrors& errors) {
  const ScanRecipe r = recipe(particles, settings, projections, errors);
  const std::filesystem::path directory =
      scratch_directory_.empty() ? std::filesystem::temp_directory_path() : std::filesystem::path(scratch_directory_);
  const std::filesystem::path path =
      directory / ("vmst_scan_" + std::to_string(::getpid()) + "_" + std::to_string(reinterpret_cast<std::uintptr_t>(this)) +
                   "_" + std::to_string(scans_++) + ".h5");
  // Removed however the scan ends (an exception, a full disk).
  struct Remove {
    const std::filesystem::path& path;
    ~Remove() {
      std::error_code ignored;
      std::filesystem::remove(path, ignored);
    }
  } remove{path};
  Volume volume;
  volume.dims = {static_cast<std::uint64_t>(grid_.nz), static_cast<std::uint64_t>(grid_.nx),
                 static_cast<std::uint64_t>(grid_.nx)};
  volume.voxel_size = grid_.voxel_size;
  volume.data.resize(r.reconstruction.volume.voxel_count());
  {
    h5::File file(path.string(), h5::Mode::create_truncate);
    xray::acquire_nxtomo(r.scene, r.acquisition, file, "entry", xray::CountEncoding::float32);
    const h5::Object entry = file.group("entry");
    keep_radiographs(entry, r.acquisition, settings.keep_projections);
    const xray::NxtomoReader reader(entry);
    const std::size_t slice = static_cast<std::size_t>(grid_.nx) * static_cast<std::size_t>(grid_.nx);
    xray::reconstruct(
        r.geometry, r.reconstruction,
        [&](int view, int row_begin, int row_end, std::span<float> out) {
          reader.line_integrals(view, row_begin, row_end, out);
        },
        [&](int z_begin, int, std::span<const float> slab) {
          std::copy(slab.begin(), slab.end(), volume.data.begin() + static_cast<std::ptrdiff_t>(z_begin * slice));
        });
  }
  return volume;
}

}  // namespace vmst::instrument::join
