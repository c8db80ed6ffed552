// Figures as PNG, the way the chapter shows them (OpenCV drawing): line/point plots with axes,
// ticks, labels and units (velocity profiles with erf fits, Fig. 10 left; z_sb and w_sb over the
// shear angle, Fig. 11; 1D local shear deformation, Fig. 4 left), colour maps with a colour bar
// and optional overlaid curves (density n(r, z), Fig. 9; 2D velocity map with the band, Fig. 10
// right; 2D local shear deformation, Fig. 4 right), and a tomogram slice with particles
// coloured by their displacement (Fig. 5).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "vmst/analysis/volume.h"

namespace vmst::analysis {

struct Series {
  std::string name;  // legend entry
  std::vector<double> x, y;
  bool points = false;          // markers instead of a line
  std::vector<double> y_error;  // optional error bars (points only)
};

struct Axes {
  std::string title, x_label, y_label;  // labels carry their units, e.g. "z [mm]"
  int width = 900, height = 620;        // [pixels]
  // Categorical axes (plot_map): ticks at 0, 1, ... named by these instead of numbers.
  std::vector<std::string> x_categories = {}, y_categories = {};
  // plot_map: the outer cells drawn whole (the frame half a cell beyond the outer grid points),
  // for grids of bins such as slabs; a categorical axis always is.
  bool whole_cells = false;
  // plot_lines: y drawn as sign(y) log10(1 + |y|), ticks labelled in y: residuals spanning decades.
  bool y_symmetric_log = false;
  // plot_lines: grey vertical lines at x, each named along it (where a block of the data starts).
  std::vector<std::pair<double, std::string>> x_marks = {};
  // plot_lines: where the legend goes: top left (rising data), top right (data falling from a
  // plateau), bottom right (data falling from the top left).
  enum class Legend { top_left, top_right, bottom_right };
  Legend legend = Legend::top_left;
};

void plot_lines(const std::string& path, const Axes& axes, std::span<const Series> series);

// values[iy * x.size() + ix] on the grid (x, y); NaN cells are left white. Curves are drawn on top.
// At least 2 x 2 points; a categorical axis may have one (its cells are drawn whole).
void plot_map(const std::string& path, const Axes& axes, std::span<const double> x, std::span<const double> y,
              std::span<const double> values, const std::string& colour_label,
              std::span<const Series> curves = {});

// Slice k of the tomogram in grey; voxels of label l (labels: the segmentation's label volume)
// coloured by value[l] (NaN: grey), with a colour bar.
void plot_slice_values(const std::string& path, const Axes& axes, const Volume& volume,
                       std::span<const std::int32_t> labels, std::size_t k,
                       std::span<const double> value_of_label, const std::string& colour_label);

}  // namespace vmst::analysis
