// A model that starts where the measurement started, compared with it bead by bead (issue 9):
// the beads of the measured first tomogram are the model's, so each measured track has its
// model bead, and the two can be set side by side in every tomogram.
#include <filesystem>
#include <stdexcept>

#include "vmst/instrument/diagnose.h"
#include "vmst/instrument/session.h"

namespace vmst::instrument::diagnose {

ParticleComparison compare_particles(Simulator& simulator, const std::string& measured_session, std::uint64_t seed,
                                     const std::string& model_session) {
  if (!simulator.starts_from_measured_packing())
    throw std::invalid_argument("compare_particles: the model does not start from a measured packing");
  ParticleComparison out;
  const analysis::SessionView view = read_session_view(measured_session);
  std::vector<analysis::ParticleTable> found;
  std::vector<analysis::Links> links;
  for (const analysis::ScanView& scan : view.scans) {
    found.push_back(scan.particles);
    if (scan.has_links) links.push_back(scan.links);
  }
  out.measured = analysis::follow_first_frame(found, links);

  std::filesystem::remove_all(model_session);
  simulator.write_session({}, seed, model_session);
  const analysis::ParticleTable& placed = *simulator.measured_packing();  // prepared by the run
  for (const StepSummary& s : read_session_info(model_session).steps) {
    if (s.tomogram_dims.empty()) continue;
    analysis::ParticleTable t = read_truth(model_session, s.index).particles;
    for (std::int64_t& id : t.id) {  // the DEM's bead i is the packing's row i
      if (id < 0 || static_cast<std::size_t>(id) >= placed.size())
        throw std::runtime_error(model_session + ": bead " + std::to_string(id) + " is not of the measured packing");
      id = placed.id[static_cast<std::size_t>(id)];
    }
    out.model.push_back(std::move(t));
  }
  if (out.model.size() != out.measured.size())
    throw std::runtime_error(model_session + ": " + std::to_string(out.model.size()) + " tomograms, the measurement " +
                             std::to_string(out.measured.size()));
  out.tomograms = analysis::compare_by_id(out.measured, out.model);
  return out;
}

}  // namespace vmst::instrument::diagnose
