// The analysis of a session (analysis/ on the stored tomograms) and, when asked, its scores
// against the ground truth: what `vmst analyze` prints and the round-trip test asserts.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "vmst/analysis/kinematics.h"
#include "vmst/analysis/truth.h"

namespace vmst::instrument::join {

struct StepScore {
  std::int64_t step = 0;   // session step of the tomogram
  double angle = 0;        // commanded upper-piston angle [rad]
  std::size_t found = 0;   // particles segmented
  double step_angle = 0;   // rotation since the previous tomogram [rad]; 0 for the first
  analysis::DetectionScore detection;  // with truth
  std::array<double, 3> rms_voxels{};  // per-axis centre RMS [voxels]
  bool has_link = false;               // linked from the previous tomogram
  analysis::LinkScore links;           // with truth
};

struct RoundTrip {
  std::string output_directory;  // SESSION/analysis
  std::vector<StepScore> steps;  // one per tomogram
  analysis::ErfFit band;         // eq. 13 over all linked steps, from the tomograms
  analysis::ErfFit true_band;    // the same from the true trajectories (with truth)
};

// Reads the session at `path`, writes SESSION/analysis/{particles_NNNN.csv, tracks.csv,
// analysis.h5, band.png, density.png}; reads the truth only when `with_truth`.
RoundTrip analyze_session(const std::string& path, bool with_truth);

}  // namespace vmst::instrument::join
