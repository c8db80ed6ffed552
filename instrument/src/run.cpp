#include "vmst/instrument/run.h"

#include <cstddef>
#include <cstdio>
#include <cstring>
#include <type_traits>

namespace vmst::instrument {
namespace {

// Checkpoint bytes: plain values appended in a fixed order (same machine, same build: a
// checkpoint is for resuming a run, not an exchange format). Scalars only: a struct's padding
// bytes are indeterminate, and a checkpoint must be the same bytes for the same run (a served
// session and its replay are compared bit for bit); structs are written field by field, with
// their padding as zeros so that the layout is the one earlier checkpoints have.
template <typename T>
constexpr bool kIsScalar = std::is_arithmetic_v<T> || std::is_enum_v<T>;

class Bytes {
 public:
  template <typename T>
  void put(const T& value) {
    static_assert(kIsScalar<T>);
    const auto* p = reinterpret_cast<const std::uint8_t*>(&value);
    data.insert(data.end(), p, p + sizeof(T));
  }
  void put(const std::string& text) {
    put<std::uint64_t>(text.size());
    data.insert(data.end(), text.begin(), text.end());
  }
  std::vector<std::uint8_t> data;
};

class Reader {
 public:
  explicit Reader(std::span<const std::uint8_t> bytes) : bytes_(bytes) {}
  template <typename T>
  T get() {
    static_assert(kIsScalar<T>);
    T value;
    need(sizeof(T));
    std::memcpy(&value, bytes_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return value;
  }
  std::string get_string() {
    const auto size = get<std::uint64_t>();
    need(size);
    std::string text(reinterpret_cast<const char*>(bytes_.data() + at_), size);
    at_ += size;
    return text;
  }
  void skip(std::size_t size) {
    need(size);
    at_ += size;
  }
  std::span<const std::uint8_t> rest() const { return bytes_.subspan(at_); }

 private:
  void need(std::size_t size) const {
    if (at_ + size > bytes_.size()) throw RunError("checkpoint is truncated");
  }
  std::span<const std::uint8_t> bytes_;
  std::size_t at_ = 0;
};

constexpr std::uint64_t kCheckpointMagic = 0x766d73742d636b31ull;  // "vmst-ck1"

// The padding after `field` in a struct laid out as {field, next...} with next aligned to `align`.
template <typename T>
constexpr std::size_t padding_after(std::size_t align) {
  return (align - sizeof(T) % align) % align;
}

// The field-by-field layouts are the structs' own (the checkpoints written before them).
static_assert(offsetof(SetLoad, target) == sizeof(LoadMode) + padding_after<LoadMode>(alignof(double)) &&
              sizeof(SetLoad) == offsetof(SetLoad, target) + 4 * sizeof(double));
static_assert(offsetof(NormalStream::Memory, has_spare) == 2 * sizeof(double));
static_assert(sizeof(SensorMemory) ==
              kSensorCount * (sizeof(NormalStream::Memory) + sizeof(std::int64_t) + sizeof(double)));

void put_zeros(Bytes& out, std::size_t count) { out.data.insert(out.data.end(), count, 0); }

void put_load(Bytes& out, const SetLoad& load) {
  out.put(load.mode);
  put_zeros(out, padding_after<LoadMode>(alignof(double)));
  for (double v : {load.target, load.rate, load.tolerance, load.settle_time}) out.put(v);
}

SetLoad get_load(Reader& in) {
  SetLoad load;
  load.mode = in.get<LoadMode>();
  in.skip(padding_after<LoadMode>(alignof(double)));
  for (double* v : {&load.target, &load.rate, &load.tolerance, &load.settle_time}) *v = in.get<double>();
  return load;
}

// NormalStream::Memory {uint64 state, double spare, bool has_spare} padded to 8 bytes.
constexpr std::size_t kStreamMemoryTail = sizeof(NormalStream::Memory) - 2 * sizeof(double) - sizeof(bool);

void put_sensors(Bytes& out, const SensorMemory& m) {
  for (const NormalStream::Memory& noise : m.noise) {
    out.put(noise.state);
    out.put(noise.spare);
    out.put(noise.has_spare);
    put_zeros(out, kStreamMemoryTail);
  }
  for (std::int64_t n : m.samples_taken) out.put(n);
  for (double v : m.latest) out.put(v);
}

SensorMemory get_sensors(Reader& in) {
  SensorMemory m;
  for (NormalStream::Memory& noise : m.noise) {
    noise.state = in.get<std::uint64_t>();
    noise.spare = in.get<double>();
    noise.has_spare = in.get<bool>();
    in.skip(kStreamMemoryTail);
  }
  for (std::int64_t& n : m.samples_taken) n = in.get<std::int64_t>();
  for (double& v : m.latest) v = in.get<double>();
  return m;
}

}  // namespace

void add_parameter(SessionMetadata& metadata, std::string_view key, double value, std::string_view unit) {
  char number[32];
  std::snprintf(number, sizeof number, "%.9g", value);
  metadata.parameters.append(key).append(" = ").append(number);
  if (!unit.empty()) metadata.parameters.append(" ").append(unit);
  metadata.parameters += '\n';
}

RunConfig run_config(const PlanSummary& plan) {
  RunConfig config;
  config.time_compression = plan.compression.factor;
  config.projections = plan.scaled.projections;
  config.controller.cell_radius = 0.5 * plan.scaled.cell_diameter;
  config.controller.cycle = kDemStepsPerCycle * plan.dem.time_step;
  config.controller.servo.max_speed = plan.preset.levers.servo_max_speed;
  return config;
}

std::string expanded_text(const Timeline& timeline) {
  std::string text;
  char line[256];
  for (std::size_t i = 0; i < timeline.actions.size(); ++i) {
    const PlannedAction& a = timeline.actions[i];
    std::snprintf(line, sizeof line,
                  "%zu %s line=%d start=%.9g s duration=%.9g s angle=%.9g rad stress=%.9g Pa\n", i,
                  action_name(a.action), a.line, a.start, a.duration, a.angle, a.stress);
    text += line;
  }
  return text;
}

SessionMetadata session_metadata(const Protocol& protocol, const Timeline& timeline, const PlanSummary& plan,
                                 const RunConfig& config, const std::string& vmst_version) {
  SessionMetadata m;
  m.name = protocol.name;
  m.protocol_file = protocol.file;
  m.protocol_text = protocol.text;
  m.preset = std::string(plan.preset.name);
  m.vmst_version = vmst_version;
  m.seed = protocol.seed;
  m.time_compression = config.time_compression;
  m.protocol_expanded = expanded_text(timeline);
  auto add = [&](const std::string& key, double value, const std::string& unit) { add_parameter(m, key, value, unit); };
  const Material& material = protocol.sample.material;
  m.parameters += std::string("material = ") + material_name(material.kind) + "\n";
  add("material.density", material.density, "kg/m^3");
  add("material.youngs_modulus", material.youngs_modulus, "Pa");
  add("material.contact_stiffness", material.contact_stiffness, "N/m");
  add("material.caking_time", material.caking_time, "s");
  add("material.friction", material.friction, "");
  add("material.cohesion_number", material.cohesion_number, "");
  add("cell.scale", plan.scaled.cell_scale, "");
  add("cell.diameter", plan.scaled.cell_diameter, "m");
  add("cell.fill_height", plan.scaled.fill_height, "m");
  add("cell.particles_estimated", plan.scaled.particles, "");
  add("scan.projections", static_cast<double>(config.projections), "");
  add("scan.voxel_size", plan.scaled.voxel_size, "m");
  add("dem.stiffness_estimated", plan.dem.stiffness, "N/m");
  add("dem.time_step_estimated", plan.dem.time_step, "s");
  add("run.max_inertial_number", plan.preset.levers.max_inertial_number, "");
  add("run.settle_fraction", plan.preset.levers.settle_fraction, "");
  add("run.servo_max_speed", plan.preset.levers.servo_max_speed, "m/s");
  add("clock.time_compression", config.time_compression, "");
  add("clock.inertial_number", plan.compression.inertial_number, "");
  add("controller.cycle", config.controller.cycle, "s");
  add("controller.servo.gain", config.controller.servo.gain, "1/s");
  add("controller.servo.max_speed", config.controller.servo.max_speed, "m/s");
  add("controller.min_gap", config.controller.min_gap, "m");
  add("controller.max_gap", config.controller.max_gap, "m");
  add("controller.max_force", config.controller.max_force, "N");
  add("controller.load_timeout", config.controller.load_timeout, "s");
  for (int i = 0; i < kSensorCount; ++i) {
    const auto id = static_cast<SensorId>(i);
    const SensorParams& p = config.sensors.of(id);
    const std::string name = std::string("sensors.") + sensor_name(id);
    add(name + ".noise_sd", p.noise_sd, sensor_units(id));
    add(name + ".resolution", p.resolution, sensor_units(id));
    add(name + ".bias", p.bias, sensor_units(id));
    add(name + ".drift_rate", p.drift_rate, std::string(sensor_units(id)) + "/s");
    add(name + ".sample_rate", p.sample_rate, "Hz");
  }
  for (const EffectSetting& setting : protocol.effects)
    for (std::size_t k = 0; k < setting.values.size(); ++k)
      add("effects." + setting.name + "." + std::string(find_effect_type(setting.name)->parameters[k].name),
          setting.values[k], "SI");
  return m;
}

ProtocolRun::ProtocolRun(const Protocol& protocol, const Timeline& timeline, const RunConfig& config,
                         Cell& cell, Scanner& scanner)
    : protocol_(protocol),
      timeline_(timeline),
      config_(config),
      cell_(cell),
      scanner_(scanner),
      clock_(config.time_compression),
      sensors_(config.sensors, protocol.seed),
      controller_(config.controller, cell, clock_, sensors_, effects_) {
  for (const EffectSetting& setting : protocol.effects) effects_.set(setting);
}

std::vector<std::uint8_t> ProtocolRun::save() const {
  Bytes out;
  out.put(kCheckpointMagic);
  out.put(clock_.instrument_time());
  out.put(clock_.simulated_time());
  out.put(clock_.rest_ageing());
  const ControllerMemory& m = controller_.memory();
  out.put(m.state);
  out.put(m.fault);
  out.put(m.mode);
  put_load(out, m.load);
  for (double v : {m.setpoint, m.load_deadline, m.settled_since, m.held_gap, m.angle, m.target_angle,
                   m.angular_velocity, m.scan_duration})
    out.put(v);
  put_sensors(out, sensors_.memory());
  out.put<std::uint64_t>(effects_.settings().size());
  for (const EffectSetting& setting : effects_.settings()) {
    out.put(setting.name);
    out.put<std::uint64_t>(setting.values.size());
    for (double v : setting.values) out.put(v);
  }
  const std::vector<std::uint8_t> cell = cell_.save();
  out.data.insert(out.data.end(), cell.begin(), cell.end());
  return std::move(out.data);
}

void ProtocolRun::restore(std::span<const std::uint8_t> bytes) {
  Reader in(bytes);
  if (in.get<std::uint64_t>() != kCheckpointMagic) throw RunError("not a vmst run checkpoint");
  const double instrument = in.get<double>(), simulated = in.get<double>(), rested = in.get<double>();
  clock_.restore(instrument, simulated, rested);
  ControllerMemory m;
  m.state = in.get<ControllerState>();
  m.fault = in.get_string();
  m.mode = in.get<LoadMode>();
  m.load = get_load(in);
  for (double* v : {&m.setpoint, &m.load_deadline, &m.settled_since, &m.held_gap, &m.angle, &m.target_angle,
                    &m.angular_velocity, &m.scan_duration})
    *v = in.get<double>();
  controller_.restore(m);
  sensors_.restore(get_sensors(in));
  effects_ = EffectSet();
  const auto count = in.get<std::uint64_t>();
  for (std::uint64_t i = 0; i < count; ++i) {
    EffectSetting setting{in.get_string(), {}};
    const auto values = in.get<std::uint64_t>();
    for (std::uint64_t k = 0; k < values; ++k) setting.values.push_back(in.get<double>());
    effects_.set(setting);
  }
  cell_.restore(in.rest());
}

std::int64_t ProtocolRun::restore_from(const std::string& session_path) {
  const SessionInfo info = read_session_info(session_path);
  if (info.last_checkpoint < 0) return 0;
  restore(read_truth(session_path, info.last_checkpoint).checkpoint);
  return info.last_checkpoint + 1;
}

std::string ProtocolRun::wait(const std::function<bool()>& on_cycle) {
  ControllerState state = controller_.state();
  if (on_cycle) {
    // Controller::run_until_done, one cycle at a time, with the caller asked after each.
    for (std::int64_t i = 0; i < config_.max_cycles_per_action; ++i) {
      if (state == ControllerState::idle || state == ControllerState::holding || state == ControllerState::fault)
        break;
      controller_.cycle();
      if (!on_cycle()) {
        controller_.stop();
        state = controller_.state();
        if (state == ControllerState::loading) return "interrupted while loading";
        break;
      }
      state = controller_.state();
    }
  } else {
    state = controller_.run_until_done(config_.max_cycles_per_action);
  }
  if (state == ControllerState::fault) return "fault: " + controller_.fault_reason();
  if (state != ControllerState::holding && state != ControllerState::idle)
    return "not done after " + std::to_string(config_.max_cycles_per_action) + " cycles";
  return "";
}

void ProtocolRun::execute(SessionWriter& session) {
  const std::vector<PlannedAction>& actions = timeline_.actions;
  // A reset after a failed step, with at most checkpoints and effect changes between: the run goes on.
  const auto is_reset_next = [&](std::size_t after) {
    for (std::size_t i = after + 1; i < actions.size(); ++i) {
      if (std::holds_alternative<Reset>(actions[i].action)) return true;
      if (!std::holds_alternative<Checkpoint>(actions[i].action) && !std::holds_alternative<ChangeEffects>(actions[i].action))
        return false;
    }
    return false;
  };
  for (auto index = static_cast<std::size_t>(session.completed_steps()); index < actions.size(); ++index) {
    const PlannedAction& planned = actions[index];
    const std::string failure = execute_action(planned, session);
    if (!failure.empty() && !is_reset_next(index))
      throw RunError("step " + std::to_string(index) + " (" + action_name(planned.action) + ", line " +
                     std::to_string(planned.line) + "): " + failure);
  }
}

std::string ProtocolRun::execute_action(const PlannedAction& planned, SessionWriter& session,
                                        const std::function<bool()>& on_cycle, const ScanExposure& exposure) {
  StepRecord step;
  StepTruth truth;
  step.action = action_name(planned.action);
  step.instrument_start = clock_.instrument_time();
  std::string failure;  // a refused command or a fault; the step is recorded either way
  if (const auto* load = std::get_if<SetLoad>(&planned.action)) {
    failure = controller_.set_load(*load);
    if (failure.empty()) failure = wait(on_cycle);
  } else if (const auto* hold = std::get_if<Hold>(&planned.action)) {
    failure = controller_.hold(hold->duration);
  } else if (const auto* move = std::get_if<ShearMove>(&planned.action)) {
    failure = controller_.shear(move->to, move->angular_velocity);
    if (failure.empty()) failure = wait(on_cycle);
  } else if (const auto* scan = std::get_if<Scan>(&planned.action)) {
    // The radiographs see the sample as it is when the scan starts; the scan time is a rest.
    truth.particles = cell_.particles();
    double rest = scan->is_aborted() ? scan->aborted_after : scan->settings.duration();
    bool is_aborted = scan->is_aborted();  // a protocol's aborted scan takes no radiographs
    if (!is_aborted) {
      const std::int64_t projections = config_.projections > 0 ? config_.projections : scan->settings.projections;
      step.tomogram = scanner_.scan(truth.particles, scan->settings, projections, effects_.imaging_errors());
      step.projections = scanner_.radiographs();
      if (const std::optional<double> ran = exposure ? exposure(rest) : std::nullopt) {
        is_aborted = true;
        rest = *ran;
        step.tomogram.reset();  // no part of an aborted scan is presented as a tomogram
        step.projections.reset();
      }
    }
    if (is_aborted) step.action = "scan_aborted";
    failure = controller_.scan(rest);
    if (failure.empty()) failure = wait(on_cycle);
  } else if (std::holds_alternative<Checkpoint>(planned.action)) {
    truth.particles = cell_.particles();
    truth.checkpoint = save();
  } else if (const auto* change = std::get_if<ChangeEffects>(&planned.action)) {
    for (const EffectSetting& setting : change->settings) effects_.set(setting);
  } else if (std::holds_alternative<Reset>(planned.action)) {
    controller_.reset();
  }
  step.instrument_end = clock_.instrument_time();
  step.simulated_time = clock_.simulated_time();
  step.angle = controller_.commanded_angle();
  step.stress_setpoint = controller_.stress_setpoint();
  step.sensors = sensors_.take_series();
  session.write_step(std::move(step), truth);
  return failure;
}

}  // namespace vmst::instrument
