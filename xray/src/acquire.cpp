#include "vmst/xray/acquire.h"

#include <stdexcept>

#include "vmst/core/progress.h"

namespace vmst::xray {

std::vector<std::string> CtParams::validate() const {
  std::vector<std::string> problems = scan.validate();
  for (auto& p : project.validate()) problems.push_back(p);
  for (auto& p : beam.validate()) problems.push_back(p);
  for (auto& p : detector.validate()) problems.push_back(p);
  return problems;
}

Radiographs acquire(const Scene& scene, const CtParams& params) {
  if (auto problems = params.validate(); !problems.empty()) {
    std::string text;
    for (const auto& p : problems) text += (text.empty() ? "" : "; ") + p;
    throw std::invalid_argument(text);
  }
  const ScanGeometry geometry = make_geometry(params.scan);
  const AttenuationTable table = make_attenuation_table(scene.materials, params.beam);
  Projector projector(scene, geometry, params.project);
  const Detector detector(params.detector, geometry.rows, geometry.columns);
  const std::size_t frame = std::size_t(geometry.rows) * geometry.columns;

  Radiographs r;
  r.rows = geometry.rows;
  r.columns = geometry.columns;
  r.projections.resize(frame * geometry.view_count());
  r.flats.resize(frame * params.detector.flat_count);
  r.darks.resize(frame * params.detector.dark_count);
  for (int k = 0; k < params.detector.flat_count; ++k) detector.flat(k, std::span<float>(r.flats.data() + k * frame, frame));
  for (int k = 0; k < params.detector.dark_count; ++k) detector.dark(k, std::span<float>(r.darks.data() + k * frame, frame));
  std::vector<float> paths(frame * std::max(1, projector.material_count())), transmission(frame);
  Progress progress("xray: projections", geometry.view_count(), "views");
  for (int k = 0; k < geometry.view_count(); ++k) {
    r.angles.push_back(geometry.views[k].angle);
    projector.path_lengths(k, paths);
    const int materials = projector.material_count();
#pragma omp parallel for schedule(static)
    for (std::size_t p = 0; p < frame; ++p)
      transmission[p] = materials == 0 ? 1.0f : float(table.transmission(paths.data() + p, frame));
    detector.expose(k, transmission, std::span<float>(r.projections.data() + k * frame, frame));
    progress.advance();
  }
  return r;
}

std::vector<float> corrected_line_integrals(const Radiographs& r) {
  const std::size_t frame = std::size_t(r.rows) * r.columns;
  auto mean = [frame](const std::vector<float>& frames) {
    std::vector<float> m(frame, 0.0f);
    const std::size_t count = frames.size() / frame;
    for (std::size_t k = 0; k < count; ++k)
      for (std::size_t p = 0; p < frame; ++p) m[p] += frames[k * frame + p] / float(count);
    return m;
  };
  const std::vector<float> flat = mean(r.flats), dark = mean(r.darks);
  std::vector<float> out(r.projections.size());
  for (int k = 0; k < r.projection_count(); ++k)
    flat_dark_correct(std::span<const float>(r.projections.data() + k * frame, frame), flat, dark,
                      std::span<float>(out.data() + k * frame, frame));
  return out;
}

}  // namespace vmst::xray
