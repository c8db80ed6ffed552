#include "vmst/xray/geometry.h"

#include <Eigen/Geometry>
#include <Eigen/LU>

#include <cmath>

namespace vmst::xray {

std::vector<std::string> ScanParams::validate() const {
  std::vector<std::string> problems;
  if (beam == Beam::cone) {
    if (!(source_object_distance > 0)) problems.push_back("source_object_distance must be > 0");
    if (!(source_detector_distance > source_object_distance))
      problems.push_back("source_detector_distance must exceed source_object_distance");
  }
  if (detector_columns <= 0 || detector_rows <= 0) problems.push_back("detector rows and columns must be > 0");
  if (!(detector_pixel_pitch > 0)) problems.push_back("detector_pixel_pitch must be > 0");
  if (binning < 1) problems.push_back("binning must be >= 1");
  else if (detector_columns % binning != 0 || detector_rows % binning != 0)
    problems.push_back("detector rows and columns must be multiples of binning");
  if (view_count < 1) problems.push_back("view_count must be >= 1");
  if (!(angle_range > 0)) problems.push_back("angle_range must be > 0");
  if (!sample_shifts.empty() && static_cast<int>(sample_shifts.size()) != view_count)
    problems.push_back("sample_shifts must be empty or hold one shift per view");
  if (!(std::abs(axis_tilt) < 0.5)) problems.push_back("axis_tilt must be below 0.5 rad");
  return problems;
}

std::vector<std::string> VolumeGeometry::validate() const {
  std::vector<std::string> problems;
  if (nx <= 0 || ny <= 0 || nz <= 0) problems.push_back("volume nx, ny, nz must be > 0");
  if (!(voxel_size > 0)) problems.push_back("volume voxel_size must be > 0");
  return problems;
}

ScanGeometry make_geometry(const ScanParams& p) {
  ScanGeometry g;
  g.beam = p.beam;
  g.columns = p.columns();
  g.rows = p.rows();
  const double pixel = p.pixel_size();
  // Lab frame at angle 0: beam along +y, u = +x, v = -z (row 0 at the top).
  const Vec3 u_lab(pixel, 0, 0), v_lab(0, 0, -pixel);
  const double detector_y = p.beam == Beam::cone ? p.source_detector_distance - p.source_object_distance : 0.0;
  const Vec3 detector_centre = Vec3(0, detector_y, 0) + p.detector_shift_u * Vec3::UnitX() -
                               p.detector_shift_v * Vec3::UnitZ();
  const Vec3 origin_lab = detector_centre - 0.5 * (g.columns - 1) * u_lab - 0.5 * (g.rows - 1) * v_lab;
  const Vec3 source_lab(0, -p.source_object_distance, 0);
  const Vec3 axis_position(p.axis_offset, 0, 0);
  // The axis tilt turns the sample about the beam direction (lab y).
  const Eigen::Matrix3d untilt = Eigen::AngleAxisd(-p.axis_tilt, Vec3::UnitY()).toRotationMatrix();

  g.views.resize(p.view_count);
  for (int k = 0; k < p.view_count; ++k) {
    View& view = g.views[k];
    view.angle = p.start_angle + p.angle_range * k / p.view_count;
    // Sample point X_s sits in the lab at T + R_tilt R_z(angle) X_s + shift_k; invert that map.
    const Eigen::Matrix3d to_sample = Eigen::AngleAxisd(-view.angle, Vec3::UnitZ()).toRotationMatrix() * untilt;
    const Vec3 shift = axis_position + (p.sample_shifts.empty() ? Vec3::Zero() : p.sample_shifts[k]);
    view.source = to_sample * (source_lab - shift);
    view.direction = to_sample * Vec3::UnitY();
    view.origin = to_sample * (origin_lab - shift);
    view.u = to_sample * u_lab;
    view.v = to_sample * v_lab;
  }
  return g;
}

Projection ScanGeometry::projection(int k) const {
  const View& view = views[k];
  Projection result;
  if (beam == Beam::cone) {
    // X - s = t (o - s + i u + j v)  =>  [i t, j t, t] = M^-1 (X - s).
    Eigen::Matrix3d m;
    m << view.u, view.v, view.origin - view.source;
    const Eigen::Matrix3d inverse = m.inverse();
    result.m.leftCols<3>() = inverse;
    result.m.col(3) = -inverse * view.source;
  } else {
    // X - o = i u + j v + t d.
    Eigen::Matrix3d m;
    m << view.u, view.v, view.direction;
    const Eigen::Matrix3d inverse = m.inverse();
    result.m.setZero();
    result.m.topLeftCorner<2, 3>() = inverse.topRows<2>();
    result.m.block<2, 1>(0, 3) = -inverse.topRows<2>() * view.origin;
    result.m(2, 3) = 1;
  }
  return result;
}

namespace {
Vec3 detector_normal(const View& view) {
  Vec3 n = view.u.cross(view.v).normalized();
  return (view.origin - view.source).dot(n) < 0 ? Vec3(-n) : n;
}
}  // namespace

double ScanGeometry::source_axis_distance(int k) const {
  const View& view = views[k];
  return -view.source.dot(detector_normal(view));
}

double ScanGeometry::source_detector_distance(int k) const {
  const View& view = views[k];
  return (view.origin - view.source).dot(detector_normal(view));
}

}  // namespace vmst::xray
