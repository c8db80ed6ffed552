// Shared set-ups of the engine tests: contact laws and small systems.
#pragma once

#include <Eigen/Core>

#include <cmath>

#include "vmst/dem/contact/registry.h"
#include "vmst/dem/model.h"
#include "vmst/dem/state.h"
#include "vmst/dem/step.h"

namespace vmst::dem::testing {

// Friction switched off entirely (no springs, no thresholds).
inline contact::FrictionParams frictionless() {
  contact::FrictionParams f;
  f.mu = 0, f.mu_r = 0, f.mu_r_load = 0, f.mu_o = 0;
  f.gamma_t_ratio = 0, f.gamma_r_ratio = 0, f.gamma_o_ratio = 0;
  return f;
}

// One material with the Hertz law (model 1) and no adhesion.
inline contact::ContactModel hertz_laws(double e_el, double damping, const contact::FrictionParams& friction) {
  contact::ContactLawParams<contact::HertzAdhesiveParams> params;
  contact::MaterialParams<contact::HertzAdhesiveParams> material;
  material.normal.e_el = e_el;
  material.normal.damping = damping;
  material.normal.f_adh = 0;
  material.friction = friction;
  params.materials.push_back(material);
  return contact::make_contact_model(params);
}

// A model with no walls in a box [0, L]^3 (periodic where asked), no gravity.
inline Model box_model(const contact::ContactModel& laws, double length, bool is_periodic, double time_step) {
  Model model;
  model.laws = laws;
  model.domain.lo = Eigen::Vector3d::Zero();
  model.domain.hi = Eigen::Vector3d::Constant(length);
  model.domain.is_periodic = {is_periodic, is_periodic, is_periodic};
  model.integration.time_step = time_step;
  model.integration.gravity = Eigen::Vector3d::Zero();
  return model;
}

inline Eigen::Vector3d position(const ParticleState& p, std::size_t i) { return {p.x[i], p.y[i], p.z[i]}; }
inline Eigen::Vector3d velocity(const ParticleState& p, std::size_t i) { return {p.vx[i], p.vy[i], p.vz[i]}; }
inline Eigen::Vector3d spin(const ParticleState& p, std::size_t i) { return {p.wx[i], p.wy[i], p.wz[i]}; }

inline std::size_t index_of(const ParticleState& p, std::uint64_t id) {
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.id[i] == id) return i;
  return p.size();
}

}  // namespace vmst::dem::testing

namespace vmst::dem::testing {

// A fixed floor (plane z = 0, normal +z) in a box [-L, L]^2 x [-L, 2L], gravity `gravity`.
inline Model floor_model(const contact::ContactModel& laws, double length, double time_step,
                         const Eigen::Vector3d& gravity, std::vector<WallState>& walls) {
  Model model;
  model.laws = laws;
  model.domain.lo = Eigen::Vector3d(-length, -length, -length);
  model.domain.hi = Eigen::Vector3d(length, length, 2 * length);
  model.integration.time_step = time_step;
  model.integration.gravity = gravity;
  model.bodies.push_back({.name = "floor"});
  WallFeature floor;
  floor.kind = WallFeature::Kind::plane;
  floor.body = 0;
  model.features.push_back(floor);
  walls.assign(1, WallState{});
  return model;
}

}  // namespace vmst::dem::testing
