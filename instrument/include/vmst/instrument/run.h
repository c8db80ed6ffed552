// A protocol run: the timeline executed by the controller on a cell, a tomogram at every
// scan, one session step per action, checkpoints that a resume continues from with the same
// result as an uninterrupted run. Written against two narrow interfaces so that joining the
// DEM cell (dem/) and the virtual CT (xray/) is an adapter each.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "vmst/analysis/particles.h"
#include "vmst/instrument/controller.h"
#include "vmst/instrument/plan.h"
#include "vmst/instrument/plan_summary.h"
#include "vmst/instrument/session.h"

namespace vmst::instrument {

// The cell as a run needs it: a Plant whose ground truth can be read and whose whole state
// can be saved and restored bit for bit.
class Cell : public Plant {
 public:
  virtual analysis::ParticleTable particles() const = 0;
  virtual std::vector<std::uint8_t> save() const = 0;
  virtual void restore(std::span<const std::uint8_t> bytes) = 0;
};

// The virtual CT: a tomogram of the particles as they are now (the cell as it is now), acquired
// with the imaging `errors` the reconstruction does not know.
class Scanner {
 public:
  virtual ~Scanner() = default;
  virtual Volume scan(const analysis::ParticleTable& particles, const ScanSettings& settings,
                      std::int64_t projections, const ImagingErrors& errors) = 0;
  // The radiographs of the last scan the session keeps: every frame when its settings keep the
  // projections, else the first projection with a flat and a dark (the report's radiograph);
  // none from a scanner that takes no radiographs.
  virtual std::optional<ProjectionStack> radiographs() const { return std::nullopt; }
};

// The protocol could not be carried out (a refused command, a fault). The failing step is
// recorded (its sensor log shows what happened) and is the last step of the session.
class RunError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RunConfig {
  ControllerParams controller;
  SensorSuiteParams sensors;
  double time_compression = 1;   // instrument time per simulated time
  std::int64_t projections = 0;  // per scan as the preset scales them; 0: the protocol's
  std::int64_t max_cycles_per_action = 100000000;
};

// The run configuration a plan implies: its time compression, the preset's projections, cell
// radius and servo speed, and a controller cycle of kDemStepsPerCycle estimated DEM time steps.
inline constexpr int kDemStepsPerCycle = 50;
RunConfig run_config(const PlanSummary& plan);

// Appends one `key = value unit` line to a session's parameters (SessionMetadata::parameter reads it).
void add_parameter(SessionMetadata& metadata, std::string_view key, double value, std::string_view unit);

// The timeline as a session records it (SessionMetadata::protocol_expanded), one action a line.
std::string expanded_text(const Timeline& timeline);

// What the session records of a run: the protocol as given and expanded, every parameter.
SessionMetadata session_metadata(const Protocol& protocol, const Timeline& timeline, const PlanSummary& plan,
                                 const RunConfig& config, const std::string& vmst_version);

class ProtocolRun {
 public:
  ProtocolRun(const Protocol& protocol, const Timeline& timeline, const RunConfig& config, Cell& cell,
              Scanner& scanner);

  // Executes the actions from session.completed_steps() on, one session step each.
  void execute(SessionWriter& session);
  // One action as execute() runs it, recorded as the session's next step; returns "" or why it
  // failed (the step is recorded either way). `on_cycle` is called after every controller
  // cycle; when it returns false a move stops at the angle reached and the action ends there.
  // For a command server, which appends actions as they come. `exposure`, asked by a scan once
  // its radiographs are computed with the scan's instrument time [s], returns nullopt when the
  // scan runs its course, else the instrument time it ran before it was aborted: its radiographs
  // are discarded, the sample rests that long and the step is recorded as `scan_aborted`.
  using ScanExposure = std::function<std::optional<double>(double duration)>;
  std::string execute_action(const PlannedAction& planned, SessionWriter& session,
                             const std::function<bool()>& on_cycle = {}, const ScanExposure& exposure = {});
  // Restores cell and instrument from the last checkpoint of `session_path` and returns the
  // number of steps to keep (the checkpoint step and those before); 0 and a fresh start when
  // the session has no checkpoint.
  std::int64_t restore_from(const std::string& session_path);

  const Clock& clock() const { return clock_; }
  const Controller& controller() const { return controller_; }
  Controller& controller() { return controller_; }
  const SensorSuite& sensors() const { return sensors_; }

 private:
  std::vector<std::uint8_t> save() const;
  void restore(std::span<const std::uint8_t> bytes);
  std::string wait(const std::function<bool()>& on_cycle);  // until the controller is done; "" or why it failed

  const Protocol& protocol_;
  const Timeline& timeline_;
  RunConfig config_;
  Cell& cell_;
  Scanner& scanner_;
  Clock clock_;
  EffectSet effects_;
  SensorSuite sensors_;
  Controller controller_;
};

}  // namespace vmst::instrument
