// The report's 3D views: the packing in the cell at one scan, particles coloured by their
// displacement since the first scan (the chapter's Fig. 5 in 3D), the fitted shear band as a
// translucent band on the wall between z_sb - w_sb/2 and z_sb + w_sb/2, and the capillary outline.
#pragma once

#include <optional>
#include <span>
#include <string>

#include "vmst/analysis/particles.h"
#include "vmst/instrument/report/render.h"

namespace vmst::instrument::report {

struct CellOutline {
  double radius = 0;      // inner radius of the capillary [m]
  double z0 = 0, z1 = 0;  // height range shown [m]
};

struct PackingView {
  double azimuth = -1.9;     // [rad], of the camera about the cell axis
  double elevation = 0.35;   // [rad] above the horizontal
  bool cut = false;          // keep only the particles behind the vertical plane through the axis
  double max_displacement = 0;  // top of the colour scale [m]; <= 0: the largest given
  int width = 520, height = 760;  // [pixels]
};

// Viridis, as the 2D figures use it, in 256 steps; t in [0, 1] (NaN: 0).
std::array<Rgb, 256> viridis_table();
Rgb displacement_colour(const std::array<Rgb, 256>& table, double t);
// Untracked particles (displacement NaN) are drawn in this grey.
inline constexpr Rgb kUntracked{0.72f, 0.72f, 0.72f};

// The scene and its camera. `displacement` has one entry per particle [m] (NaN: not tracked
// since the first scan). `band`: {z_sb, w_sb} [m], if one was fitted.
struct ViewScene {
  Scene3d scene;
  Camera camera;
  double max_displacement = 0;  // the colour scale used [m]
};
ViewScene packing_scene(const analysis::ParticleTable& particles, std::span<const double> displacement,
                        const CellOutline& cell, std::optional<std::array<double, 2>> band, const PackingView& view);

// Renders the scene and writes a PNG with a title and a colour bar beside the view.
void write_packing_view(const std::string& path, const ViewScene& view, const std::string& title);

}  // namespace vmst::instrument::report
