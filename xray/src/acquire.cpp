#include "vmst/xray/acquire.h"

#include <algorithm>
#include <stdexcept>

#include "vmst/core/progress.h"
#include "vmst/xray/io.h"

namespace vmst::xray {

std::vector<std::string> CtParams::validate() const {
  std::vector<std::string> problems = scan.validate();
  for (auto& p : project.validate()) problems.push_back(p);
  for (auto& p : beam.validate()) problems.push_back(p);
  for (auto& p : detector.validate()) problems.push_back(p);
  return problems;
}

namespace {

// One scan's pipeline, shared by the in-memory and the streamed acquisition: geometry,
// attenuation, projector and detector built once, then one frame at a time.
class Exposure {
 public:
  Exposure(const Scene& scene, const CtParams& params)
      : geometry_(make_geometry(checked(params).scan)),
        table_(make_attenuation_table(scene.materials, params.beam)),
        projector_(scene, geometry_, params.project),
        detector_(params.detector, geometry_.rows, geometry_.columns),
        frame_(std::size_t(geometry_.rows) * geometry_.columns),
        paths_(frame_ * std::max(1, projector_.material_count())),
        transmission_(frame_) {}

  const ScanGeometry& geometry() const { return geometry_; }
  std::size_t frame_size() const { return frame_; }
  const Detector& detector() const { return detector_; }

  // Counts [ADU] of projection k.
  void project(int k, std::span<float> counts) {
    projector_.path_lengths(k, paths_);
    const int materials = projector_.material_count();
#pragma omp parallel for schedule(static)
    for (std::size_t p = 0; p < frame_; ++p)
      transmission_[p] = materials == 0 ? 1.0f : float(table_.transmission(paths_.data() + p, frame_));
    detector_.expose(k, transmission_, counts);
  }

 private:
  static const CtParams& checked(const CtParams& params) {
    if (auto problems = params.validate(); !problems.empty()) {
      std::string text;
      for (const auto& p : problems) text += (text.empty() ? "" : "; ") + p;
      throw std::invalid_argument(text);
    }
    return params;
  }

  ScanGeometry geometry_;
  AttenuationTable table_;
  Projector projector_;
  Detector detector_;
  std::size_t frame_;
  std::vector<float> paths_, transmission_;
};

}  // namespace

Radiographs acquire(const Scene& scene, const CtParams& params) {
  Exposure exposure(scene, params);
  const ScanGeometry& geometry = exposure.geometry();
  const std::size_t frame = exposure.frame_size();
  Radiographs r;
  r.rows = geometry.rows;
  r.columns = geometry.columns;
  r.projections.resize(frame * geometry.view_count());
  r.flats.resize(frame * params.detector.flat_count);
  r.darks.resize(frame * params.detector.dark_count);
  for (int k = 0; k < params.detector.flat_count; ++k)
    exposure.detector().flat(k, std::span<float>(r.flats.data() + k * frame, frame));
  for (int k = 0; k < params.detector.dark_count; ++k)
    exposure.detector().dark(k, std::span<float>(r.darks.data() + k * frame, frame));
  Progress progress("xray: projections", geometry.view_count(), "views");
  for (int k = 0; k < geometry.view_count(); ++k) {
    r.angles.push_back(geometry.views[k].angle);
    exposure.project(k, std::span<float>(r.projections.data() + k * frame, frame));
    progress.advance();
  }
  return r;
}

void acquire_nxtomo(const Scene& scene, const CtParams& params, const h5::Object& parent, std::string_view entry_name,
                    CountEncoding encoding) {
  Exposure exposure(scene, params);
  NxtomoWriter writer(parent, entry_name, params, encoding);
  std::vector<float> counts(exposure.frame_size());
  for (int k = 0; k < params.detector.flat_count; ++k) {
    exposure.detector().flat(k, counts);
    writer.write_flat(k, counts);
  }
  for (int k = 0; k < params.detector.dark_count; ++k) {
    exposure.detector().dark(k, counts);
    writer.write_dark(k, counts);
  }
  Progress progress("xray: projections to " + parent.file_name(), exposure.geometry().view_count(), "views");
  for (int k = 0; k < exposure.geometry().view_count(); ++k) {
    exposure.project(k, counts);
    writer.write_projection(k, counts);
    progress.advance();
  }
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
