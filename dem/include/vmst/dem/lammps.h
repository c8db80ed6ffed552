// The bridge to the peer code LAMMPS for the speed comparison (issue 3): the reference
// granular settings in LAMMPS's own terms, the vmst laws with the same physics, and a LAMMPS
// data file and input script for the same bed. Nothing here runs LAMMPS.
//
// LAMMPS `pair_style granular` hertz/material E nu with `damping viscoelastic` (eta_n0),
// `tangential mindlin` (k_t = 8 G_eff a, a = sqrt(R delta)), `rolling sds` and `twisting
// marshall` map onto model 1 with the friction of friction.h as follows:
//   E_el = E / (2 (1 - nu^2))                                  (identical Hertz force)
//   damping = eta_n0 sqrt(m_eff R) / sqrt(4/3 E_el)            (identical for the mean pair)
//   k_t = 8 G_eff a_ref, G_eff = E / (4 (1 + nu) (2 - nu))     (Mindlin linearised at delta_ref)
//   k_r, gamma_r, mu_r as given (same SDS form); twisting from Marshall's k = k_t a^2 / 2,
//   threshold 2/3 mu a, converted to the lever r_eff of friction.h.
#pragma once

#include <string>

#include "vmst/dem/contact/registry.h"
#include "vmst/dem/state.h"
#include "vmst/dem/model.h"

namespace vmst::dem {

struct LammpsGranular {
  double youngs_modulus = 1e7;  // E [Pa] (reduced, as in the reference runs)
  double poisson_ratio = 0.25;
  double eta_n0 = 1e12;         // viscoelastic damping prefactor [1/(m s)]
  double mu = 0.5;
  double k_roll = 1, gamma_roll = 1e-6, mu_roll = 0.05;  // [N/m], [kg/s], [-]
  double time_step = 2e-7;      // [s]
  double skin = 3e-6;           // [m]
  // The pair at which the a-dependent LAMMPS quantities are matched.
  double mean_diameter = 29.5e-6, density = 2500;
  double reference_overlap = 1.2e-7;  // working overlap of the loaded bed [m]
};

// The vmst contact laws with the same physics (see above).
contact::ContactModel equivalent_laws(const LammpsGranular& settings);

// The `pair_coeff` model string, also used for the floor (`fix wall/gran granular ...`).
std::string lammps_model(const LammpsGranular& settings);

// A LAMMPS data file (atom_style sphere) with the particles, velocities and the domain of `model`
// (floor at z = 0).
std::string lammps_data_file(const Model& model, const State& state);

// An input script that reads `data_file`, applies `settings` with the floor and gravity of
// `model`, runs `warmup` untimed steps and then `steps` timed ones (the second "Loop time").
std::string lammps_input(const LammpsGranular& settings, const Model& model, const std::string& data_file,
                         int warmup, int steps);

}  // namespace vmst::dem
