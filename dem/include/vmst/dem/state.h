// Mutable state of a DEM run. Particles are a structure of arrays (one vector per quantity)
// so that the hot loops stream through memory. Index order changes (spatial reordering);
// `id` is the stable identity of a particle and never changes.
//
// Everything a restarted run needs to continue bitwise is here: particles, the contact list
// with its history (the list order fixes the force summation order), the walls' kinematics
// and the step counter. Scratch space lives in Workspace (step.h).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "vmst/dem/contact/contact.h"

namespace vmst::dem {

struct ParticleState {
  std::vector<std::uint64_t> id;
  std::vector<double> x, y, z;        // position [m]
  std::vector<double> vx, vy, vz;     // velocity [m/s]
  std::vector<double> wx, wy, wz;     // angular velocity [rad/s]
  std::vector<double> fx, fy, fz;     // force of the last step, gravity included [N]
  std::vector<double> tx, ty, tz;     // torque of the last step [N m]
  std::vector<double> radius;         // [m]
  std::vector<double> mass;           // [kg]
  std::vector<double> inv_inertia;    // 1 / moment of inertia [1/(kg m^2)]
  std::vector<std::int32_t> material; // index into the material table of the contact laws
  std::vector<double> x_ref, y_ref, z_ref;  // positions at the last neighbour-list build [m]

  std::size_t size() const { return id.size(); }
  // Appends a particle at rest; a solid sphere of density `density` [kg/m^3].
  void add_sphere(std::uint64_t stable_id, const Eigen::Vector3d& position, double sphere_radius, double density,
                  std::int32_t material_index = 0);
  // Applies the permutation: new index k holds the particle that was at order[k].
  void permute(std::span<const std::uint32_t> order, std::vector<double>& scratch_d,
               std::vector<std::uint64_t>& scratch_id, std::vector<std::int32_t>& scratch_i);
  std::uint64_t max_id() const;  // 0 when empty
};

// The neighbour list is a half list by stable id: the pair (i, j) is stored under the owner i
// with id_i < id_j, in CSR form, so that every history is oriented the same way whatever the
// index order. A list entry is a candidate within the cutoff r_i + r_j + skin at the last
// build; its history is a fresh record until the pair first touches.
struct ContactList {
  std::vector<std::uint32_t> offsets;   // size N + 1
  std::vector<std::uint32_t> partner;   // index j of each entry
  std::vector<std::uint8_t> image;      // periodic image code of j (see Domain::shift)
  std::vector<contact::History> history;
  std::vector<Eigen::Vector3d> force;   // contact force on the owner in the last step [N] (diagnostics)

  // Particle-wall candidates: particle index, wall feature index (Model::walls), history.
  std::vector<std::uint32_t> wall_particle;
  std::vector<std::uint32_t> wall_feature;
  std::vector<contact::History> wall_history;
  std::vector<Eigen::Vector3d> wall_force;  // on the particle in the last step [N]

  std::int64_t builds = 0;  // number of builds so far (reordering every k-th)

  std::size_t size() const { return partner.size(); }
};

// Kinematics of one rigid wall body (the cylinder, a piston, a shear plate): the controller
// writes velocity and angular velocity (or, on force-controlled axes, the applied force);
// step() integrates position and angle and writes the load the particles exert.
struct WallState {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // offset of the body frame [m]
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // [m/s]
  double angle = 0;                                    // rotation about the cell axis z [rad]
  double angular_velocity = 0;                         // about z [rad/s]
  Eigen::Vector3d applied_force = Eigen::Vector3d::Zero();  // external force on force-controlled axes [N]
  // Outputs of the last step: what the particles exert on the body. The torque is taken about
  // the body's origin (its position), which for the torsional cell is on the cell axis.
  Eigen::Vector3d force = Eigen::Vector3d::Zero();   // [N]
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();  // [N m]
  // Reference for the neighbour-list displacement criterion.
  Eigen::Vector3d position_ref = Eigen::Vector3d::Zero();
  double angle_ref = 0;
};

// Lees-Edwards boundary in y (Domain::is_lees_edwards): the periodic image of the cell at
// +L_y sits `offset` further along x and moves at `velocity` along x relative to the cell, so
// a particle crossing the top re-enters at the bottom shifted by -offset with v_x - velocity.
// step() advances the offset; the driver sets the velocity (gamma_dot L_y).
struct LeesEdwardsState {
  double offset = 0;      // [m]; reduced into [-L_x/2, L_x/2) at each list build
  double velocity = 0;    // [m/s]
  double offset_ref = 0;  // offset at the last list build (the rebuild criterion)
};

struct State {
  ParticleState particles;
  ContactList contacts;
  std::vector<WallState> walls;  // one per Model::bodies entry
  LeesEdwardsState lees_edwards;
  double time = 0;               // simulated time [s]
  std::int64_t step = 0;
};

}  // namespace vmst::dem
