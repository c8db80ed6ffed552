// The served instrument: the controller, cell, scanner and session writer of a protocol run
// (ProtocolRun), driven by commands as they come instead of by a protocol file.
//
// The session records what `vmst run` of the replay protocol records: the same parameters
// (prepare_run) and, rewritten after every action, the replay protocol's expanded timeline.
//
// Every command that makes the instrument act (a load, a move, a hold, a scan, a checkpoint,
// an effect switched by the control channel) is first written as one protocol step, then
// parsed and expanded by the protocol code itself (parse_protocol, expand), and the action it
// gives is executed by ProtocolRun::execute_action and recorded as the session's next step.
// So the session is a protocol run of the steps recorded, and replay_protocol() is a protocol
// file that `vmst run` turns into the same session (the test compares the sensor series and
// the truth tables). What the protocol code refuses is refused as -222 with its message.
// The run is prepared for the setup protocol's envelope (protocol.h: the contact stiffness
// for its highest load, the clock for its fastest rotation at its lowest load); loads and
// moves outside it are refused (-222) and the replay protocol pins it.
//
// Asynchronous, as the real instrument: start_*() returns at once and a worker thread runs the
// action in instrument time, one at a time (a second one while one runs is -221). After every
// controller cycle the worker publishes a snapshot; queries read it and never wait for the DEM.
// The clock runs as fast as the DEM goes unless a speed is set (instrument seconds per wall
// second), then the worker waits for the wall clock.
//
// Defined states: stop() ends a move at the angle reached (the replay shears to that angle; it
// matches to round-off, the last increment of a stopped move being recomputed). abort_scan()
// ends a scan at the instrument time reached, HOLDING at the load (the replay's scan step says
// `aborted_after`; the session records `scan_aborted`, without tomogram). shutdown()
// stops a move, lets a scan or hold finish, interrupts a load, records that step and joins the
// worker. A fault (the controller's or an injected drive stall) is cleared by reset(), *RST,
// which on a loaded instrument is a `reset` step: the replay protocol holds the whole session,
// the fault step (a controller fault recurs in the replay; a stalled move is a shear to the
// angle reached, with a comment), the reset and what followed. Only an error a protocol cannot
// reproduce (an exception, a command the controller refused) ends the replay, which says so.
#pragma once

#include <array>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "vmst/instrument/preset.h"
#include "vmst/instrument/run.h"
#include "vmst/instrument/serve/status.h"

namespace vmst::instrument::serve {

// What a client may see: the instrument's own state and readings, never the truth.
struct Snapshot {
  ControllerState state = ControllerState::idle;  // as the controller has it
  bool is_busy = false;                           // an action runs
  std::string action;                             // the running (or last) action's name
  LoadMode mode = LoadMode::stress;
  double stress_setpoint = 0;  // [Pa]
  double commanded_angle = 0;  // [rad]
  double target_angle = 0;     // [rad]
  double instrument_time = 0, simulated_time = 0;  // [s]
  std::array<double, kSensorCount> readings{};     // the sensors' latest readings [SI]
  std::int64_t steps = 0;                          // session steps recorded
  std::int64_t last_scan_step = -1;                // the step holding the last tomogram
  bool is_last_scan_aborted = false;               // the last scan started was aborted (until one completes)
  std::string fault;                               // "" unless in fault
  std::array<bool, kSensorCount> dropped{};        // injected dropouts: no data from the sensor
  // The state name a client sees: IDLE, LOADING, HOLDING, SHEARING, SCANNING or FAULT.
  std::string state_name() const;
  bool is_faulted() const { return !fault.empty(); }
};

// The control channel's view: the cell's true values and the active effects.
struct GroundTruth {
  std::array<double, kSensorCount> value{};  // normal force, torque, gap, upper and lower angle
  std::size_t particles = 0;
};

struct InstrumentSetup {
  Protocol protocol;  // the sample, seed, limits, scan defaults and effects (its steps unused)
  RunConfig config;
  RunLevers levers;   // the preset's: the settle fraction applies to every load
  std::string session_directory;  // where the SessionWriter writes (for SCAN:RESult?)
};

class Instrument {
 public:
  Instrument(InstrumentSetup setup, Cell& cell, Scanner& scanner, SessionWriter& session, StatusModel& status);
  ~Instrument();
  Instrument(const Instrument&) = delete;
  Instrument& operator=(const Instrument&) = delete;

