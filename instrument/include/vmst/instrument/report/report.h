// `vmst report`: a self-contained HTML report of a session, one folder that opens offline
// (inline CSS, no scripts from anywhere, every image a PNG file beside index.html).
//
// It runs the session's analysis (join::analyze_session, what `vmst analyze` runs, with the truth
// when the session has it), then shows: the protocol and the instrument log (force, torque,
// axial position, piston angles over instrument time), the shear band over all steps and per
// step (velocity profiles with the eq. 13 fit, z_sb and w_sb over the shear angle), the density
// map, the round-trip scores when the truth is there, and per tomogram a radiograph (when the
// session kept them), two reconstructed slices and two 3D views of the packing coloured by the
// displacement since the first scan (the whole cell and a cut through the axis).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "vmst/analysis/kinematics.h"

namespace vmst::instrument::report {

struct ReportParams {
  std::string output;        // the report folder; empty: SESSION/report
  bool use_truth = true;     // score against the truth when the session has it
  int view_width = 420, view_height = 620;  // 3D views [pixels]
  // Slices and radiographs are shown on at most this many cells a side (voxels are binned):
  // analysis::plot_map colours cell by cell at ~0.2 ms a cell on this machine.
  int max_map_cells = 160;
  std::vector<std::string> validate() const;
};

struct ReportSummary {
  std::string directory;             // the report folder
  std::string index;                 // its index.html
  std::size_t images = 0;            // PNG files written
  std::size_t tomograms = 0;         // steps with a tomogram
  bool with_truth = false;           // the score table is in it
  std::vector<std::string> missing;  // what the session could not give (e.g. no radiographs)
  // Eq. 13 per linked step, from the tracked particles of the two tomograms (not converged: no band).
  struct StepBand {
    std::int64_t step = 0;
    double angle = 0, step_angle = 0;  // [rad]
    analysis::ErfFit fit;
  };
  std::vector<StepBand> step_bands;
  double max_displacement = 0;  // top of the 3D views' colour scale [m]
};

// Throws SessionError when `session` is not a session (or holds no tomogram), and
// std::invalid_argument for bad parameters.
ReportSummary write_report(const std::string& session, const ReportParams& params = {});

}  // namespace vmst::instrument::report
