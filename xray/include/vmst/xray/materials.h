// Attenuation of the scene's materials, from xraylib (no hand-typed tables), and the tube
// spectrum of the polychromatic mode. Energies are in keV (the unit of every X-ray table);
// attenuation coefficients are in 1/m.
#pragma once

#include <string>
#include <vector>

#include "vmst/xray/scene.h"

namespace vmst::xray {

// Linear attenuation mu(E) = (mu/rho)(E) * rho [1/m], "total with coherent" (xraylib
// CS_Total_CP). The formula may be a chemical formula ("KCl", "C19H12O3") or a NIST compound
// name known to xraylib ("Glass, Pyrex"). Throws std::invalid_argument naming the material.
double attenuation(const Material& material, double energy_keV);

// The materials of the instrument at their usual densities (mu_effective left 0: computed).
Material borosilicate();       // NIST "Glass, Pyrex", 2230 kg/m^3
Material soda_lime_glass();    // NIST "Glass, Plate" composition at 2500 kg/m^3 (beads)
Material potassium_chloride(); // KCl, 1984 kg/m^3
Material peek();               // C19H12O3, 1320 kg/m^3

// Tube spectrum: Kramers' law for a tungsten anode, photon number per keV ~ (E0 - E) / E,
// through a beryllium window, an aluminium filter and air, detected by an energy-integrating
// CsI scintillator (signal weight ~ E * absorbed fraction). The spread may be narrowed about a
// centre energy (each bin moved to centre + sqrt(variance_fraction) (E - mean), weights kept): a
// beam between the monochromatic model (0) and the tube's own spectrum (1), continuous in between.
struct SpectrumParams {
  double tube_voltage_kV = 50;
  double bin_width_keV = 1;
  double min_energy_keV = 5;
  double beryllium_window = 0.25e-3;  // [m]
  double aluminium_filter = 2e-3;     // [m]
  double air_path = 50e-3;            // [m]
  double scintillator_thickness = 20e-6;  // CsI [m]
  double variance_fraction = 1;   // of the tube spectrum's energy variance, in [0, 1]
  double centre_keV = 0;          // mean energy of the narrowed spectrum (0: the tube's own)
  std::vector<std::string> validate() const;
};

// Detected signal weights per energy bin, normalized to sum 1.
struct Spectrum {
  std::vector<double> energy_keV;  // bin centres
  std::vector<double> weight;
  double mean_energy_keV() const;
};

Spectrum tube_spectrum(const SpectrumParams& params);

// How the detector sees the materials: one coefficient per material (monochromatic) or one per
// material and energy bin (polychromatic).
enum class Spectral { monochromatic, polychromatic };

struct BeamParams {
  Spectral spectral = Spectral::monochromatic;
  double effective_energy_keV = 27.5;  // monochromatic mode, for materials with mu_effective == 0
  SpectrumParams spectrum;             // polychromatic mode
  std::vector<std::string> validate() const;
};

// Attenuation per material (and per energy bin), resolved once from xraylib.
struct AttenuationTable {
  Spectrum spectrum;              // one bin of weight 1 in monochromatic mode
  std::vector<std::vector<double>> mu;  // mu[material][bin] [1/m]
  int material_count() const { return static_cast<int>(mu.size()); }
  int bin_count() const { return static_cast<int>(spectrum.weight.size()); }
  // Detected transmission for the path lengths L[m] (one per material) [m].
  double transmission(const float* path_lengths, std::size_t stride) const;
};

AttenuationTable make_attenuation_table(const std::vector<Material>& materials, const BeamParams& beam);

}  // namespace vmst::xray
