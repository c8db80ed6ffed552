#include "vmst/dem/walls.h"

#include <algorithm>
#include <cmath>

namespace vmst::dem {

PlacedFeature place(const WallFeature& feature, const WallState& body) {
  const Eigen::Matrix3d rotation = Eigen::AngleAxisd(body.angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  PlacedFeature placed;
  placed.kind = feature.kind;
  placed.point = rotation * feature.point + body.position;
  placed.normal = rotation * feature.normal;
  placed.axes = rotation * feature.axes;
  placed.half_extent = feature.half_extent;
  placed.radius = feature.radius;
  placed.origin = body.position;
  placed.velocity = body.velocity;
  placed.angular_velocity = body.angular_velocity;
  return placed;
}

WallGeometry wall_geometry(const PlacedFeature& feature, const Eigen::Vector3d& c, const std::array<bool, 3>& periodic,
                           const Eigen::Vector3d& length) {
  WallGeometry g;
  switch (feature.kind) {
    case WallFeature::Kind::plane:
      g.distance = (c - feature.point).dot(feature.normal);
      g.normal = feature.normal;
      break;
    case WallFeature::Kind::cylinder_inside: {
      const Eigen::Vector3d q(c.x() - feature.point.x(), c.y() - feature.point.y(), 0.0);
      const double rho = q.norm();
      g.distance = feature.radius - rho;
      g.normal = rho > 0 ? Eigen::Vector3d(-q / rho) : Eigen::Vector3d::UnitX();
      break;
    }
    case WallFeature::Kind::box: {
      Eigen::Vector3d d = c - feature.point;
      for (int k = 0; k < 3; ++k)
        if (periodic[k]) d[k] -= length[k] * std::nearbyint(d[k] / length[k]);
      const Eigen::Vector3d local = feature.axes.transpose() * d;
      const Eigen::Vector3d& h = feature.half_extent;
      const Eigen::Vector3d clamped = local.cwiseMax(-h).cwiseMin(h);
      const Eigen::Vector3d outside = local - clamped;
      const double dist = outside.norm();
      if (dist > 0) {
        g.distance = dist;
        g.normal = feature.axes * (outside / dist);
      } else {
        // Centre inside the box: leave through the nearest face.
        int face = 0;
        double depth = h[0] - std::abs(local[0]);
        for (int k = 1; k < 3; ++k)
          if (h[k] - std::abs(local[k]) < depth) depth = h[k] - std::abs(local[k]), face = k;
        g.distance = -depth;
        g.normal = feature.axes.col(face) * (local[face] >= 0 ? 1.0 : -1.0);
      }
      break;
    }
  }
  g.point = c - g.distance * g.normal;
  return g;
}

std::vector<std::string> TorsionCellGeometry::validate() const {
  std::vector<std::string> problems;
  if (!(cylinder_radius > 0)) problems.push_back("cylinder_radius must be positive");
  if (vane_count < 0) problems.push_back("vane_count must not be negative");
  if (vane_count > 0 && !(vane_height > 0)) problems.push_back("vane_height must be positive");
  if (vane_count > 0 && !(vane_thickness > 0)) problems.push_back("vane_thickness must be positive");
  if (vane_count > 8) problems.push_back("vane_count must be at most 8 (vanes would overlap near the axis)");
  if (gap < 0 || gap >= cylinder_radius) problems.push_back("gap must be in [0, cylinder_radius)");
  if (vane_count > 0 && cylinder_radius - gap <= vane_thickness)
    problems.push_back("vanes have no length: cylinder_radius - gap must exceed vane_thickness");
  if (vane_count > 0 && pointed_vane_tips && cylinder_radius - gap <= 1.5 * vane_thickness)
    problems.push_back("pointed vanes have no length: cylinder_radius - gap must exceed 1.5 vane_thickness");
  if (!(upper_z > lower_z + 2 * vane_height)) problems.push_back("upper_z must exceed lower_z + 2 vane_height");
  return problems;
}

VaneOutline vane_outline(const TorsionCellGeometry& geometry) {
  // Vanes start at r = thickness so that they do not overlap near the axis; a pointed tip is
  // the far half of a square turned 45 degrees whose diagonal is the thickness.
  return {.inner_radius = geometry.vane_thickness,
          .tip_radius = geometry.cylinder_radius - geometry.gap,
          .point_length = geometry.pointed_vane_tips ? 0.5 * geometry.vane_thickness : 0.0,
          .thickness = geometry.vane_thickness,
          .height = geometry.vane_height};
}

namespace {

// A radial vane of a piston as a box in the piston frame: from r = `inner` out to `tip`,
// standing `height` out of the face in direction `side`.
WallFeature radial_vane(std::uint32_t body, double angle, double inner, double tip, double thickness,
                        double height, double side) {
  WallFeature vane;
  vane.kind = WallFeature::Kind::box;
  vane.body = body;
  const Eigen::Vector3d radial(std::cos(angle), std::sin(angle), 0), tangential(-std::sin(angle), std::cos(angle), 0);
  const double mid = 0.5 * (inner + tip);
  vane.point = mid * radial + Eigen::Vector3d(0, 0, side * 0.5 * height);
  vane.axes.col(0) = radial;
  vane.axes.col(1) = tangential;
  vane.axes.col(2) = Eigen::Vector3d::UnitZ();
  vane.half_extent = Eigen::Vector3d(0.5 * (tip - inner), 0.5 * thickness, 0.5 * height);
  return vane;
}

// The pointed end of a vane: a square column turned 45 degrees about z, centred at radius
// `centre` with half-diagonal `half_t` (half the vane's thickness), so its far edge is at centre + half_t.
WallFeature vane_edge(std::uint32_t body, double angle, double centre, double half_t, double height, double side) {
  WallFeature edge;
  edge.kind = WallFeature::Kind::box;
  edge.body = body;
  const double turned = angle + M_PI / 4;
  edge.point = centre * Eigen::Vector3d(std::cos(angle), std::sin(angle), 0) + Eigen::Vector3d(0, 0, side * 0.5 * height);
  edge.axes.col(0) = Eigen::Vector3d(std::cos(turned), std::sin(turned), 0);
  edge.axes.col(1) = Eigen::Vector3d(-std::sin(turned), std::cos(turned), 0);
  edge.axes.col(2) = Eigen::Vector3d::UnitZ();
  const double half_side = half_t / std::sqrt(2.0);
  edge.half_extent = Eigen::Vector3d(half_side, half_side, 0.5 * height);
  return edge;
}

WallFeature plane(std::uint32_t body, double side) {
  WallFeature face;
  face.kind = WallFeature::Kind::plane;
  face.body = body;
  face.normal = Eigen::Vector3d(0, 0, side);
  return face;
}

}  // namespace

TorsionCellBodies add_torsion_walls(const TorsionCellGeometry& geometry, double upper_mass, std::vector<WallBody>& bodies,
                                    std::vector<WallFeature>& features, std::vector<WallState>& walls) {
  TorsionCellBodies ids;
  const auto base = static_cast<std::uint32_t>(bodies.size());
  ids.cylinder = base;
  ids.lower_piston = base + 1;
  ids.upper_piston = base + 2;
  const double R = geometry.cylinder_radius, tip = R - geometry.gap;

  bodies.push_back({.name = "cylinder", .reach = R});
  WallFeature cylinder;
  cylinder.kind = WallFeature::Kind::cylinder_inside;
  cylinder.body = ids.cylinder;
  cylinder.radius = R;
  features.push_back(cylinder);
  walls.push_back({});

  for (const auto& [body, side, z] : {std::tuple{ids.lower_piston, 1.0, geometry.lower_z},
                                      std::tuple{ids.upper_piston, -1.0, geometry.upper_z}}) {
    WallBody piston{.name = side > 0 ? "lower_piston" : "upper_piston", .reach = tip};
    if (side < 0 && upper_mass > 0) {
      piston.is_force_controlled = {false, false, true};
      piston.mass = upper_mass;
    }
    bodies.push_back(piston);
    features.push_back(plane(body, side));
    const VaneOutline vane = vane_outline(geometry);
    for (int k = 0; k < geometry.vane_count; ++k) {
      const double angle = 2 * M_PI * k / geometry.vane_count;
      // The body stops where the point begins; the turned square centred there reaches the tip
      // (a 90-degree edge: its half-diagonal is both the point's length and half the thickness).
      const double body_end = vane.tip_radius - vane.point_length;
      features.push_back(radial_vane(body, angle, vane.inner_radius, body_end, vane.thickness, vane.height, side));
      if (vane.point_length > 0)
        features.push_back(vane_edge(body, angle, body_end, vane.point_length, vane.height, side));
    }
    WallState state;
    state.position = state.position_ref = Eigen::Vector3d(0, 0, z);
    walls.push_back(state);
  }
  return ids;
}

std::vector<std::string> PlaneShearGeometry::validate() const {
  std::vector<std::string> problems;
  if (!(length_x > 0) || !(length_y > 0)) problems.push_back("length_x and length_y must be positive");
  if (vane_count < 0) problems.push_back("vane_count must not be negative");
  if (vane_count > 0 && !(vane_thickness > 0 && vane_thickness * vane_count < length_x))
    problems.push_back("vane_thickness must be positive and the vanes must fit along x");
  if (vane_count > 0 && !(vane_height > 0)) problems.push_back("vane_height must be positive");
  if (!(upper_z > lower_z + 2 * vane_height)) problems.push_back("upper_z must exceed lower_z + 2 vane_height");
  return problems;
}

PlaneShearBodies add_plane_shear_walls(const PlaneShearGeometry& geometry, double upper_mass, std::vector<WallBody>& bodies,
                                       std::vector<WallFeature>& features, std::vector<WallState>& walls) {
  PlaneShearBodies ids;
  const auto base = static_cast<std::uint32_t>(bodies.size());
  ids.lower = base;
  ids.upper = base + 1;
  for (const auto& [body, side, z] :
       {std::tuple{ids.lower, 1.0, geometry.lower_z}, std::tuple{ids.upper, -1.0, geometry.upper_z}}) {
    WallBody wall{.name = side > 0 ? "lower_wall" : "upper_wall"};
    if (side < 0) {
      wall.is_force_controlled = {false, false, true};
      wall.mass = upper_mass;
    }
    bodies.push_back(wall);
    features.push_back(plane(body, side));
    // Vanes span the periodic y direction; they are taken at their nearest periodic image.
    for (int k = 0; k < geometry.vane_count; ++k) {
      WallFeature vane;
      vane.kind = WallFeature::Kind::box;
      vane.body = body;
      vane.point = Eigen::Vector3d((k + 0.5) * geometry.length_x / geometry.vane_count, 0.5 * geometry.length_y,
                                   side * 0.5 * geometry.vane_height);
      vane.half_extent = Eigen::Vector3d(0.5 * geometry.vane_thickness, 0.5 * geometry.length_y,
                                         0.5 * geometry.vane_height);
      features.push_back(vane);
    }
    WallState state;
    state.position = state.position_ref = Eigen::Vector3d(0, 0, z);
    walls.push_back(state);
  }
  return ids;
}

}  // namespace vmst::dem
