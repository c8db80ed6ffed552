// Scan geometry of the virtual micro-CT. Every scan (cone or parallel beam, offset or tilted
// rotation axis, shifted detector, per-view sample shifts) is turned into one representation:
// per-view vectors in the sample frame, as ASTRA's *_vec geometries.
//
// Conventions (tested with an asymmetric phantom in tests/xray/geometry_test.cpp):
// - Sample frame: right-handed x, y, z in metres, z along the rotation (cell) axis, the axis
//   through x = y = 0. The stage turns the sample by +angle about +z (counter-clockwise seen
//   from +z); equivalently source and detector turn by -angle about the sample.
// - At angle 0 (no offsets) the beam travels along +y: the source sits at y = -SOD, the
//   detector centre at y = SDD - SOD.
// - Detector pixel (row j, column i) has its centre at origin + i*u + j*v. Seen from the source,
//   columns grow to the right (u = +x at angle 0) and rows grow downwards (v = -z): row 0 is the
//   top of the image, as a camera shows it. The detector centre is at ((cols-1)/2, (rows-1)/2).
// - Volumes: voxel (ix, iy, iz) has its centre at centre + (ix - (nx-1)/2, iy - (ny-1)/2,
//   iz - (nz-1)/2) * voxel_size; storage [iz][iy][ix], x fastest; slice iz = 0 is the bottom.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace vmst::xray {

using Vec3 = Eigen::Vector3d;

enum class Beam { parallel, cone };

// A circular scan with a flat detector, in SI units.
struct ScanParams {
  Beam beam = Beam::cone;
  double source_object_distance = 50e-3;    // SOD, source to rotation axis [m] (cone only)
  double source_detector_distance = 60e-3;  // SDD, source to detector [m] (cone only)
  int detector_columns = 2048;              // unbinned camera pixels
  int detector_rows = 2048;
  double detector_pixel_pitch = 1.32e-6;    // unbinned pitch at the detector [m]
  int binning = 2;                          // b x b camera pixels make one pixel
  int view_count = 2000;
  double start_angle = 0;                   // [rad]
  double angle_range = 6.283185307179586;   // [rad]; a multiple of pi for FBP/FDK
  // Imperfections; zero is the ideal instrument.
  double axis_offset = 0;     // rotation axis displaced along +x of the lab (detector u) [m, at the axis]
  double axis_tilt = 0;       // axis tilted in the detector plane, about the beam direction [rad]
  double detector_shift_u = 0, detector_shift_v = 0;  // detector moved along u, v [m]
  std::vector<Vec3> sample_shifts;  // empty, or one lab-frame stage translation per view [m]

  int columns() const { return detector_columns / binning; }
  int rows() const { return detector_rows / binning; }
  double pixel_size() const { return detector_pixel_pitch * binning; }  // binned, at the detector
  double magnification() const {
    return beam == Beam::cone ? source_detector_distance / source_object_distance : 1.0;
  }
  double object_pixel_size() const { return pixel_size() / magnification(); }  // at the axis
  std::vector<std::string> validate() const;
};

// One view: where the rays come from and where the detector pixels are.
struct View {
  double angle = 0;  // stage angle [rad]
  Vec3 source;       // cone: source position [m]
  Vec3 direction;    // parallel: unit ray direction
  Vec3 origin;       // centre of pixel (0, 0) [m]
  Vec3 u, v;         // step to the next column and to the next row [m]
};

// 3x4 homogeneous projection of a sample point onto detector (column, row):
// [i w, j w, w] = m * [x, y, z, 1]. For parallel beam the last row is (0, 0, 0, 1); for cone
// beam w = depth along the detector normal / source-detector distance.
struct Projection {
  Eigen::Matrix<double, 3, 4> m;
  Eigen::Vector2d operator()(const Vec3& x) const {
    const Eigen::Vector3d h = m.leftCols<3>() * x + m.col(3);
    return {h.x() / h.z(), h.y() / h.z()};
  }
};

struct ScanGeometry {
  Beam beam = Beam::cone;
  int rows = 0, columns = 0;
  std::vector<View> views;

  int view_count() const { return static_cast<int>(views.size()); }
  Projection projection(int view) const;
  // Source-to-axis distance along the detector normal (cone) for the FDK weights [m].
  double source_axis_distance(int view) const;
  // Source-to-detector-plane distance (cone) [m].
  double source_detector_distance(int view) const;
};

// The per-view vectors of a circular scan, imperfections included.
ScanGeometry make_geometry(const ScanParams& params);

// The reconstructed volume's grid.
struct VolumeGeometry {
  int nx = 0, ny = 0, nz = 0;
  double voxel_size = 0;  // [m]
  Vec3 centre = Vec3::Zero();
  Vec3 voxel_centre(int ix, int iy, int iz) const {
    return centre + voxel_size * Vec3(ix - 0.5 * (nx - 1), iy - 0.5 * (ny - 1), iz - 0.5 * (nz - 1));
  }
  std::size_t voxel_count() const { return std::size_t(nx) * ny * nz; }
  std::vector<std::string> validate() const;
};

}  // namespace vmst::xray
