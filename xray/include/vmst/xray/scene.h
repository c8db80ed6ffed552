// What the virtual CT sees, as plain data: spheres (solid or hollow), the capillary wall and
// the pistons, each with a material. Lengths in metres, in the lab frame of the sample
// (z along the cell axis). xray/ knows nothing of where a scene comes from.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace vmst::xray {

struct Sphere {
  double x = 0, y = 0, z = 0;  // centre [m]
  double radius = 0;           // outer radius [m]
  double inner_radius = 0;     // > 0 for a hollow sphere (a shell) [m]
  std::int32_t material = 0;   // index into Scene::materials
};

// A cylindrical shell about the z axis through (x, y), e.g. the glass capillary.
struct Tube {
  double x = 0, y = 0;
  double inner_radius = 0, outer_radius = 0;
  double z_min = 0, z_max = 0;
  std::int32_t material = 0;
};

// A solid cylinder about the z axis through (x, y) with radial vanes on its face towards the
// sample (vanes extend from z_face by vane_height, towards +z if faces_up). A vane, in its own
// frame (r from the axis along it, t across it): vane_inner_radius <= r <= vane_tip_radius
// (clipped to the piston's radius), |t| <= vane_thickness / 2, and over the last
// vane_point_length before the tip its half width narrows linearly to zero (0: a flat tip face).
// The defaults are plates from the axis to the piston's rim.
struct Piston {
  double x = 0, y = 0;
  double radius = 0;
  double z_min = 0, z_max = 0;
  bool faces_up = true;
  int vane_count = 0;
  double vane_height = 0, vane_thickness = 0;
  double vane_inner_radius = 0;
  double vane_tip_radius = std::numeric_limits<double>::infinity();
  double vane_point_length = 0;
  double angle = 0;  // rotation of the vane pattern about z [rad]
  std::int32_t material = 0;
};

struct Material {
  std::string name;        // e.g. "borosilicate", "KCl", "PEEK", "soda-lime glass"
  std::string formula;     // compound for xraylib, e.g. "KCl"
  double density = 0;      // [kg/m^3]
  double mu_effective = 0; // linear attenuation at the effective energy [1/m]; 0: from xraylib
                           // at BeamParams::effective_energy_keV (polychromatic mode always
                           // uses xraylib per energy bin)
};

struct Scene {
  std::vector<Material> materials;
  std::vector<Sphere> spheres;
  std::vector<Tube> tubes;
  std::vector<Piston> pistons;
};

}  // namespace vmst::xray
