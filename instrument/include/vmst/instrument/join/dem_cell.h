// The DEM torsion cell (dem/) as the instrument's Cell: prepared by sieving (pouring from a
// lattice) from the protocol's seed and settled, then driven through the Plant calls. The
// protocol's model and preparation effects (effects.h, SampleModel) change the model before the pour. Glass
// beads contact by model 1 (Hertz with adhesion), KCl by model 3 (elastoplastic, adhesion turning
// into cement). The contacts are softened within DESIGN.md section 3's rule: the stiffness is
// chosen so that the typical overlap at the protocol's highest stress is `overlap_fraction` x50
// (k_n/(P x50) is reported), never stiffer than the material.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "vmst/dem/cells.h"
#include "vmst/instrument/preset.h"
#include "vmst/instrument/run.h"

namespace vmst::instrument::join {

struct DemCellParams {
  double overlap_fraction = 5e-4;      // typical overlap / x50 at the highest stress [-] (<= 1e-3)
  double fill_gravity = 3000;          // gravity while the poured bed settles [m/s^2] (then 9.81)
  double settled_kinetic_energy = 1e-17;  // per particle, ends the settling [J] (~1 mm/s for x50)
  std::int64_t max_fill_steps = 2000000;  // a guard: a bed still moving after it is an error
  bool pour = true;                    // false: a checkpoint will restore the cell's state (one
                                       // fill step, no report of a bed that is not the sample)
  double pour_speed = 1;               // the beads leave the sieve with this speed [m/s]
  double packing_relax_fall = 0.5;     // a measured packing relaxes under gravity as long as a bead
                                       // takes to fall this fraction of x50 [-]
  double approach_speed = 0.05;        // upper piston lowered onto the bed at this speed [m/s]
  int threads = 0;                     // DEM threads; 0: dem's choice
  double time_compression = 1;         // the run's clock: material times (KCl's t_c) divided by it

  std::vector<std::string> validate() const;
};

// The chosen contact softening, for the run summary and the session's parameters.
struct DemCellFigures {
  std::size_t particles = 0;
  MaterialKind material = MaterialKind::glass_beads;  // of the beads (the scanner's attenuation)
  std::string contact_law;      // hertz_adhesive (glass, model 1) or elastoplastic_cement (KCl, model 3)
  double caking_time = 0;       // model 3's t_c in simulated time [s]; 0 for model 1
  double gravity = 9.81;        // after the fill [m/s^2]
  double e_el = 0;              // Hertz modulus used (KCl: of walls and friction) [Pa]
  double stiffness = 0;         // k_n = 4/3 E_el x50/2 [N/m]
  double stiffness_ratio = 0;   // k_n / (P_max x50)
  double time_step = 0;         // DEM dt [s]
  double fill_height = 0;       // settled bed height [m]
  double lower_face = 0;        // the lower piston's face, which does not move [m]
  int vane_count = 0;           // radial vanes per piston face (the segmentation sets them aside)
  dem::VaneOutline vane;        // their shape, as the DEM builds them (the scene draws it)
  std::int64_t fill_steps = 0;  // pour + settle + piston approach
  double fill_overlap = 0;      // deepest overlap in the pour and settling, of the smaller diameter
};

// The protocol's size distribution as the DEM draws the diameters from it.
dem::SizeDistribution dem_sizes(const SizeDistribution& size);

// The torsion cell the DEM builds for the protocol's sample in the cell `scaled` describes: the
// chapter's gap and vanes scaled with the cell (upper_z: the planned fill height).
dem::TorsionCellGeometry cell_geometry(const Protocol& protocol, const ScaledExperiment& scaled);

class DemCell final : public Cell {
 public:
  // Pours and settles the sample of `protocol` in the cell `scaled` describes. Throws
  // std::invalid_argument for bad parameters, std::runtime_error when the DEM fails.
  DemCell(const Protocol& protocol, const ScaledExperiment& scaled, const DemCellParams& params);
  // Starts from `packing` instead of a pour (the particles of a measured tomogram placed in this
  // cell's frame without overlaps, initial_packing.h): beads of the protocol's material, ids
  // 0..N-1 in the table's order, relaxed briefly under gravity, then the upper piston is lowered
  // onto them as after a pour (the protocol's load then finishes the relaxation).
  DemCell(const Protocol& protocol, const ScaledExperiment& scaled, const DemCellParams& params,
          const analysis::ParticleTable& packing);

  double normal_force() const override;
  double torque() const override;
  double piston_gap() const override;
  double upper_angle() const override;
  double lower_angle() const override;
  void set_piston_velocity(double velocity) override;
  void set_angular_velocities(double upper, double lower, const RotationAxis& axis) override;
  void advance(double dt) override;
  void rest(double dt) override;
  analysis::ParticleTable particles() const override;
  std::vector<std::uint8_t> save() const override;
  void restore(std::span<const std::uint8_t> bytes) override;

  const DemCellFigures& figures() const { return figures_; }
  const dem::TorsionCellGeometry& geometry() const { return geometry_; }
  double time_step() const { return workspace_.time_step; }
  // Heights of the piston faces now [m] (the scanner draws the pistons).
  double lower_face() const;
  double upper_face() const;
  // Where the capillary's and the upper piston's axes are now (x, y) [m]: off the cell axis once
  // they have turned about an axis that is off it (the rotation-axis effect).
  std::array<double, 2> cylinder_centre() const;
  std::array<double, 2> upper_centre() const;

 private:
  // Settles what make_cell built (a pour, or a packing when `has_packing`), then lowers the piston.
  void prepare(const Protocol& protocol, const ScaledExperiment& scaled, const DemCellParams& params,
               bool has_packing);
  void run_steps(std::int64_t steps);

  DemCellFigures figures_;            // before cell_: make_cell fills it
  dem::TorsionCellGeometry geometry_;  // as asked of dem (the pistons then move)
  dem::TorsionCell cell_;
  dem::Workspace workspace_;
};

}  // namespace vmst::instrument::join
