// A whole virtual scan: scene -> analytic path lengths -> transmission (monochromatic or
// polychromatic) -> detector counts, plus flat and dark frames; and the correction back to line
// integrals. This is what the instrument calls once per tomogram.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "vmst/xray/detector.h"
#include "vmst/xray/geometry.h"
#include "vmst/xray/materials.h"
#include "vmst/xray/project.h"
#include "vmst/xray/scene.h"

namespace vmst::xray {

struct CtParams {
  ScanParams scan;
  ProjectParams project;
  BeamParams beam;
  DetectorParams detector;
  std::vector<std::string> validate() const;  // every problem of every part
};

// Frames in ADU, each [frame][row][column].
struct Radiographs {
  int rows = 0, columns = 0;
  std::vector<float> projections, flats, darks;
  std::vector<double> angles;  // per projection [rad]
  int projection_count() const { return static_cast<int>(angles.size()); }
};

// Throws std::invalid_argument with every problem of the parameters. Shows progress.
Radiographs acquire(const Scene& scene, const CtParams& params);

// Flat/dark-corrected line integrals [view][row][column], from the mean flat and dark.
std::vector<float> corrected_line_integrals(const Radiographs& radiographs);

}  // namespace vmst::xray
