// The immutable description of a DEM run (parameters, walls, contact laws), after MuJoCo's
// model/data split: step() takes the Model as const and the State as mutable.
// Every parameter struct is a plain aggregate in SI with defaults and a validate() that
// returns every problem.
#pragma once

#include <Eigen/Core>

#include <array>
#include <string>
#include <vector>

#include "vmst/dem/contact/registry.h"
#include "vmst/dem/walls.h"

namespace vmst::dem {

// The simulation box. Periodic directions have period hi - lo; in the others [lo, hi] bounds
// the neighbour grid and a particle whose centre leaves it has left the cell. dimension = 2
// freezes z, vz, wx and wy (disks in the xy plane; the 2D cells of issue 8).
struct Domain {
  Eigen::Vector3d lo = Eigen::Vector3d::Zero();
  Eigen::Vector3d hi = Eigen::Vector3d::Constant(1e-3);
  std::array<bool, 3> is_periodic{false, false, false};
  int dimension = 3;
  // Lees-Edwards in y: the y images are sheared along x by State::lees_edwards (needs x and y
  // periodic). Walls see plain periodic images; the 2D caking cell has none.
  bool is_lees_edwards = false;

  Eigen::Vector3d length() const { return hi - lo; }
  std::vector<std::string> validate() const;
};

// Periodic image codes of the neighbour list: code = 9 (sx + 1) + 3 (sy + 1) + (sz + 1) with
// s in {-1, 0, 1} means that the partner is taken at x_j + s * length (plus sy times the
// Lees-Edwards offset along x, see State::lees_edwards).
constexpr int image_code(int sx, int sy, int sz) { return 9 * (sx + 1) + 3 * (sy + 1) + (sz + 1); }
constexpr int kNoImage = image_code(0, 0, 0);

struct IntegrationParams {
  double time_step = 0;  // dt [s]; 0: choose it as time_step_fraction * the shortest collision time
  double time_step_fraction = 0.05;    // of the collision time of the stiffest contact
  double collision_velocity = 0.1;     // impact speed for the (rate-dependent) Hertz collision time [m/s]
  Eigen::Vector3d gravity = Eigen::Vector3d(0, 0, -9.81);  // [m/s^2]

  std::vector<std::string> validate() const;
};

struct NeighborParams {
  double skin = 3e-6;     // added to r_i + r_j for the list cutoff [m]; rebuild after skin/2 of travel
  int reorder_every = 20; // reorder particles in cell order every k-th list build (0: never)

  std::vector<std::string> validate() const;
};

struct FailureParams {
  double max_overlap_fraction = 0.05;  // overlap limit as a fraction of the smaller diameter
  double max_radius = 0;  // > 0: a particle whose centre is farther from the z axis has left the cell [m]
  bool keep_last_good = true;          // run() restores the last good state on a failure

  std::vector<std::string> validate() const;
};

struct Model {
  Domain domain;
  IntegrationParams integration;
  NeighborParams neighbor;
  FailureParams failure;
  contact::ContactModel laws;        // contact laws per material pair and against walls (registry.h)
  std::vector<WallBody> bodies;      // rigid walls; State::walls holds their kinematics
  std::vector<WallFeature> features; // their surfaces

  // Every problem of every part; `particles_max_diameter` checks the grid against the box.
  std::vector<std::string> validate(double particles_max_diameter) const;
};

}  // namespace vmst::dem
