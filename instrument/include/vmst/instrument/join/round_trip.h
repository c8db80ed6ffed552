// The analysis of a session (analysis/ on the stored tomograms) and, when asked, its scores
// against the ground truth: what `vmst analyze` prints and the round-trip test asserts.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "vmst/analysis/kinematics.h"
#include "vmst/analysis/segment.h"
#include "vmst/analysis/track.h"
#include "vmst/analysis/truth.h"
#include "vmst/instrument/join/ct_scanner.h"
#include "vmst/instrument/session.h"

namespace vmst::instrument::join {

// How a session's tomograms are segmented, with only what an experimenter knows, all read from
// the session: the capillary's inner radius about the tomogram's axis, the smallest bead the
// protocol's size distribution gives (the marker mask), air at 0 1/m, the lower piston's face
// and the vanes on both faces. What moves (the upper face, the pistons' angles) is per step:
// step_segment_params.
struct SessionImaging {
  TomogramGrid grid;
  analysis::SegmentParams segment;
  double particle_diameter = 0;  // x50 [m]
  double cell_radius = 0;        // the capillary's inside [m]
};

// `info` read from `path`; throws SessionError when a parameter or the protocol is missing.
SessionImaging session_imaging(const SessionInfo& info, const std::string& path);

// The segmentation of the tomogram of `record`: the imaging's, with the upper piston's face
// (lower face + the axial position sensor's gap) and the two pistons' vane angles (their angle
// sensors), each the mean of the first second of readings of the scan (the radiographs see the
// sample as the scan starts). Without readings, the upper face stays open (sample_z_max
// infinite) and the vanes at angle 0.
analysis::SegmentParams step_segment_params(const SessionImaging& imaging, const StepRecord& record);

// The particles found in the tomogram of step `index` (vmst analyze's segmentation).
analysis::Segmentation segment_step(const SessionImaging& imaging, const std::string& path, std::int64_t index);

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
  // What the CSV files hold, for callers that go on (the report): per tomogram the particles
  // found (id: the segmentation's label, radius d_eq / 2), links[k] from tomogram k to k + 1,
  // and the tracks they chain into (tracks.ids[k][row]).
  std::vector<analysis::ParticleTable> frames;
  std::vector<analysis::Links> links;
  analysis::Tracks tracks;
  analysis::ErfFit band;         // eq. 13 over all linked steps, from the tomograms (beads >= d off the axis)
  analysis::ErfFit true_band;    // the same from the true trajectories (with truth)
};

// Reads the session at `path`, writes SESSION/analysis/{particles_NNNN.csv, tracks.csv,
// analysis.h5, band.png, density.png}; reads the truth only when `with_truth`.
RoundTrip analyze_session(const std::string& path, bool with_truth);

}  // namespace vmst::instrument::join
