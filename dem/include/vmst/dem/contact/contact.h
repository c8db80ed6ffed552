// The interface between the pair loop and the contact laws (DESIGN.md section 3).
//
// Conventions (after Luding 2008, "Cohesive, frictional powders: contact models for tension"):
// - n is the unit normal pointing from particle j to particle i: n = (r_i - r_j) / |r_i - r_j|.
// - xi = (d_i + d_j)/2 - |r_i - r_j| is the overlap; xi > 0 when the spheres touch.
// - Every force and torque below acts on particle i; particle j receives the opposite force,
//   the opposite rolling and twisting torques, and its own tangential torque -l_j n x f_t.
// - A wall is the limit of a particle of infinite radius and mass (r_eff = r_i, m_eff = m_i).
//
// The pair loop fills PairKinematics, calls the law for the normal force and the shared
// friction code for the tangential, rolling and twisting parts, and applies ContactForce.
#pragma once

#include <Eigen/Core>

namespace vmst::dem::contact {

// Geometry and relative motion of one pair at the current step, as the pair loop sees it.
struct PairKinematics {
  Eigen::Vector3d n;         // unit normal from j to i
  double xi = 0;             // overlap [m]; negative while an open cohesive contact persists
  double xi_dot = 0;         // rate of overlap [m/s]; positive when approaching
  double r_eff = 0;          // d_i d_j / (2 (d_i + d_j)) [m]
  double m_eff = 0;          // m_i m_j / (m_i + m_j) [kg]
  double lever_i = 0;        // distance from centre of i to the contact point, r_i - xi/2 [m]
  double lever_j = 0;        // same for j [m]
  Eigen::Vector3d v_t;       // tangential velocity of i relative to j at the contact point [m/s]
  Eigen::Vector3d v_roll;    // rolling velocity -r_eff (n x w_i - n x w_j) [m/s]
  double v_twist = 0;        // twisting velocity r_eff n . (w_i - w_j) [m/s]
  double dt = 0;             // time step [s]
};

// What a contact remembers between steps. Stored per contact; survives neighbour-list
// rebuilds and particle reordering. Must be the same whichever of the pair is "i".
struct History {
  Eigen::Vector3d tangential_spring = Eigen::Vector3d::Zero();  // [m], in the tangent plane
  Eigen::Vector3d rolling_spring = Eigen::Vector3d::Zero();     // [m]
  double twisting_spring = 0;                                   // [m], along n
  double age = 0;       // t_k: time since the contact formed [s]
  double xi_max = 0;    // largest overlap reached [m] (plasticity, cementation area)
  double xi_plastic = 0;  // residual plastic overlap of the elastoplastic law [m]
  bool is_touching = false;  // false: a fresh record (no contact formed yet)
};

// The same record seen with i and j exchanged: the tangential spring is a displacement of i
// relative to j and changes sign; the rolling and twisting springs are invariant (their
// velocities are). The pair loop applies this if it ever presents a pair in the other order.
inline History swapped(const History& h) {
  History s = h;
  s.tangential_spring = -h.tangential_spring;
  return s;
}

// The normal part of a law: the force along n and the adhesion that sets the friction
// thresholds |F_n + F_adh| and decides when a cohesive contact opens for good.
struct NormalForce {
  double f_n = 0;      // force along n on i [N]; positive pushes i away from j
  double f_adh = 0;    // current adhesion strength F_adh >= 0 [N]
  bool is_closed = true;  // false: the contact has broken and its history is to be dropped
};

// Size scales of the packing that some laws normalise by (from the size distribution).
struct PackingScales {
  double mean_diameter = 30e-6;  // <d> [m]
  double mean_r_eff = 7.5e-6;    // <r_eff> over contacts [m]; <d>/4 for a monodisperse packing
};

// Everything the pair loop applies to particle i (j gets the counterparts, see above).
struct ContactForce {
  Eigen::Vector3d force = Eigen::Vector3d::Zero();          // on i [N]
  Eigen::Vector3d torque_i = Eigen::Vector3d::Zero();       // on i [N m], all parts
  Eigen::Vector3d torque_j = Eigen::Vector3d::Zero();       // on j [N m], all parts
  double f_n = 0;          // normal component, for stress and diagnostics [N]
  bool is_closed = true;   // false: drop the history, the pair has separated
};

}  // namespace vmst::dem::contact
