// Ready-made cells: the torsional shear cell filled by pouring under gravity, and the
// plane-shear calibration cell. Both are reproducible from their seed (sizes and positions
// are drawn from it; the dynamics are deterministic, see step.h).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "vmst/dem/model.h"
#include "vmst/dem/size_distribution.h"
#include "vmst/dem/state.h"
#include "vmst/dem/step.h"
#include "vmst/dem/walls.h"

namespace vmst::dem {

// Particles rain from a jittered lattice above the lower piston (the sieve), fall under
// gravity into the cylinder and settle. The upper piston waits above the pour column; the
// controller lowers it afterwards.
struct TorsionCellParams {
  TorsionCellGeometry geometry;
  SizeDistribution sizes;
  std::size_t particle_count = 2000;
  double density = 2500;             // [kg/m^3] (glass)
  std::int32_t particle_material = 0;
  double upper_piston_mass = 0;      // > 0: the upper piston is force-controlled along z
  double lattice_spacing = 1.1;      // of the largest diameter
  double initial_speed = 0.01;       // random initial velocities up to this [m/s], for a loose pour
  double pour_speed = 0.1;           // downward speed the particles leave the sieve with [m/s]
  std::uint64_t seed = 1;

  std::vector<std::string> validate() const;
};

struct TorsionCell {
  Model model;
  State state;
  TorsionCellBodies bodies;
};

// The cell with its particles in the pour column (not yet settled). The upper piston face
// and the domain top are set above the column; `laws` are the contact laws to use.
TorsionCell make_torsion_cell(const TorsionCellParams& params, const contact::ContactModel& laws);

struct PlaneShearCellParams {
  PlaneShearGeometry geometry;
  SizeDistribution sizes;
  std::size_t particle_count = 1000;
  double density = 2500;
  std::int32_t particle_material = 0;
  double upper_wall_mass = 1e-6;     // [kg], of the force-controlled upper wall
  double lattice_spacing = 1.1;
  std::uint64_t seed = 1;

  std::vector<std::string> validate() const;
};

struct PlaneShearCell {
  Model model;
  State state;
  PlaneShearBodies bodies;
};

// Particles on a jittered lattice between the walls; gravity off (the normal load is the
// upper wall's applied force, set by the caller in State::walls[bodies.upper].applied_force).
PlaneShearCell make_plane_shear_cell(const PlaneShearCellParams& params, const contact::ContactModel& laws);

// A bed on a floor in a box periodic in x and y (the benchmark packing; the peer codes'
// reference case): spheres on a jittered simple cubic lattice of nx x ny x nz sites, a
// frictional floor at z = 0, open top, gravity along -z (100 g keeps it loaded).
struct BedParams {
  int nx = 20, ny = 20, nz = 25;
  double spacing = 1.15;        // lattice spacing in largest diameters
  SizeDistribution sizes;       // uniform 27-32 um
  double density = 2500;
  double gravity = 981;         // [m/s^2]
  std::uint64_t seed = 1;

  std::vector<std::string> validate() const;
};

struct Bed {
  Model model;
  State state;
};

Bed make_bed(const BedParams& params, const contact::ContactModel& laws);

// Runs until the kinetic energy per particle falls below `kinetic_energy_per_particle` [J]
// (checked every `check_every` steps) or `max_steps` are done. Returns the run report.
RunReport settle(const Model& model, State& state, Workspace& workspace, std::int64_t max_steps,
                 double kinetic_energy_per_particle, std::int64_t check_every = 100);

}  // namespace vmst::dem
