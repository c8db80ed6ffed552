// The contact laws of a protocol material (glass beads: model 1, Hertz with adhesion; KCl:
// model 3, elastoplastic with adhesion turning into cement), softened within DESIGN.md section
// 3's rule: the typical overlap at the highest stress is `overlap_fraction` x50, yet stiff enough
// for the pour's impacts and never stiffer than the material. Shared by the torsion cell of a run
// (dem_cell.h) and the plane-shear calibration (calibration.h), so both see the same powder.
#pragma once

#include <string>

#include "vmst/dem/contact/registry.h"
#include "vmst/instrument/effects.h"
#include "vmst/instrument/protocol.h"

namespace vmst::instrument::join {

struct MaterialLawsInput {
  double x50 = 30e-6;             // median diameter [m]
  double highest_stress = 500;    // the stiffness is softened for this stress [Pa]
  double overlap_fraction = 5e-4; // typical overlap / x50 at the highest stress
  // The pour's hardest impact: the contacts are kept stiff enough that two x50 beads meeting at
  // this speed overlap by at most 4 % of x50 (glass) or 2 % (KCl, whose linear loading does not
  // stiffen in a hard impact) [m/s] (0: no impacts).
  double impact_speed = 0;
  double time_compression = 1;    // material times (t_c) divided by it
};

struct MaterialLaws {
  dem::contact::ContactParams params;
  std::string contact_law;  // hertz_adhesive or elastoplastic_cement
  double e_el = 0;          // Hertz modulus used (KCl: of walls and friction) [Pa]
  double stiffness = 0;     // k_n = 4/3 E_el x50/2 (KCl: k_1) [N/m]
  double caking_time = 0;   // model 3's t_c in simulated time [s]; 0 for model 1
};

// The sample's model as its material gives it, before any model effect changes it: the
// material's friction (walls alike), no rolling arm beyond the chapter's, adhesion from the
// cohesion number at `lowest_stress`, F_c = eta sigma x50^2, and the material's caking time.
SampleModel nominal_sample_model(const Material& material, double x50, double lowest_stress);

// The laws of `material` (its kind, moduli, density) with the friction, adhesion and caking time
// of `model`.
MaterialLaws material_laws(const Material& material, const SampleModel& model, const MaterialLawsInput& input);

}  // namespace vmst::instrument::join
