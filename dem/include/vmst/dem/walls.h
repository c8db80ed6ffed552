// Rigid walls as bodies made of simple features (plane, inner cylinder surface, box). A body
// moves rigidly: its frame is rotated about the cell axis z by WallState::angle and shifted by
// WallState::position; the features are given in the body frame. Walls are the limit of a
// particle of infinite radius and mass in the contact laws.
//
// The torsional cell (DESIGN.md section 3): cylinder of radius R about z; lower and upper
// piston faces (planes, normals into the sample) carrying radial vanes of given count, height
// and thickness that stop `gap` short of the cylinder wall (so no particle jams between a vane
// tip and the wall; the flat face itself spans the whole cross-section, so nothing leaks).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "vmst/dem/state.h"

namespace vmst::dem {

struct WallFeature {
  enum class Kind { plane, cylinder_inside, box };
  Kind kind = Kind::plane;
  std::uint32_t body = 0;                                  // index into Model::bodies
  Eigen::Vector3d point = Eigen::Vector3d::Zero();         // plane: a point; box: centre; cylinder: on the axis
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();       // plane: unit normal into the sample
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();      // box: orthonormal axes as columns
  Eigen::Vector3d half_extent = Eigen::Vector3d::Zero();   // box: half lengths along the axes [m]
  double radius = 0;                                       // cylinder radius [m]
};

struct WallBody {
  std::string name;
  // Axes (x, y, z) along which the body is driven by WallState::applied_force plus the
  // particles' load (a dead load, or a servo's command) instead of a prescribed velocity.
  std::array<bool, 3> is_force_controlled{false, false, false};
  double mass = 0;   // for the force-controlled axes [kg]
  double reach = 0;  // largest distance of a feature point from the body axis [m], bounds the travel of a rotation
};

// A feature placed in the world for the current step, with the velocity of the wall material.
struct PlacedFeature {
  WallFeature::Kind kind = WallFeature::Kind::plane;
  Eigen::Vector3d point, normal, half_extent;
  Eigen::Matrix3d axes;
  double radius = 0;
  Eigen::Vector3d origin;     // body origin (rotation axis through it, along z)
  Eigen::Vector3d velocity;   // body velocity [m/s]
  double angular_velocity = 0;  // about z [rad/s]

  Eigen::Vector3d velocity_at(const Eigen::Vector3d& p) const {
    return velocity + angular_velocity * Eigen::Vector3d(-(p.y() - origin.y()), p.x() - origin.x(), 0.0);
  }
};

PlacedFeature place(const WallFeature& feature, const WallState& body);

// Closest-point contact between a sphere centre c and a placed feature: the gap distance
// from the surface to c (negative inside a solid), the unit normal from the wall to the
// particle and the contact point on the surface. `periodic` masks the directions of period
// `length` in which a box is taken at its nearest image (plane-shear vanes).
struct WallGeometry {
  double distance = 0;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
};
WallGeometry wall_geometry(const PlacedFeature& feature, const Eigen::Vector3d& c, const std::array<bool, 3>& periodic,
                           const Eigen::Vector3d& length);

// The walls of the torsional shear cell.
struct TorsionCellGeometry {
  double cylinder_radius = 0.89e-3;  // R [m] (DEM cell diameter 1.78 mm)
  int vane_count = 4;                // radial vanes per piston (0: flat pistons)
  double vane_height = 60e-6;        // how far a vane stands out of the piston face [m]
  double vane_thickness = 40e-6;     // [m]
  double gap = 0.1e-3;               // between vane tips (piston edge) and the cylinder wall [m]
  double lower_z = 0;                // lower piston face height at angle 0 [m]
  double upper_z = 2.1e-3;           // upper piston face height [m]
  // Each vane ends in a vertical 90-degree edge at the tip instead of a flat tip face (a square
  // column turned 45 degrees, its diagonal the vane's thickness). A bead pinched between a flat
  // tip face and the turning cylinder can be held there by friction while the wall squeezes it;
  // on the edge its contact normal turns as it moves and it is pushed round the tip.
  bool pointed_vane_tips = false;

  std::vector<std::string> validate() const;
};

// A vane's outline in the plane of its piston face, in the vane's own frame (r along it from the
// axis, t across it), as add_torsion_walls builds it: inner_radius <= r <= tip_radius,
// |t| <= thickness / 2, and over the last point_length before the tip the half width narrows
// linearly to zero (r / point_length + |t| / (thickness / 2) <= tip_radius / point_length);
// point_length 0 is a flat tip face. It stands `height` out of the face. The imaging of the
// cell (the X-ray scene, the segmentation's vane mask) draws the vanes from this, so they show
// the material the DEM has.
struct VaneOutline {
  double inner_radius = 0, tip_radius = 0, point_length = 0;  // [m]
  double thickness = 0, height = 0;                            // [m]
};
VaneOutline vane_outline(const TorsionCellGeometry& geometry);

// Indices of the three bodies in Model::bodies and State::walls, as built by add_torsion_walls.
struct TorsionCellBodies {
  std::uint32_t cylinder = 0, lower_piston = 1, upper_piston = 2;
};

// Appends cylinder, lower and upper piston (with vanes) to bodies/features and the matching
// WallState entries; the upper piston is force-controlled along z when `upper_mass` > 0.
TorsionCellBodies add_torsion_walls(const TorsionCellGeometry& geometry, double upper_mass, std::vector<WallBody>& bodies,
                                    std::vector<WallFeature>& features, std::vector<WallState>& walls);

// The plane-shear calibration cell: two walls normal to z, structured by vanes across y,
// periodic in x (shear direction) and y. The upper wall is velocity-controlled along x and
// force-controlled along z.
struct PlaneShearGeometry {
  double length_x = 0.6e-3, length_y = 0.3e-3;  // periodic box [m]
  double lower_z = 0, upper_z = 0.6e-3;         // wall faces [m]
  int vane_count = 4;                           // vanes per wall along x (evenly spaced)
  double vane_height = 40e-6, vane_thickness = 30e-6;  // [m]

  std::vector<std::string> validate() const;
};
struct PlaneShearBodies {
  std::uint32_t lower = 0, upper = 1;
};
PlaneShearBodies add_plane_shear_walls(const PlaneShearGeometry& geometry, double upper_mass, std::vector<WallBody>& bodies,
                                       std::vector<WallFeature>& features, std::vector<WallState>& walls);

}  // namespace vmst::dem
