// Diagnostics of a State: energies, coordination, the Love-Weber stress tensor, contact ages.
// They read what the last step stored (per-contact forces, histories); they change nothing.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <vector>

#include "vmst/dem/model.h"
#include "vmst/dem/state.h"

namespace vmst::dem {

struct DiagnosticsOptions {
  double volume = 0;        // for the stress tensor [m^3]; 0: the domain's volume (area x 1 in 2D)
  double caking_time = 0;   // t_c [s]: contacts older than this are caked; 0: none counted
  double age_bin_width = 0; // [s]; 0: no histogram
  int age_bins = 20;
  int slabs = 0;            // touching and caked pairs counted per slab of equal height in y; 0: none
};

struct Diagnostics {
  double kinetic_energy = 0;     // translational [J]
  double rotational_energy = 0;  // [J]
  double elastic_energy = 0;     // normal springs of touching pairs and wall contacts [J]
  double gravity_energy = 0;     // -sum m g . x [J], so the sum of the four is conserved without damping
  std::size_t particles = 0;
  std::size_t touching_pairs = 0, touching_walls = 0;
  std::size_t caked_pairs = 0;   // touching pairs older than t_c
  double coordination = 0;       // Z = 2 touching pairs / particles (walls not counted)
  Eigen::Matrix3d stress = Eigen::Matrix3d::Zero();  // Love-Weber, compression positive [Pa]
  std::vector<std::size_t> age_histogram;  // touching pairs by age, bins of age_bin_width
  // By the slab (from the domain's bottom) holding the pair's midpoint, wrapped into the domain.
  std::vector<std::size_t> touching_by_slab, caked_by_slab;
  double caked_fraction = 0;     // touching pairs older than t_c / touching pairs
  double pressure = 0;           // trace of the stress / dimension [Pa]

  double total_energy() const { return kinetic_energy + rotational_energy + elastic_energy + gravity_energy; }
};

Diagnostics diagnose(const Model& model, const State& state, const DiagnosticsOptions& options = {});

// The clusters of particles joined by caked contacts (touching pairs older than t_c), across
// periodic boundaries too: their sizes in particles, largest first. A particle without a caked
// contact belongs to none.
std::vector<std::size_t> caked_clusters(const State& state, double caking_time);

// Inertial number I = gamma_dot d / sqrt(P / rho) of a sheared packing (DESIGN.md section 3):
// quasi-static when I < ~1e-3.
double inertial_number(double shear_rate, double diameter, double pressure, double density);

}  // namespace vmst::dem
