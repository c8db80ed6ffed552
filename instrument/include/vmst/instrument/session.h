// Session files: what a virtual experiment recorded, laid out after NeXus (DESIGN.md section 8)
// and readable by h5py or HDFView without vmst.
//
// A session is a directory:
//   session.h5            metadata (protocol as given and expanded, version, seed, preset,
//                         parameters) and /entry/steps/step_NNNN, external links to ...
//   steps/step_NNNN.h5    ... one file per completed step: sensor logs (NXlog), the tomogram
//                         (float32, chunked, compressed, units), optionally the radiographs (NXtomo)
//   truth/step_NNNN.h5    ground truth: the true particle table and the DEM checkpoint. Nothing
//                         in session.h5 links here, so a reader walking the session (an analysis,
//                         h5py's visit) never reaches it; only read_truth() opens it.
// Kill safety: every file is written under a temporary name, closed, fsync'ed and renamed;
// session.h5 is rewritten the same way after each step and is the commit point. A kill at any
// moment leaves the previous session.h5 and every step it lists complete (HDF5 1.10 has no
// journal, so a file is never modified in place once it is visible).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "vmst/analysis/particles.h"
#include "vmst/instrument/sensors.h"

namespace vmst::instrument {

// A path that is not a readable session (missing, another file, a damaged or truncated file).
class SessionError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Writing failed (a full disk, a file size limit, no permission); what was there before is intact.
class SessionWriteError : public SessionError {
 public:
  using SessionError::SessionError;
};

struct SessionMetadata {
  std::string name;  // protocol name
  std::string protocol_file;
  std::string protocol_text;      // the file as given
  std::string protocol_expanded;  // the timeline, one action a line
  std::string preset;
  std::string vmst_version;
  std::uint64_t seed = 0;
  std::string parameters;  // every parameter of the run, `key = value` lines
  double time_compression = 1;

  // The number of one `key = value unit` line of `parameters`; nullopt when absent.
  std::optional<double> parameter(std::string_view key) const;
  // The same, for a parameter an analysis cannot do without: SessionError naming the session.
  double required_parameter(std::string_view key, const std::string& session) const;
};

struct Volume {
  std::vector<float> data;
  std::array<std::uint64_t, 3> dims{};  // z, y, x
  double voxel_size = 0;                // [m]
  std::string units = "1/m";            // attenuation
};

// Radiographs after NXtomo: frames with image_key 0 (projection), 1 (flat), 2 (dark).
struct ProjectionStack {
  std::vector<float> data;
  std::array<std::uint64_t, 3> dims{};  // frames, rows, columns
  std::vector<double> rotation_angle;   // per frame [rad]
  std::vector<std::int32_t> image_key;  // per frame
  double pixel_size = 0;                // [m]
};

struct StepRecord {
  std::int64_t index = 0;
  std::string action;                               // set_load, shear, scan, hold, checkpoint, effects
  double instrument_start = 0, instrument_end = 0;  // [s]
  double simulated_time = 0;                        // DEM time at the end of the step [s]
  double angle = 0;                                 // commanded upper-piston angle [rad]
  double stress_setpoint = 0;                       // [Pa]
  std::array<SensorSeries, kSensorCount> sensors;
  std::optional<Volume> tomogram;
  std::optional<ProjectionStack> projections;
  bool has_checkpoint = false;  // set by the writer from the truth it is given
};

struct StepTruth {
  analysis::ParticleTable particles;
  std::vector<std::uint8_t> checkpoint;  // the DEM's own serialization; empty: none
};

class SessionWriter {
 public:
  // A new session in `directory`, which must not exist or be empty.
  static SessionWriter create(const std::string& directory, const SessionMetadata& metadata);
  // An existing session, to continue after its last completed step, or after `keep_steps`
  // of them (a resume from an earlier checkpoint drops the steps after it; they are written
  // again). Leftovers of a step that was interrupted are removed.
  static SessionWriter resume(const std::string& directory, std::int64_t keep_steps = -1);

  const SessionMetadata& metadata() const { return metadata_; }
  std::int64_t completed_steps() const { return completed_; }
  // Writes step number completed_steps() and commits it. On any failure (a full disk, a file
  // size limit) throws SessionError and leaves the session as it was before the call.
  void write_step(StepRecord step, const StepTruth& truth);
  // Replaces the metadata and commits it as write_step commits a step (a served session's
  // expanded protocol grows with every command). Throws SessionWriteError, the session intact.
  void update_metadata(SessionMetadata metadata);

 private:
  SessionWriter(std::string directory, SessionMetadata metadata, std::int64_t completed)
      : directory_(std::move(directory)), metadata_(std::move(metadata)), completed_(completed) {}
  void write_master(std::int64_t steps) const;

  std::string directory_;
  SessionMetadata metadata_;
  std::int64_t completed_ = 0;
};

struct StepSummary {
  std::int64_t index = 0;
  std::string action;
  double instrument_start = 0, instrument_end = 0, simulated_time = 0, angle = 0, stress_setpoint = 0;
  std::vector<std::uint64_t> tomogram_dims;  // empty: no tomogram
  std::uint64_t projection_frames = 0;
  std::uint64_t sensor_samples = 0;  // over all sensors
  bool has_checkpoint = false;
};

struct SessionInfo {
  std::string directory;
  SessionMetadata metadata;
  std::vector<StepSummary> steps;     // the completed ones
  std::int64_t last_checkpoint = -1;  // index of the last step with a checkpoint; -1: none
};

// `path` is the session directory or its session.h5. Throws SessionError naming what is
// wrong when it is not a session.
SessionInfo read_session_info(const std::string& path);
StepRecord read_step(const std::string& path, std::int64_t index);
// Ground truth, for round-trip tests and the truth comparison only.
StepTruth read_truth(const std::string& path, std::int64_t index);

}  // namespace vmst::instrument
