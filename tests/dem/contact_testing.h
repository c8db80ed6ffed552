// Test helpers for the contact laws: two rigid spheres integrated under one contact, with the
// kinematics computed as contact.h defines them (the pair loop's job, written here again so
// that the laws are tested on their own).
#pragma once

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "vmst/dem/contact/registry.h"

namespace vmst::dem::contact::testing {

struct Body {
  Eigen::Vector3d x = Eigen::Vector3d::Zero();
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  double radius = 0;
  double mass = 0;
  double inertia() const { return 0.4 * mass * radius * radius; }
};

inline Body sphere(double radius, double density) {
  Body b;
  b.radius = radius;
  b.mass = density * 4.0 / 3.0 * M_PI * radius * radius * radius;
  return b;
}

// PairKinematics of i against j, per the conventions of contact.h.
inline PairKinematics kinematics(const Body& i, const Body& j, double dt) {
  PairKinematics k;
  const Eigen::Vector3d rij = i.x - j.x;
  const double dist = rij.norm();
  k.n = rij / dist;
  k.xi = i.radius + j.radius - dist;
  const Eigen::Vector3d v_rel = i.v - j.v;
  k.xi_dot = -k.n.dot(v_rel);
  k.r_eff = i.radius * j.radius / (i.radius + j.radius);
  k.m_eff = i.mass * j.mass / (i.mass + j.mass);
  k.lever_i = i.radius - 0.5 * k.xi;
  k.lever_j = j.radius - 0.5 * k.xi;
  const Eigen::Vector3d v_c =
      v_rel + i.w.cross(-k.lever_i * k.n) - j.w.cross(k.lever_j * k.n);
  k.v_t = v_c - k.n * k.n.dot(v_c);
  k.v_roll = -k.r_eff * (k.n.cross(i.w) - k.n.cross(j.w));
  k.v_twist = k.r_eff * k.n.dot(i.w - j.w);
  k.dt = dt;
  return k;
}

inline double kinetic_energy(const Body& b) {
  return 0.5 * b.mass * b.v.squaredNorm() + 0.5 * b.inertia() * b.w.squaredNorm();
}

// Two spheres and one contact, advanced by the kick-drift-kick scheme DEM codes use
// (velocity-dependent forces see the half-step velocities).
template <class Law>
struct TwoBody {
  PairModel<Law> model;
  Body i, j;
  double dt = 0;
  History history;
  ContactForce last;
  Eigen::Vector3d external_i = Eigen::Vector3d::Zero();  // extra force on i [N]

  void kick() {
    const Eigen::Vector3d f = last.force + external_i;
    i.v += 0.5 * dt * f / i.mass;
    j.v -= 0.5 * dt * last.force / j.mass;
    i.w += 0.5 * dt * last.torque_i / i.inertia();
    j.w += 0.5 * dt * last.torque_j / j.inertia();
  }

  void evaluate() {
    const PairKinematics k = kinematics(i, j, dt);
    if (k.xi > 0 || history.is_touching) {
      last = interact(model, k, history);
    } else {
      last = ContactForce{};
    }
  }

  void step() {
    kick();
    i.x += dt * i.v;
    j.x += dt * j.v;
    evaluate();
    kick();
  }

  double energy() const {
    return kinetic_energy(i) + kinetic_energy(j) + elastic_energy(model, kinematics(i, j, dt), history);
  }
};

}  // namespace vmst::dem::contact::testing
