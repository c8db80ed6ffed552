#include "vmst/instrument/serve/instrument.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "vmst/instrument/plan_summary.h"

namespace vmst::instrument::serve {
namespace {

using namespace error_code;

double wall_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// SI values written so that the protocol parser reads back the same double (%.17g, SI units).
std::string si(double value, const char* unit) {
  char text[64];
  std::snprintf(text, sizeof text, "%.17g", value);
  return *unit ? std::string(text) + " " + unit : std::string(text);
}

const char* si_unit(Dimension dimension) {
  switch (dimension) {
    case Dimension::dimensionless: return "";
    case Dimension::length: return "m";
    case Dimension::time: return "s";
    case Dimension::angle: return "rad";
    case Dimension::angular_velocity: return "rad/s";
    case Dimension::velocity: return "m/s";
    case Dimension::stress: return "Pa";
    case Dimension::stress_rate: return "Pa/s";
    case Dimension::force: return "N";
    case Dimension::torque: return "N m";
    case Dimension::density: return "kg/m^3";
    case Dimension::stiffness: return "N/m";
    case Dimension::voltage: return "V";
  }
  return "";
}

std::string shear_step(double to, double angular_velocity) {
  return "shear: {to: " + si(to, "rad") + ", velocity: " + si(angular_velocity, "rad/s") + "}";
}

// The setup's protocol as YAML without its steps, its envelope pinned: the head of every
// protocol text built here, so that a replay is prepared as the served run was.
std::string protocol_header(const Protocol& protocol, const Envelope& envelope) {
  YAML::Node root = YAML::Load(protocol.text);
  root.remove("steps");
  root["envelope"]["lowest_stress"] = si(envelope.lowest_stress, "Pa");
  root["envelope"]["highest_stress"] = si(envelope.highest_stress, "Pa");
  if (envelope.fastest_rotation > 0) root["envelope"]["fastest_rotation"] = si(envelope.fastest_rotation, "rad/s");
  YAML::Emitter out;
  out << root;
  return "# Written by vmst serve: replays a served session (vmst run on it gives the same session).\n" +
         std::string(out.c_str()) + "\n";
}

Envelope template_envelope(const Protocol& protocol) {
  std::vector<Problem> problems;
  return run_envelope(protocol, expand(protocol, problems));
}

}  // namespace

std::string Snapshot::state_name() const {
  if (is_faulted()) return "FAULT";
  if (is_busy && action == "scan") return "SCANNING";
  if (is_busy && action == "shear") return "SHEARING";
  if (is_busy && action == "set_load" && state != ControllerState::holding) return "LOADING";
  switch (state) {
    case ControllerState::idle: return "IDLE";
    case ControllerState::loading: return "LOADING";
    case ControllerState::holding: return "HOLDING";
    case ControllerState::shearing: return "SHEARING";
    case ControllerState::scanning: return "SCANNING";
    case ControllerState::fault: return "FAULT";
  }
  return "IDLE";
}

Instrument::Instrument(InstrumentSetup setup, Cell& cell, Scanner& scanner, SessionWriter& session,
                       StatusModel& status)
    : setup_(std::move(setup)),
      cell_(cell),
      session_(session),
      status_(status),
      envelope_(template_envelope(setup_.protocol)),
      header_(protocol_header(setup_.protocol, envelope_)),
      run_(setup_.protocol, timeline_, setup_.config, cell, scanner),
      effects_(setup_.protocol.effects) {
  truth_.particles = cell_.particles().size();
  {
    std::lock_guard lock(mutex_);
    publish_locked();
  }
  record_expanded(replay_protocol());
  worker_ = std::thread([this] { worker(); });
}

Instrument::~Instrument() { shutdown(); }

void Instrument::start_load(const SetLoad& load) {
  if (load.mode == LoadMode::strain) return start(Kind::strain, "set_load: {mode: strain}");
  std::string step = "set_load: {mode: stress, target: " + si(load.target, "Pa") + ", rate: " + si(load.rate, "Pa/s");
  if (load.tolerance > 0) step += ", tolerance: " + si(load.tolerance, "Pa");  // else the protocol's 2 %
  start(Kind::load, step + ", settle: " + si(load.settle_time, "s") + "}");
}

void Instrument::start_shear_to(double angle, double angular_velocity) {
  start(Kind::shear, shear_step(angle, angular_velocity));
}

void Instrument::start_shear_by(double angle, double angular_velocity) {
  start(Kind::shear, "shear: {by: " + si(angle, "rad") + ", velocity: " + si(angular_velocity, "rad/s") + "}");
}

void Instrument::start_hold(double duration) { start(Kind::hold, "hold: {duration: " + si(duration, "s") + "}"); }

void Instrument::start_scan(const ScanSettings& s) {
  std::string step = "scan: {projections: " + std::to_string(s.projections) + ", photons: " + si(s.photons, "") +
                     ", binning: " + std::to_string(s.binning) + ", voxel: " + si(s.voxel_size, "m") +
                     ", arc: " + si(s.arc, "rad") + ", exposure: " + si(s.exposure, "s");
  if (s.is_cone_beam)
    step += ", geometry: cone, source_distance: " + si(s.source_distance, "m") +
            ", detector_distance: " + si(s.detector_distance, "m");
  step += std::string(", keep_projections: ") + (s.keep_projections ? "true" : "false") + "}";
  start(Kind::scan, step);
}

void Instrument::start_checkpoint() { start(Kind::checkpoint, "checkpoint"); }

void Instrument::start_effect(const EffectSetting& setting) {
  const EffectType* type = find_effect_type(setting.name);
  if (!type || type->parameters.size() != setting.values.size())
    throw ScpiException(kIllegalParameterValue, "no effect '" + setting.name + "' with these parameters");
  std::string values;
  if (setting.is_off()) {
    values = "off";
  } else {
    for (std::size_t i = 0; i < setting.values.size(); ++i)
      values += (i ? ", " : "{") + std::string(type->parameters[i].name) + ": " +
                si(setting.values[i], si_unit(type->parameters[i].dimension));
    values += "}";
  }
  start(Kind::effects, "effects: {" + setting.name + ": " + values + "}");
}

void Instrument::check_state(Kind kind) const {
  const Snapshot& s = snapshot_;
  if (kind == Kind::checkpoint || kind == Kind::effects || kind == Kind::reset) return;
  if (s.is_faulted()) throw ScpiException(kSettingsConflict, "in fault (" + s.fault + "); *RST first");
  if (kind == Kind::load) {
    if (s.state != ControllerState::idle && s.state != ControllerState::holding &&
        s.state != ControllerState::loading)
      throw ScpiException(kSettingsConflict, "the instrument is " + s.state_name());
    return;
  }
  if (s.state != ControllerState::holding)
    throw ScpiException(kSettingsConflict, s.state == ControllerState::idle
                                               ? "not under load; set a load first (LOAD:STRess)"
                                               : "the load has not settled (" + s.state_name() + ")");
}

void Instrument::start(Kind kind, const std::string& step) {
  std::lock_guard lock(mutex_);
  if (is_shut_down_) throw ScpiException(kExecutionError, "the instrument is shutting down");
  if (is_running_)
    throw ScpiException(kSettingsConflict, "busy (" + snapshot_.action + "); wait with *OPC? or stop it");
  check_state(kind);
  // The protocol code decides what the step means and whether its values are allowed.
  std::string text = header_ + "steps:\n";
  for (const std::string& s : steps_) text += "  - " + s + "\n";
  text += "  - " + step + "\n";
  ProtocolResult parsed = parse_protocol(text, "served");
  std::vector<Problem> problems = std::move(parsed.problems);
  Timeline timeline = expand(parsed.protocol, problems);
  if (!problems.empty()) throw ScpiException(kDataOutOfRange, problems.front().field + ": " + problems.front().message);
  if (timeline.actions.size() != steps_.size() + 1)
    throw ScpiException(kSystemError, "the step expanded to " + std::to_string(timeline.actions.size() - steps_.size()) + " actions");
  PlannedAction& action = timeline.actions.back();
  // The run is prepared for its envelope (contact stiffness, time compression): outside it the
  // DEM would leave the regime the preset was sized for.
  if (const auto* load = std::get_if<SetLoad>(&action.action);
      load && load->mode == LoadMode::stress &&
      (load->target < envelope_.lowest_stress || load->target > envelope_.highest_stress))
    throw ScpiException(kDataOutOfRange, format_quantity(load->target, Dimension::stress) +
                                             " is outside the stresses the run is prepared for (" +
                                             format_quantity(envelope_.lowest_stress, Dimension::stress) + " to " +
                                             format_quantity(envelope_.highest_stress, Dimension::stress) +
                                             "; serve a protocol whose steps or envelope reach it)");
  if (const auto* move = std::get_if<ShearMove>(&action.action);
      move && move->angular_velocity > envelope_.fastest_rotation * (1 + 1e-12))
    throw ScpiException(kDataOutOfRange, format_quantity(move->angular_velocity, Dimension::angular_velocity) +
                                             " is faster than the run is prepared for (" +
                                             format_quantity(envelope_.fastest_rotation, Dimension::angular_velocity) +
                                             "; serve a protocol whose steps or envelope reach it)");
  if (auto* load = std::get_if<SetLoad>(&action.action)) load->settle_time *= setup_.levers.settle_fraction;
  if (const auto* change = std::get_if<ChangeEffects>(&action.action))
    for (const EffectSetting& setting : change->settings) {
      std::erase_if(effects_, [&](const EffectSetting& e) { return e.name == setting.name; });
      if (!setting.is_off()) effects_.push_back(setting);
    }
  steps_.push_back(step);
  pending_ = std::move(action);
  is_running_ = true;
  running_kind_ = kind;
  stop_requested_ = abort_requested_ = false;
  pace_wall_ = wall_seconds();
  pace_instrument_ = snapshot_.instrument_time;
  snapshot_.is_busy = true;
  snapshot_.action = action_name(pending_->action);
  publish_locked();
  wake_.notify_all();
}

void Instrument::worker() {
  std::unique_lock lock(mutex_);
  while (true) {
    wake_.wait(lock, [&] { return pending_.has_value() || is_shut_down_; });
    if (!pending_) return;
    std::optional<PlannedAction> taken;
    taken.swap(pending_);
    const PlannedAction& action = *taken;
    lock.unlock();
    std::string failure;
    try {
      failure = run_.execute_action(
          action, session_, [this] { return on_cycle(); }, [this](double duration) { return scan_exposure(duration); });
    } catch (const std::exception& error) {  // the session could not be written, the DEM failed
      failure = std::string("error: ") + error.what();
    }
    pace();  // a hold or a scan takes its instrument time on the wall clock too
    lock.lock();
    const Controller& controller = run_.controller();
    if (const auto* move = std::get_if<ShearMove>(&action.action); move && controller.commanded_angle() != move->to)
      steps_.back() = shear_step(controller.commanded_angle(), move->angular_velocity);
    if (aborted_after_) {  // the scan step as a protocol replays it: "scan: {..., keep_projections: x}"
      steps_.back().insert(steps_.back().size() - 1, ", aborted_after: " + si(*aborted_after_, "s"));
      snapshot_.is_last_scan_aborted = true;
    } else if (std::holds_alternative<Scan>(action.action) && failure.empty()) {
      snapshot_.is_last_scan_aborted = false;
    }
    if (stalled_ && std::holds_alternative<ShearMove>(action.action)) {
      status_.push_error({kDriveStall, "the upper piston stopped at " +
                                           format_quantity(controller.commanded_angle(), Dimension::angle)});
      // A protocol shears to the angle reached; the fault it cannot have ends at the reset.
      steps_.back() += "  # the drive stalled here (injected): in fault until *RST";
    }
    if (!failure.empty()) {
      if (controller.state() == ControllerState::fault)
        status_.push_error({failure.find("not reached") != std::string::npos ? kLoadNotReached : kInstrumentFault,
                            controller.fault_reason()});
      else if (!is_shut_down_)
        status_.push_error({kExecutionError, failure});
      // A controller fault recurs in the replay, which goes on after the reset as the session
      // did; any other failure (an exception, a refused command) a protocol cannot reproduce.
      if (controller.state() != ControllerState::fault && !replay_end_) {
        replay_end_ = steps_.size();
        replay_end_reason_ = "step " + std::to_string(steps_.size() - 1) + ": " + failure;
      }
    }
    // Written with the lock released: queries do not wait for the disk.
    const std::string replay = replay_locked();
    lock.unlock();
    record_expanded(replay);
    lock.lock();
    is_running_ = false;
    stop_requested_ = false;
    publish_locked();
    if (std::holds_alternative<Scan>(action.action) && !aborted_after_) snapshot_.last_scan_step = snapshot_.steps - 1;
    abort_requested_ = false;
    aborted_after_.reset();
    status_.operations_complete();
    idle_.notify_all();
  }
}

bool Instrument::on_cycle() {
  pace();
  std::lock_guard lock(mutex_);
  publish_locked();
  if (drive_stall_ && run_.controller().state() == ControllerState::shearing) {
    stalled_ = true;
    return false;
  }
  return !(stop_requested_ || is_shut_down_);
}

std::optional<double> Instrument::scan_exposure(double duration) {
  const double start = run_.clock().instrument_time();
  std::unique_lock lock(mutex_);
  while (!abort_requested_) {
    // With a clock speed the exposure takes its wall time here, before the sample rests, so
    // that an abort finds it under way. A shutdown lets the scan finish at once.
    const double speed = speed_;
    if (is_shut_down_ || !(speed > 0)) return std::nullopt;
    const double due = pace_wall_ + (start + duration - pace_instrument_) / speed;
    if (wall_seconds() >= due) return std::nullopt;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(due - wall_seconds());
    wake_.wait_until(lock, deadline, [&] { return abort_requested_ || is_shut_down_ || speed_ != speed; });
  }
  const double paced = speed_ > 0 ? pace_instrument_ + (wall_seconds() - pace_wall_) * speed_ - start : 0;
  aborted_after_ = std::clamp(paced, 0.0, duration);
  return aborted_after_;
}

void Instrument::pace() {
  std::unique_lock lock(mutex_);
  const double speed = speed_;
  if (!(speed > 0)) return;
  const double due = pace_wall_ + (run_.clock().instrument_time() - pace_instrument_) / speed;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(due - wall_seconds());
  wake_.wait_until(lock, deadline, [&] { return stop_requested_ || is_shut_down_ || speed_ != speed; });
}

void Instrument::publish_locked() {
  const Controller& c = run_.controller();
  Snapshot& s = snapshot_;
  s.state = c.state();
  s.mode = c.mode();
  s.stress_setpoint = c.stress_setpoint();
  s.commanded_angle = c.commanded_angle();
  s.target_angle = c.memory().target_angle;
  s.instrument_time = run_.clock().instrument_time();
  s.simulated_time = run_.clock().simulated_time();
  for (int i = 0; i < kSensorCount; ++i) s.readings[i] = run_.sensors().latest(static_cast<SensorId>(i));
  s.steps = session_.completed_steps();
  s.is_busy = is_running_;
  s.fault = c.state() == ControllerState::fault ? c.fault_reason() : stalled_ ? "drive stall" : "";
  truth_.value = {cell_.normal_force(), cell_.torque(), cell_.piston_gap(), cell_.upper_angle(), cell_.lower_angle()};

  std::uint16_t operation = 0;
  if (s.state == ControllerState::loading || (is_running_ && running_kind_ == Kind::load))
    operation |= operation::kSettling;
  if (s.state == ControllerState::shearing || (is_running_ && running_kind_ == Kind::shear))
    operation |= operation::kSweeping;
  if (is_running_ && running_kind_ == Kind::scan) operation |= operation::kMeasuring;
  status_.set_operation(operation);
  std::uint16_t questionable = s.is_faulted() ? questionable::kFault : 0;
  if (s.is_last_scan_aborted) questionable |= questionable::kAborted;
  for (bool dropped : s.dropped)
    if (dropped) questionable |= questionable::kDropout;
  status_.set_questionable(questionable);
}

void Instrument::stop() {
  std::lock_guard lock(mutex_);
  if (is_running_ && running_kind_ == Kind::shear) stop_requested_ = true;
  wake_.notify_all();
}

void Instrument::abort_scan() {
  std::lock_guard lock(mutex_);
  if (!is_running_ || running_kind_ != Kind::scan) throw ScpiException(kSettingsConflict, "no scan is running");
  abort_requested_ = true;
  wake_.notify_all();
}

void Instrument::reset() {
  std::unique_lock lock(mutex_);
  if (is_running_) stop_requested_ = true;
  if (is_running_ && running_kind_ == Kind::scan) abort_requested_ = true;
  wake_.notify_all();
  idle_.wait(lock, [&] { return !is_running_; });
  const bool is_loaded = run_.controller().state() != ControllerState::idle;
  if (is_loaded) {  // the load drops: a `reset` step, recorded as the session's next step
    lock.unlock();
    start(Kind::reset, "reset");
    lock.lock();
    idle_.wait(lock, [&] { return !is_running_; });
  }
  if (!drive_stall_) stalled_ = false;
  publish_locked();
}

bool Instrument::wait_idle(double timeout) {
  std::unique_lock lock(mutex_);
  return idle_.wait_for(lock, std::chrono::duration<double>(timeout), [&] { return !is_running_; });
}

Snapshot Instrument::snapshot() const {
  std::lock_guard lock(mutex_);
  return snapshot_;
}

GroundTruth Instrument::truth() const {
  std::lock_guard lock(mutex_);
  return truth_;
}

EffectSetting Instrument::effect(const std::string& name) const {
  std::lock_guard lock(mutex_);
  for (const EffectSetting& e : effects_)
    if (e.name == name) return e;
  EffectSetting off{name, {}};
  if (const EffectType* type = find_effect_type(name))
    for (const auto& parameter : type->parameters) off.values.push_back(parameter.off);
  return off;
}

void Instrument::set_speed(double speed) {
  std::lock_guard lock(mutex_);
  speed_ = speed;
  pace_wall_ = wall_seconds();
  pace_instrument_ = snapshot_.instrument_time;
  wake_.notify_all();
}

double Instrument::speed() const {
  std::lock_guard lock(mutex_);
  return speed_;
}

void Instrument::set_drive_stall(bool on) {
  std::lock_guard lock(mutex_);
  drive_stall_ = on;
}

bool Instrument::drive_stall() const {
  std::lock_guard lock(mutex_);
  return drive_stall_;
}

void Instrument::set_dropout(SensorId sensor, bool on) {
  std::lock_guard lock(mutex_);
  snapshot_.dropped[static_cast<int>(sensor)] = on;
  if (!is_running_) publish_locked();
}

std::string Instrument::replay_protocol() const {
  std::lock_guard lock(mutex_);
  return replay_locked();
}

void Instrument::record_expanded(const std::string& replay) {
  ProtocolResult parsed = parse_protocol(replay, "replay.yaml");
  SessionMetadata metadata = session_.metadata();
  metadata.protocol_expanded = parsed.is_valid() ? expanded_text(expand_for(parsed.protocol, setup_.levers)) : "";
  try {
    session_.update_metadata(std::move(metadata));
  } catch (const SessionError& error) {
    status_.push_error({kExecutionError, error.what()});
  }
}

std::string Instrument::replay_locked() const {
  const std::size_t end = replay_end_.value_or(steps_.size());
  std::string text = header_;
  if (end < steps_.size())
    text += "# The session went on after an error a protocol cannot reproduce (" + std::to_string(steps_.size() - end) +
            " later step(s) left out): " + replay_end_reason_ + "\n";
  text += end == 0 ? "steps: []\n" : "steps:\n";
  for (std::size_t i = 0; i < end; ++i) text += "  - " + steps_[i] + "\n";
  return text;
}

void Instrument::shutdown() {
  {
    std::lock_guard lock(mutex_);
    if (is_shut_down_ && !worker_.joinable()) return;
    is_shut_down_ = true;
    wake_.notify_all();
  }
  if (worker_.joinable()) worker_.join();
}

}  // namespace vmst::instrument::serve
