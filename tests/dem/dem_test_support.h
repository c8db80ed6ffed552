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

#include "vmst/dem/cells.h"

namespace vmst::dem::testing {

// Glass-like beads with a reduced modulus (E_el = 1e7 Pa) and the friction springs scaled
// with it (k = 2/7 * 4/3 E_el x50/2), the settings of the benchmark beds.
inline contact::ContactModel soft_glass_laws(double damping = 0.5, double mu = 0.5) {
  const double e_el = 1e7, k = 2.0 / 7.0 * 4.0 / 3.0 * e_el * 15e-6;
  contact::FrictionParams f;
  f.k_t = f.k_r = f.k_o = k;
  f.mu = mu;
  f.mu_r = 0.05, f.mu_r_load = 0, f.mu_o = 0.5;
  return hertz_laws(e_el, damping, f);
}

// A small torsional cell (R = 0.2 mm) with `n` beads of 27-32 um in the pour column, 100 g.
inline TorsionCell small_torsion_cell(std::size_t n, std::uint64_t seed) {
  TorsionCellParams params;
  params.geometry.cylinder_radius = 0.2e-3;
  params.geometry.gap = 0.03e-3;
  params.geometry.vane_height = 30e-6;
  params.geometry.vane_thickness = 20e-6;
  params.geometry.upper_z = 0.5e-3;  // raised further if the pour column reaches it
  params.particle_count = n;
  params.pour_speed = 0.5;
  params.seed = seed;
  TorsionCell cell = make_torsion_cell(params, soft_glass_laws());
  cell.model.integration.gravity = Eigen::Vector3d(0, 0, -981);
  cell.model.integration.time_step = 2e-7;
  return cell;
}

}  // namespace vmst::dem::testing
