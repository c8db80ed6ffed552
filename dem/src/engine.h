// Internals shared by the step, the list build and the diagnostics (not a public header).
#pragma once

#include <omp.h>

#include <cmath>

#include "vmst/dem/step.h"

namespace vmst::dem {

void place_walls(const Model& model, const State& state, Workspace& ws);

// Offsets and velocities of the 27 periodic images (by image code) for the current box and
// Lees-Edwards state; update_images writes them into ws.image_shift and ws.image_velocity
// (lees_edwards.cpp).
void image_offsets(const Model& model, const State& state, std::vector<Eigen::Vector3d>& shift,
                   std::vector<Eigen::Vector3d>& velocity);
void update_images(const Model& model, const State& state, Workspace& ws);

// Periodic positions back into the box; a particle crossing a Lees-Edwards boundary moves by
// the offset along x and takes the velocity jump. Reduces the offset into [-L_x/2, L_x/2)
// and takes it as the new reference (lees_edwards.cpp). Only at a list build, so that image
// codes stay valid between builds.
void wrap_into_box(const Model& model, State& state);

// Kinematics of the pair (i, j) with separation vector d = x_i - x_j (image applied) and
// distance dist, in the conventions of contact.h; v_image is the velocity of j's image
// relative to j (zero but across a Lees-Edwards boundary).
[[gnu::always_inline]] inline contact::PairKinematics pair_kinematics(const ParticleState& p, std::uint32_t i, std::uint32_t j,
                                               const Eigen::Vector3d& d, double dist, double dt,
                                               const Eigen::Vector3d& v_image) {
  contact::PairKinematics k;
  const double ri = p.radius[i], rj = p.radius[j];
  k.n = d / dist;
  k.xi = ri + rj - dist;
  k.r_eff = ri * rj / (ri + rj);
  k.m_eff = p.mass[i] * p.mass[j] / (p.mass[i] + p.mass[j]);
  k.lever_i = ri - 0.5 * k.xi;
  k.lever_j = rj - 0.5 * k.xi;
  const Eigen::Vector3d wi(p.wx[i], p.wy[i], p.wz[i]), wj(p.wx[j], p.wy[j], p.wz[j]);
  const Eigen::Vector3d v_rel =
      Eigen::Vector3d(p.vx[i] - p.vx[j], p.vy[i] - p.vy[j], p.vz[i] - p.vz[j]) - v_image;
  k.xi_dot = -v_rel.dot(k.n);
  const Eigen::Vector3d v_c = v_rel - (k.lever_i * wi + k.lever_j * wj).cross(k.n);
  k.v_t = v_c - v_c.dot(k.n) * k.n;
  const Eigen::Vector3d dw = wi - wj;
  k.v_roll = -k.r_eff * k.n.cross(dw);
  k.v_twist = k.r_eff * k.n.dot(dw);
  k.dt = dt;
  return k;
}

// Kinematics of particle i against a wall surface (infinite radius and mass).
[[gnu::always_inline]] inline contact::PairKinematics wall_kinematics(const ParticleState& p, std::uint32_t i, const WallGeometry& g,
                                               const PlacedFeature& wall, double dt) {
  contact::PairKinematics k;
  const double ri = p.radius[i];
  k.n = g.normal;
  k.xi = ri - g.distance;
  k.r_eff = ri;
  k.m_eff = p.mass[i];
  k.lever_i = ri - 0.5 * k.xi;  // as for a pair whose partner's radius goes to infinity
  k.lever_j = 0;
  const Eigen::Vector3d wi(p.wx[i], p.wy[i], p.wz[i]), ww(0, 0, wall.angular_velocity);
  const Eigen::Vector3d v_rel = Eigen::Vector3d(p.vx[i], p.vy[i], p.vz[i]) - wall.velocity_at(g.point - 0.5 * k.xi * g.normal);
  k.xi_dot = -v_rel.dot(k.n);
  const Eigen::Vector3d v_c = v_rel - (k.lever_i * wi).cross(k.n);
  k.v_t = v_c - v_c.dot(k.n) * k.n;
  const Eigen::Vector3d dw = wi - ww;
  k.v_roll = -k.r_eff * k.n.cross(dw);
  k.v_twist = k.r_eff * k.n.dot(dw);
  k.dt = dt;
  return k;
}

}  // namespace vmst::dem