  // Commands that act: each refuses with ScpiException (-221 busy or wrong state, -222 values
  // the protocol code rejects) or starts the action and returns.
  void start_load(const SetLoad& load);
  void start_shear_to(double angle, double angular_velocity);  // [rad], [rad/s]
  void start_shear_by(double angle, double angular_velocity);
  void start_hold(double duration);                            // [s]
  void start_scan(const ScanSettings& settings);
  void start_checkpoint();
  void start_effect(const EffectSetting& setting);  // control channel only
  // Ends a move at the angle reached.
  void stop();
  // SCAN:ABORt: the running scan ends at the instrument time reached, its radiographs
  // discarded, the instrument HOLDING at the current load; -221 when no scan runs. With a clock
  // speed, the instrument time reached is the paced time since the scan started; without one,
  // the scan's instrument time passes only once its radiographs are computed, so an abort
  // during the computation (which runs to its end first) ends the scan where it started.
  void abort_scan();
  // *RST: a move stops, a scan is aborted, the controller drops the load and leaves a fault
  // (a `reset` step when it was not idle); a drive stall is cleared if its injection is off.
  // Waits for the running action to end first.
  void reset();

  // Blocks until no action runs, at most `timeout` [wall s]; true when idle.
  bool wait_idle(double timeout);
  Snapshot snapshot() const;
  GroundTruth truth() const;
  EffectSetting effect(const std::string& name) const;  // the current setting (off if unset)

  // Control channel: clock speed (instrument s per wall s; 0: as fast as it computes), and the
  // faults that are not protocol effects.
  void set_speed(double speed);
  double speed() const;
  void set_drive_stall(bool on);  // a move in progress stops and the instrument faults
  bool drive_stall() const;
  void set_dropout(SensorId sensor, bool on);  // queries of the sensor answer -230

  // The protocol that replays the session: the setup's protocol without its steps, then the
  // steps recorded (up to an error a protocol cannot reproduce, see above).
  std::string replay_protocol() const;
  const std::string& session_directory() const { return setup_.session_directory; }

  // Interrupts what is running (see above), records it and stops the worker. Idempotent.
  void shutdown();

 private:
  enum class Kind { load, strain, shear, hold, scan, checkpoint, effects, reset };
  void start(Kind kind, const std::string& step);
  void check_state(Kind kind) const;  // with mutex_ held
  void worker();
  bool on_cycle();        // worker: pace, publish; false to stop a move
  std::optional<double> scan_exposure(double duration);  // worker: the scan's paced time, or where it was aborted
  void pace();            // worker: wait for the wall clock when a speed is set
  void publish_locked();  // worker, with mutex_ held: snapshot, truth, status conditions
  std::string replay_locked() const;  // replay_protocol(), with mutex_ held
  // The session's expanded protocol: the replay protocol's timeline, as `vmst run` of it records it.
  void record_expanded(const std::string& replay);

  InstrumentSetup setup_;
  Cell& cell_;
  SessionWriter& session_;
  StatusModel& status_;
  Envelope envelope_;   // what the run is prepared for: loads and moves outside are refused
  std::string header_;  // the setup's protocol as YAML, without steps, its envelope pinned
  Timeline timeline_;   // unused by execute_action; ProtocolRun holds a reference
  ProtocolRun run_;

  mutable std::mutex mutex_;
  std::condition_variable wake_;  // the worker: a new action, a stop, shutdown, a speed change
  std::condition_variable idle_;  // waiters: the action ended
  std::vector<std::string> steps_;  // protocol steps (YAML flow), one per action
  std::optional<std::size_t> replay_end_;  // steps after this are not replayable
  std::string replay_end_reason_;
  std::optional<PlannedAction> pending_;
  Kind running_kind_ = Kind::load;
  bool is_running_ = false, stop_requested_ = false, is_shut_down_ = false;
  bool abort_requested_ = false;
  std::optional<double> aborted_after_;  // of the scan running, once scan_exposure ended it
  bool drive_stall_ = false, stalled_ = false;
  double speed_ = 0;
  double pace_wall_ = 0, pace_instrument_ = 0;  // where pacing started [wall s, instrument s]
  Snapshot snapshot_;
  GroundTruth truth_;
  std::vector<EffectSetting> effects_;  // as set so far
  std::thread worker_;
};

}  // namespace vmst::instrument::serve
