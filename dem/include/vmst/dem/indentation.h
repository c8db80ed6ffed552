// Virtual nanoindentation of a single particle (chapter sections 2.1, 2.3.2, 2.3.3): the
// particle is pressed, displacement-controlled and quasi-statically, against a rigid flat
// (flat punch) or a sphere, held, and unloaded, in one or several cycles of growing depth.
// The contact law is called directly with a prescribed approach (no engine): the flat is the
// limit of a particle of infinite radius and mass (contact.h), so r_eff = R and m_eff = m.
//
// Output: the force-displacement curve as plain data, for the fits of
// vmst/analysis/indentation_fit.h. Displacement is the overlap xi [m]; force is F_n [N].
#pragma once

#include <string>
#include <vector>

#include "vmst/dem/contact/registry.h"

namespace vmst::dem {

enum class Indenter { kFlatPunch, kSphere };

enum class IndentationPhase { kLoad, kHold, kUnload };

struct IndentationParams {
  Indenter indenter = Indenter::kFlatPunch;
  double radius = 15e-6;           // particle radius R [m] (glass beads: x50 / 2)
  double density = 2230;           // particle density [kg/m3]
  double indenter_radius = 15e-6;  // sphere indenter only [m]
  // Turnaround depths of the cycles, increasing [m]; each cycle loads to its depth, holds,
  // and unloads until the force has fallen to unload_end_fraction of its peak (or the
  // contact opens), as an indenter's load-terminated retraction does.
  std::vector<double> peak_depths = {100e-9};
  double speed = 10e-9;             // indenter speed [m/s] (slow: damping forces negligible)
  double hold_time = 2;             // hold at each peak [s]
  int points_per_load = 200;        // samples on the first loading to the first peak
  int hold_points = 20;
  double unload_end_fraction = 0.1; // [-], in [0, 1)

  std::vector<std::string> validate() const;

  // Effective radius and mass of the contact [m], [kg].
  double r_eff() const;
  double m_eff() const;
};

struct IndentationCurve {
  std::vector<double> time;          // [s]
  std::vector<double> displacement;  // overlap xi [m]
  std::vector<double> force;         // F_n, positive compressive [N]
  std::vector<IndentationPhase> phase;
};

// Runs the protocol on one contact law (any PairModel of the registry: a material pair, or a
// wall entry for the flat punch). Throws std::invalid_argument listing every problem of p.
template <class Law>
IndentationCurve indent(const contact::PairModel<Law>& pair, const IndentationParams& p);

// --- implementation -----------------------------------------------------------------------

void throw_if_invalid(const IndentationParams& p);

template <class Law>
IndentationCurve indent(const contact::PairModel<Law>& pair, const IndentationParams& p) {
  throw_if_invalid(p);
  contact::PairKinematics kin;
  kin.n = Eigen::Vector3d::UnitZ();
  kin.v_t.setZero();
  kin.v_roll.setZero();
  kin.r_eff = p.r_eff();
  kin.m_eff = p.m_eff();
  contact::History history;
  IndentationCurve curve;
  double t = 0;
  bool is_open = false;

  // One sample at overlap xi reached at rate xi_dot after dt.
  const auto sample = [&](double xi, double xi_dot, double dt, IndentationPhase phase) {
    kin.xi = xi;
    kin.xi_dot = xi_dot;
    kin.dt = dt;
    kin.lever_i = p.radius - 0.5 * xi;
    kin.lever_j = p.indenter == Indenter::kSphere ? p.indenter_radius - 0.5 * xi : 0;
    t += dt;
    const contact::ContactForce c = contact::interact(pair, kin, history);
    is_open = !c.is_closed;
    curve.time.push_back(t);
    curve.displacement.push_back(xi);
    curve.force.push_back(c.is_closed ? c.f_n : 0.0);
    curve.phase.push_back(phase);
    return curve.force.back();
  };

  const double step = p.peak_depths.front() / p.points_per_load;
  const double dt = step / p.speed;
  double xi = 0;
  for (double peak : p.peak_depths) {
    // Load (first contact, or reload along the elastic branch and on into new plastic flow).
    // (less a rounding margin, so that the first peak takes exactly points_per_load samples)
    const int n_load = std::max(1, static_cast<int>(std::ceil((peak - xi) / step - 1e-9)));
    const double d = (peak - xi) / n_load;
    for (int i = 1; i <= n_load; ++i)
      sample(i == n_load ? peak : xi + i * d, p.speed, d / p.speed, IndentationPhase::kLoad);
    xi = peak;
    const double f_peak = curve.force.back();
    for (int i = 0; i < p.hold_points; ++i) sample(xi, 0, p.hold_time / p.hold_points, IndentationPhase::kHold);
    // Unload until the force falls to the end fraction (or the contact opens, or xi = 0).
    while (!is_open && xi > step) {
      xi -= step;
      if (sample(xi, -p.speed, dt, IndentationPhase::kUnload) <= p.unload_end_fraction * f_peak) break;
    }
    if (is_open) break;  // the history is gone; later cycles would start a new contact
  }
  return curve;
}

}  // namespace vmst::dem
