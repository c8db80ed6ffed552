#include "vmst/xray/materials.h"

#include <xraylib.h>

#include <cmath>
#include <numeric>
#include <stdexcept>

namespace vmst::xray {

namespace {

[[noreturn]] void fail(const Material& material, xrl_error* error) {
  const std::string message = error != nullptr ? error->message : "unknown compound";
  if (error != nullptr) xrl_error_free(error);
  throw std::invalid_argument("material '" + material.name + "' (" + material.formula + "): xraylib: " + message);
}

// Sum of mass fraction * elemental CS_Total [cm^2/g], as CS_Total_CP does; the NIST list is
// asked first because xraylib's formula parser leaks when it rejects a NIST name.
template <typename Composition>
double mixture(const Material& material, const Composition& c, double energy_keV) {
  double sum = 0;
  for (int k = 0; k < c.nElements; ++k) {
    xrl_error* error = nullptr;
    sum += c.massFractions[k] * CS_Total(c.Elements[k], energy_keV, &error);
    if (error != nullptr) fail(material, error);
  }
  return sum;
}

}  // namespace

double attenuation(const Material& material, double energy_keV) {
  xrl_error* error = nullptr;
  double mass_attenuation = 0;  // cm^2/g
  if (compoundDataNIST* nist = GetCompoundDataNISTByName(material.formula.c_str(), &error)) {
    mass_attenuation = mixture(material, *nist, energy_keV);
    FreeCompoundDataNIST(nist);
  } else {
    xrl_error_free(error);
    error = nullptr;
    compoundData* compound = CompoundParser(material.formula.c_str(), &error);
    if (compound == nullptr) fail(material, error);
    mass_attenuation = mixture(material, *compound, energy_keV);
    FreeCompoundData(compound);
  }
  // (cm^2/g) * (kg/m^3 -> g/cm^3: 1e-3) * (1/cm -> 1/m: 100)
  return mass_attenuation * material.density * 1e-3 * 100.0;
}

Material borosilicate() { return {"borosilicate", "Glass, Pyrex", 2230, 0}; }
Material soda_lime_glass() { return {"soda-lime glass", "Glass, Plate", 2500, 0}; }
Material potassium_chloride() { return {"KCl", "KCl", 1984, 0}; }
Material peek() { return {"PEEK", "C19H12O3", 1320, 0}; }

std::vector<std::string> SpectrumParams::validate() const {
  std::vector<std::string> problems;
  if (!(tube_voltage_kV > 1)) problems.push_back("spectrum: tube_voltage_kV must be > 1");
  if (!(bin_width_keV > 0)) problems.push_back("spectrum: bin_width_keV must be > 0");
  if (!(min_energy_keV > 1 && min_energy_keV < tube_voltage_kV))
    problems.push_back("spectrum: min_energy_keV must lie in (1, tube_voltage_kV)");
  if (beryllium_window < 0 || aluminium_filter < 0 || air_path < 0)
    problems.push_back("spectrum: filter thicknesses must be >= 0");
  if (!(scintillator_thickness > 0)) problems.push_back("spectrum: scintillator_thickness must be > 0");
  if (!(variance_fraction >= 0 && variance_fraction <= 1))
    problems.push_back("spectrum: variance_fraction must lie in [0, 1]");
  if (!(centre_keV == 0 || (centre_keV > 1 && centre_keV < 500)))
    problems.push_back("spectrum: centre_keV must be 0 (the tube's mean) or lie in (1, 500)");
  return problems;
}

std::vector<std::string> BeamParams::validate() const {
  std::vector<std::string> problems;
  if (!(effective_energy_keV > 1 && effective_energy_keV < 500))
    problems.push_back("beam: effective_energy_keV must lie in (1, 500)");
  if (spectral == Spectral::polychromatic)
    for (auto& problem : spectrum.validate()) problems.push_back(problem);
  return problems;
}

double Spectrum::mean_energy_keV() const {
  double sum = 0;
  for (std::size_t k = 0; k < weight.size(); ++k) sum += weight[k] * energy_keV[k];
  return sum;
}

Spectrum tube_spectrum(const SpectrumParams& p) {
  const Material beryllium{"beryllium window", "Be", 1848, 0};
  const Material aluminium{"aluminium filter", "Al", 2699, 0};
  const Material air{"air", "Air, Dry (near sea level)", 1.205, 0};
  const Material csi{"CsI scintillator", "CsI", 4510, 0};
  std::vector<double> energy, signal;
  for (double e = p.min_energy_keV + 0.5 * p.bin_width_keV; e < p.tube_voltage_kV; e += p.bin_width_keV) {
    const double photons = (p.tube_voltage_kV - e) / e;
    const double filtered = photons * std::exp(-attenuation(beryllium, e) * p.beryllium_window -
                                               attenuation(aluminium, e) * p.aluminium_filter -
                                               attenuation(air, e) * p.air_path);
    const double absorbed = 1 - std::exp(-attenuation(csi, e) * p.scintillator_thickness);
    energy.push_back(e);
    signal.push_back(filtered * absorbed * e);  // energy-integrating detector
  }
  // Bins the filter all but removes carry nothing a detector sees; dropped, they neither cost
  // time nor fall below the attenuation tables' 1 keV once the spectrum is narrowed.
  const double all = std::accumulate(signal.begin(), signal.end(), 0.0);
  Spectrum s;
  double total = 0;
  for (std::size_t k = 0; k < signal.size(); ++k)
    if (signal[k] > 1e-9 * all) {
      s.energy_keV.push_back(energy[k]);
      s.weight.push_back(signal[k]);
      total += signal[k];
    }
  for (double& w : s.weight) w /= total;
  const double mean = s.mean_energy_keV(), centre = p.centre_keV > 0 ? p.centre_keV : mean;
  const double spread = std::sqrt(p.variance_fraction);
  for (double& e : s.energy_keV) e = centre + spread * (e - mean);
  if (s.energy_keV.empty() || s.energy_keV.front() <= 1)
    throw std::invalid_argument("spectrum: narrowed about " + std::to_string(centre) +
                                " keV, its lowest bin falls below 1 keV (the attenuation tables' limit)");
  return s;
}

AttenuationTable make_attenuation_table(const std::vector<Material>& materials, const BeamParams& beam) {
  AttenuationTable table;
  if (beam.spectral == Spectral::monochromatic) {
    table.spectrum.energy_keV = {beam.effective_energy_keV};
    table.spectrum.weight = {1.0};
  } else {
    table.spectrum = tube_spectrum(beam.spectrum);
  }
  for (const Material& material : materials) {
    std::vector<double> mu;
    for (double e : table.spectrum.energy_keV)
      mu.push_back(beam.spectral == Spectral::monochromatic && material.mu_effective > 0 ? material.mu_effective
                                                                                         : attenuation(material, e));
    table.mu.push_back(std::move(mu));
  }
  return table;
}

double AttenuationTable::transmission(const float* path_lengths, std::size_t stride) const {
  double t = 0;
  for (int b = 0; b < bin_count(); ++b) {
    double line_integral = 0;
    for (int m = 0; m < material_count(); ++m) line_integral += mu[m][b] * path_lengths[m * stride];
    t += spectrum.weight[b] * std::exp(-line_integral);
  }
  return t;
}

}  // namespace vmst::xray
