// Analytic forward projection of a scene: exact chord lengths of every ray through spheres
// (hollow spheres as shells), tubes (cylindrical shells) and pistons (cylinders with radial
// vanes). The scene is never voxelized. Partial pixel coverage by n x n supersampling: the
// path length of a pixel is the mean over n x n rays through its sub-pixel centres.
//
// Spheres are splatted per view: each sphere's exact footprint (an ellipse on the detector) is
// binned into bands of detector rows, and each band is filled by one thread, so a ray only
// meets the spheres whose footprint covers it and a band stays in cache.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "vmst/xray/geometry.h"
#include "vmst/xray/scene.h"

namespace vmst::xray {

struct ProjectParams {
  int supersampling = 2;  // n: n x n rays per detector pixel (1: one ray through the centre)
  std::vector<std::string> validate() const;
};

class Projector {
 public:
  // Keeps references to scene and geometry: both must outlive the projector.
  Projector(const Scene& scene, const ScanGeometry& geometry, const ProjectParams& params);
  ~Projector();
  Projector(Projector&&) noexcept;

  int material_count() const { return static_cast<int>(scene_.materials.size()); }
  // Path length [m] through each material for rows [row_begin, row_end) of one view, layout
  // out[(material * (row_end - row_begin) + row - row_begin) * columns + column]; out is
  // overwritten and must hold material_count() * (row_end - row_begin) * columns values.
  void path_lengths(int view, int row_begin, int row_end, std::span<float> out);
  void path_lengths(int view, std::span<float> out) { path_lengths(view, 0, geometry_.rows, out); }

 private:
  struct Footprint;  // one sphere on one view's detector
  template <Beam kBeam>
  void splat_spheres(int view, int row_begin, int row_end, std::span<float> out);
  void add_solids(int view, int row_begin, int row_end, std::span<float> out) const;

  const Scene& scene_;
  const ScanGeometry& geometry_;
  ProjectParams params_;
  // Workspace, sized once and reused for every view.
  std::vector<Footprint> footprints_;  // in order_
  std::vector<int> order_;             // sphere indices sorted by height
  std::vector<int> band_start_, band_spheres_;
};

// Sum over materials of mu[m] * L[m]: the line integral of a monochromatic beam, for `pixels`
// pixels of path lengths laid out as Projector::path_lengths writes them.
void line_integrals(std::span<const float> path_lengths, std::span<const double> mu, std::size_t pixels,
                    std::span<float> out);

}  // namespace vmst::xray
