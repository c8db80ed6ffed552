#include "vmst/instrument/serve/commands.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "vmst/instrument/version.h"

namespace vmst::instrument::serve {
namespace {

using namespace error_code;
constexpr double kDeg = std::numbers::pi / 180;

std::string number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", value);
  return text;
}

// Parameter count: exactly `count`.
void expect_parameters(const ParsedCommand& command, std::size_t count) {
  if (command.parameters.size() < count)
    throw ScpiException(kMissingParameter, command.header() + " takes " + std::to_string(count) + " parameter(s)");
  if (command.parameters.size() > count)
    throw ScpiException(kParameterNotAllowed, command.header() + " takes " + std::to_string(count) + " parameter(s)");
}

double number_arg(const ParsedCommand& command, Dimension dimension, std::string_view default_unit) {
  expect_parameters(command, 1);
  const double value = number_parameter(command.parameters[0], dimension, default_unit);
  return value;
}

double positive(double value, const ParsedCommand& command) {
  if (!(value > 0) || !std::isfinite(value))
    throw ScpiException(kDataOutOfRange, command.header() + " must be > 0");
  return value;
}

std::uint16_t register_arg(const ParsedCommand& command, long long max) {
  expect_parameters(command, 1);
  const long long value = integer_parameter(command.parameters[0]);
  if (value < 0 || value > max) throw ScpiException(kDataOutOfRange, "0 to " + std::to_string(max));
  return static_cast<std::uint16_t>(value);
}

// The common part of both channels: identification and the error queue.
void add_common(CommandTable& t, StatusModel& status) {
  t.add("*IDN", "identification: maker, model, serial (the seed), firmware", {}, [](const ParsedCommand& c) {
    expect_parameters(c, 0);
    return std::string("vmst,virtual micro torsional shear tester,0,") + kVersion;
  });
  t.add("*CLS", "clear the error queue and the event registers", [&status](const ParsedCommand& c) {
    expect_parameters(c, 0);
    status.clear();
    return std::string();
  }, {});
  t.add("*ESR", "standard event status register (read clears)", {}, [&status](const ParsedCommand& c) {
    expect_parameters(c, 0);
    return std::to_string(status.read_and_clear_esr());
  });
  t.add("*ESE", "standard event status enable", [&status](const ParsedCommand& c) {
    status.set_ese(static_cast<std::uint8_t>(register_arg(c, 255)));
    return std::string();
  }, [&status](const ParsedCommand& c) {
    expect_parameters(c, 0);
    return std::to_string(status.ese());
  });
  t.add("*SRE", "service request enable", [&status](const ParsedCommand& c) {
    status.set_sre(static_cast<std::uint8_t>(register_arg(c, 255)));
    return std::string();
  }, [&status](const ParsedCommand& c) {
    expect_parameters(c, 0);
    return std::to_string(status.sre());
  });
  t.add("*STB", "status byte", {}, [&status](const ParsedCommand& c) {
    expect_parameters(c, 0);
    return std::to_string(status.status_byte());
  });
  t.add("SYSTem:ERRor[:NEXT]", "the oldest error: code,\"text\" (0,\"No error\" when none)", {},
        [&status](const ParsedCommand& c) {
          expect_parameters(c, 0);
          return status.pop_error().to_string();
        });
  t.add("SYSTem:ERRor:COUNt", "number of queued errors", {}, [&status](const ParsedCommand& c) {
    expect_parameters(c, 0);
    return std::to_string(status.error_count());
  });
  t.add("SYSTem:VERSion", "SCPI version", {}, [](const ParsedCommand& c) {
    expect_parameters(c, 0);
    return std::string("1999.0");
  });
  t.add("SYSTem:HELP:HEADers", "every header of this channel, one string", {}, [&t](const ParsedCommand& c) {
    expect_parameters(c, 0);
    std::string list;
    for (const CommandEntry& e : t.entries())
      list += (list.empty() ? "" : " ") + e.pattern.text() + (e.query ? (e.set ? "[?]" : "?") : "");
    return quoted_string(list);
  });
}

}  // namespace

void CommandTable::add(std::string_view pattern, std::string_view help, Handler set, Handler query) {
  entries_.push_back({HeaderPattern(pattern), help, std::move(set), std::move(query)});
}

const CommandEntry* CommandTable::find(const ParsedCommand& command) const {
  for (const CommandEntry& entry : entries_)
    if (entry.pattern.matches(command)) return &entry;
  return nullptr;
}

std::string CommandTable::execute(std::string_view line, StatusModel& status) const {
  const ParsedMessage message = parse_message(line);
  std::string replies;
  bool has_reply = false;
  // MAV while a reply waits for the end of the message; the caller sends it at once.
  struct Sent {
    StatusModel& status;
    ~Sent() { status.set_message_available(false); }
  } sent{status};
  for (const ParsedCommand& command : message.commands) {
    const CommandEntry* entry = find(command);
    const Handler* handler = entry ? (command.is_query ? &entry->query : &entry->set) : nullptr;
    if (!handler || !*handler) {
      status.push_error({kUndefinedHeader, command.header()});
      return replies;  // IEEE 488.2: the rest of a message after a command error is not executed
    }
    try {
      std::string reply = (*handler)(command);
      if (command.is_query) {
        replies += (has_reply ? ";" : "") + reply;
        has_reply = true;
        status.set_message_available(true);
      }
    } catch (const ScpiException& error) {
      status.push_error(error.error());
      // A command error (-1xx) ends the message; an execution or device error does not.
      if (error.error().code <= -100 && error.error().code > -200) return replies;
    }
  }
  if (message.error) status.push_error(*message.error);
  return replies;
}

InstrumentChannel::InstrumentChannel(Instrument& instrument, StatusModel& status, const InstrumentSetup& setup)
    : instrument_(instrument),
      status_(status),
      scan_defaults_(setup.protocol.scan_defaults),
      cell_radius_(setup.config.controller.cell_radius) {
  defaults();
  CommandTable& t = table_;
  add_common(t, status_);
  Instrument& in = instrument_;

  t.add("*RST", "reset: a move stops, the load drops, a cleared fault ends, settings to defaults",
        [this, &in](const ParsedCommand& c) {
          expect_parameters(c, 0);
          in.reset();
          defaults();
          return std::string();
        }, {});
  t.add("*OPC", "set ESR bit 0 when the running action ends", [this, &in](const ParsedCommand& c) {
    expect_parameters(c, 0);
    status_.request_opc(!in.snapshot().is_busy);
    return std::string();
  }, [this](const ParsedCommand& c) {
    expect_parameters(c, 0);
    wait_until_idle();
    return std::string("1");
  });
  t.add("*WAI", "wait until the running action ends", [this](const ParsedCommand& c) {
    expect_parameters(c, 0);
    wait_until_idle();
    return std::string();
  }, {});
  t.add("*TST", "self-test: 0 passed, 1 the instrument is in fault", {}, [&in](const ParsedCommand& c) {
    expect_parameters(c, 0);
    return std::string(in.snapshot().is_faulted() ? "1" : "0");
  });

  // STATus: the SCPI OPERation and QUEStionable registers (bits in status.h).
  for (const bool is_operation : {true, false}) {
    const std::string root = is_operation ? "STATus:OPERation" : "STATus:QUEStionable";
    t.add(root + "[:EVENt]", "event register (read clears)", {}, [this, is_operation](const ParsedCommand& c) {
      expect_parameters(c, 0);
      return std::to_string(is_operation ? status_.read_and_clear_operation_event()
                                         : status_.read_and_clear_questionable_event());
    });
    t.add(root + ":CONDition", "condition register", {}, [this, is_operation](const ParsedCommand& c) {
      expect_parameters(c, 0);
      return std::to_string(is_operation ? status_.operation().condition : status_.questionable().condition);
    });
    t.add(root + ":ENABle", "enable register (summary bit in *STB?)", [this, is_operation](const ParsedCommand& c) {
      const std::uint16_t mask = register_arg(c, 32767);
      is_operation ? status_.set_operation_enable(mask) : status_.set_questionable_enable(mask);
      return std::string();
    }, [this, is_operation](const ParsedCommand& c) {
      expect_parameters(c, 0);
      return std::to_string(is_operation ? status_.operation().enable : status_.questionable().enable);
    });
  }
  t.add("STATus:PRESet", "OPERation and QUEStionable enable registers to 0", [this](const ParsedCommand& c) {
    expect_parameters(c, 0);
    status_.preset();
    return std::string();
  }, {});

  // LOAD: the normal load. LOAD:STRess starts loading with the rate, tolerance and settle time set.
  t.add("LOAD:MODE", "STRess (force servo) or POSition (strain control: hold the piston where it is)",
        [&in](const ParsedCommand& c) {
          expect_parameters(c, 1);
          if (choice_parameter(c.parameters[0], {"STRess", "POSition"}) == 1) {
            SetLoad hold;
            hold.mode = LoadMode::strain;
            in.start_load(hold);
          }
          return std::string();
        }, [&in](const ParsedCommand& c) {
          expect_parameters(c, 0);
          return std::string(in.snapshot().mode == LoadMode::strain ? "POS" : "STR");
        });
  t.add("LOAD:STRess[:SETPoint]", "normal stress setpoint [Pa]; starts loading", [this, &in](const ParsedCommand& c) {
    SetLoad load = load_;
    load.target = number_arg(c, Dimension::stress, "Pa");
    in.start_load(load);
    return std::string();
  }, [&in](const ParsedCommand& c) {
    expect_parameters(c, 0);
    return number(in.snapshot().stress_setpoint);
  });
  t.add("LOAD:RATE", "ramp rate of the setpoint [Pa/s]", [this](const ParsedCommand& c) {
    load_.rate = positive(number_arg(c, Dimension::stress_rate, "Pa/s"), c);
    return std::string();
  }, [this](const ParsedCommand& c) {
    expect_parameters(c, 0);
    return number(load_.rate);
  });
  t.add("LOAD:TOLerance", "settled when |sigma - setpoint| is below this [Pa]; 0: 2 % of the setpoint",
        [this](const ParsedCommand& c) {
          const double value = number_arg(c, Dimension::stress, "Pa");
          if (!(value >= 0) || !std::isfinite(value)) throw ScpiException(kDataOutOfRange, "tolerance must be >= 0");
          load_.tolerance = value;
          return std::string();
        }, [this](const ParsedCommand& c) {
          expect_parameters(c, 0);
          return number(load_.tolerance);
        });
  t.add("LOAD:SETTle[:TIME]", "... for this long [s]", [this](const ParsedCommand& c) {
    const double value = number_arg(c, Dimension::time, "s");
    if (!(value >= 0) || !std::isfinite(value)) throw ScpiException(kDataOutOfRange, "settle time must be >= 0");
    load_.settle_time = value;
    return std::string();
  }, [this](const ParsedCommand& c) {
    expect_parameters(c, 0);
    return number(load_.settle_time);
  });

  // SHEar: rotation of the upper piston and capillary.
  t.add("SHEar:VELocity", "angular velocity of the next move [deg/s]", [this](const ParsedCommand& c) {
    velocity_ = positive(number_arg(c, Dimension::angular_velocity, "deg/s"), c);
    return std::string();
  }, [this](const ParsedCommand& c) {
    expect_parameters(c, 0);
    return number(velocity_ / kDeg);
  });
  t.add("SHEar:ANGLe[:TARGet]", "move the upper piston to this angle [deg]; the query: the commanded angle",
        [this, &in](const ParsedCommand& c) {
          in.start_shear_to(number_arg(c, Dimension::angle, "deg"), velocity_);
          return std::string();
        }, [&in](const ParsedCommand& c) {
          expect_parameters(c, 0);
          return number(in.snapshot().commanded_angle / kDeg);
        });
  t.add("SHEar:STEP", "move the upper piston by this angle [deg]", [this, &in](const ParsedCommand& c) {
    in.start_shear_by(number_arg(c, Dimension::angle, "deg"), velocity_);
    return std::string();
  }, {});
  t.add("SHEar:STOP", "end a move at the angle reached", [&in](const ParsedCommand& c) {
    expect_parameters(c, 0);
    in.stop();
    return std::string();
  }, {});
  t.add("HOLD", "rest at the held load for this long [s] (contacts age)", [&in](const ParsedCommand& c) {
    in.start_hold(number_arg(c, Dimension::time, "s"));
    return std::string();
  }, {});

  // SCAN: the tomogram between steps, with its settings.
  t.add("SCAN:PROJections", "projections over the arc", [this](const ParsedCommand& c) {
    expect_parameters(c, 1);
    const long long n = integer_parameter(c.parameters[0]);
    if (n < 1 || n > 100000) throw ScpiException(kDataOutOfRange, "projections: 1 to 100000");
    scan_.projections = n;
    return std::string();
  }, [this](const ParsedCommand& c) {
    expect_parameters(c, 0);
    return std::to_string(scan_.projections);
  });
  t.add("SCAN:EXPosure", "exposure per projection [s]", [this](const ParsedCommand& c) {
    scan_.exposure = positive(number_arg(c, Dimension::time, "s"), c);
    return std::string();
  }, [this](const ParsedCommand& c) {
    expect_parameters(c, 0);
    return number(scan_.exposure);
  });
  t.add("SCAN:ARC", "angular range of the scan [deg]", [this](const ParsedCommand& c) {
    scan_.arc = positive(number_arg(c, Dimension::angle, "deg"), c);
    return std::string();
  }, [this](const ParsedCommand& c) {
    expect_parameters(c, 0);
    return number(scan_.arc / kDeg);
  });
  t.add("SCAN:VOXel", "voxel size [m]", [this](const ParsedCommand& c) {
    scan_.voxel_size = positive(number_arg(c, Dimension::length, "m"), c);
    return std::string();
  }, [this](const ParsedCommand& c) {
    expect_parameters(c, 0);
    return number(scan_.voxel_size);
  });
  t.add("SCAN:PHOTons", "flat-field photons per pixel and projection", [this](const ParsedCommand& c) {
    scan_.photons = positive(number_arg(c, Dimension::dimensionless, ""), c);
    return std::string();
  }, [this](const ParsedCommand& c) {
    expect_parameters(c, 0);
    return number(scan_.photons);
  });
  t.add("SCAN:STARt", "record a tomogram at the held load", [this, &in](const ParsedCommand& c) {
    expect_parameters(c, 0);
    in.start_scan(scan_);
    return std::string();
  }, {});
  t.add("SCAN:ABORt", "end the running scan: no tomogram, HOLDING at the load", [&in](const ParsedCommand& c) {
    expect_parameters(c, 0);
    in.abort_scan();
    return std::string();
  }, {});
  t.add("SCAN:STATe", "ACQuiring while a scan runs, ABORted after an aborted one, else IDLE", {},
        [&in](const ParsedCommand& c) {
    expect_parameters(c, 0);
    const Snapshot s = in.snapshot();
    return std::string(s.is_busy && s.action == "scan" ? "ACQ" : s.is_last_scan_aborted ? "ABOR" : "IDLE");
  });
  t.add("SCAN:RESult", "where the last tomogram is: \"file\" (\"\" before the first)", {}, [&in](const ParsedCommand& c) {
    expect_parameters(c, 0);
    const Snapshot s = in.snapshot();
    if (s.last_scan_step < 0) return quoted_string("");
    char name[64];
    std::snprintf(name, sizeof name, "steps/step_%04lld.h5", static_cast<long long>(s.last_scan_step));
    return quoted_string((std::filesystem::path(in.session_directory()) / name).string());
  });

  // MEASure: the sensors' latest readings (noise, resolution, bias and effects as logged).
  t.add("MEASure:FORCe", "normal force [N]", {}, [this](const ParsedCommand& c) {
    expect_parameters(c, 0);
    return reading(SensorId::normal_force);
  });
  t.add("MEASure:STRess", "normal stress F / (pi R^2) [Pa]", {}, [this](const ParsedCommand& c) {
    expect_parameters(c, 0);
    reading(SensorId::normal_force);
    return number(normal_stress(instrument_.snapshot().readings[0], cell_radius_));
  });
  t.add("MEASure:TORQue", "torque [N m]", {}, [this](const ParsedCommand& c) {
    expect_parameters(c, 0);
    return reading(SensorId::torque);
  });
  t.add("MEASure:SHEar:STRess", "shear stress 3 T / (2 pi R^3) [Pa]", {}, [this](const ParsedCommand& c) {
    expect_parameters(c, 0);
    reading(SensorId::torque);
    return number(shear_stress(instrument_.snapshot().readings[1], cell_radius_));
  });
  t.add("MEASure:POSition", "axial position: the gap between the pistons [m]", {}, [this](const ParsedCommand& c) {
    expect_parameters(c, 0);
    return reading(SensorId::axial_position);
  });
  t.add("MEASure:ANGLe[:UPPer]", "upper piston angle [deg]", {}, [this](const ParsedCommand& c) {
    expect_parameters(c, 0);
    reading(SensorId::upper_angle);
    return number(instrument_.snapshot().readings[3] / kDeg);
  });
  t.add("MEASure:ANGLe:LOWer", "lower piston angle [deg]", {}, [this](const ParsedCommand& c) {
    expect_parameters(c, 0);
    reading(SensorId::lower_angle);
    return number(instrument_.snapshot().readings[4] / kDeg);
  });

  t.add("INSTrument:STATe", "IDLE, LOADING, HOLDING, SHEARING, SCANNING or FAULT", {}, [&in](const ParsedCommand& c) {
    expect_parameters(c, 0);
    return in.snapshot().state_name();
  });
  t.add("INSTrument:FAULt", "why the instrument is in fault (\"\" when it is not)", {}, [&in](const ParsedCommand& c) {
    expect_parameters(c, 0);
    return quoted_string(in.snapshot().fault);
  });
  t.add("INSTrument:TIME", "instrument time since power-on [s]", {}, [&in](const ParsedCommand& c) {
    expect_parameters(c, 0);
    return number(in.snapshot().instrument_time);
  });
  t.add("SESSion:LOG", "the session file holding the sensor logs (NXlog per step)", {}, [&in](const ParsedCommand& c) {
    expect_parameters(c, 0);
    return quoted_string((std::filesystem::path(in.session_directory()) / "session.h5").string());
  });
  t.add("SESSion:STEPs", "steps recorded so far", {}, [&in](const ParsedCommand& c) {
    expect_parameters(c, 0);
    return std::to_string(in.snapshot().steps);
  });
  t.add("SESSion:CHECkpoint", "save a checkpoint (a later run can resume from it)", [&in](const ParsedCommand& c) {
    expect_parameters(c, 0);
    in.start_checkpoint();
    return std::string();
  }, {});
}

void InstrumentChannel::defaults() {
  load_ = SetLoad{};
  velocity_ = 0.1 * kDeg;
  scan_ = scan_defaults_;
}

std::string InstrumentChannel::execute(std::string_view line, const KeepWaiting& keep_waiting) {
  keep_waiting_ = keep_waiting;
  return table_.execute(line, status_);
}

void InstrumentChannel::wait_until_idle() {
  while (!instrument_.wait_idle(0.1))
    if (keep_waiting_ && !keep_waiting_()) throw ScpiException(kQueryInterrupted, "the wait was given up");
}

std::string InstrumentChannel::reading(SensorId sensor) const {
  const Snapshot s = instrument_.snapshot();
  const int i = static_cast<int>(sensor);
  if (s.dropped[i]) throw ScpiException(kDataStale, std::string(sensor_name(sensor)) + " delivers no data");
  return number(s.readings[i]);
}

ControlChannel::ControlChannel(Instrument& instrument) : instrument_(instrument) {
  CommandTable& t = table_;
  add_common(t, status_);
  Instrument& in = instrument_;
  // Sensor bias and drift, lower-piston drag: protocol effects, recorded as steps (replayable).
  struct EffectValue {
    const char* pattern;
    const char* help;
    const char* effect;
    std::size_t parameter;
    Dimension dimension;
    const char* unit;
  };
  static constexpr EffectValue kEffects[] = {
      {"FAULt:BIAS:FORCe", "bias of the force sensor [N]", "force_sensor_drift", 0, Dimension::force, "N"},
      {"FAULt:BIAS:TORQue", "bias of the torque sensor [N m]", "torque_sensor_drift", 0, Dimension::torque, "N m"},
      {"FAULt:DRIFt:FORCe", "drift of the force sensor per hour [N]", "force_sensor_drift", 1, Dimension::force, "N"},
      {"FAULt:DRIFt:TORQue", "drift of the torque sensor per hour [N m]", "torque_sensor_drift", 1, Dimension::torque,
       "N m"},
      {"FAULt:DRAG", "fraction of each step the lower piston follows", "lower_piston_drag", 0,
       Dimension::dimensionless, ""},
  };
  for (const EffectValue& e : kEffects) {
    t.add(e.pattern, e.help, [this, e](const ParsedCommand& c) {
      set_effect_value(e.effect, e.parameter, number_arg(c, e.dimension, e.unit));
      return std::string();
    }, [&in, e](const ParsedCommand& c) {
      expect_parameters(c, 0);
      return number(in.effect(e.effect).values[e.parameter]);
    });
  }
  t.add("FAULt:STALl", "drive stall ON|OFF: a move stops and the instrument faults (+105)",
        [&in](const ParsedCommand& c) {
          expect_parameters(c, 1);
          in.set_drive_stall(boolean_parameter(c.parameters[0]));
          return std::string();
        }, [&in](const ParsedCommand& c) {
          expect_parameters(c, 0);
          return std::string(in.drive_stall() ? "1" : "0");
        });
  static const std::vector<std::string_view> kSensors = {"FORCe", "TORQue", "POSition", "UPPer", "LOWer"};
  t.add("FAULt:DROPout", "sensor (FORCe|TORQue|POSition|UPPer|LOWer),ON|OFF: its queries answer -230",
        [&in](const ParsedCommand& c) {
          expect_parameters(c, 2);
          const auto sensor = static_cast<SensorId>(choice_parameter(c.parameters[0], kSensors));
          in.set_dropout(sensor, boolean_parameter(c.parameters[1]));
          return std::string();
        }, [&in](const ParsedCommand& c) {
          expect_parameters(c, 1);
          return std::string(in.snapshot().dropped[choice_parameter(c.parameters[0], kSensors)] ? "1" : "0");
        });
  t.add("FAULt:CLEar", "every injected fault off (effects as steps)", [&in](const ParsedCommand& c) {
    expect_parameters(c, 0);
    in.set_drive_stall(false);
    for (int i = 0; i < kSensorCount; ++i) in.set_dropout(static_cast<SensorId>(i), false);
    for (const char* name : {"force_sensor_drift", "torque_sensor_drift", "lower_piston_drag"}) {
      EffectSetting setting = in.effect(name);
      if (setting.is_off()) continue;
      for (std::size_t k = 0; k < setting.values.size(); ++k)
        setting.values[k] = find_effect_type(name)->parameters[k].off;
      in.start_effect(setting);
      in.wait_idle(60);
    }
    return std::string();
  }, {});

  t.add("SIMulation:SPEed", "instrument seconds per wall second; 0: as fast as the DEM goes",
        [&in](const ParsedCommand& c) {
          const double speed = number_arg(c, Dimension::dimensionless, "");
          if (!(speed >= 0) || !std::isfinite(speed)) throw ScpiException(kDataOutOfRange, "speed must be >= 0");
          in.set_speed(speed);
          return std::string();
        }, [&in](const ParsedCommand& c) {
          expect_parameters(c, 0);
          return number(in.speed());
        });
  t.add("SIMulation:TIME", "instrument time,simulated (DEM) time [s]", {}, [&in](const ParsedCommand& c) {
    expect_parameters(c, 0);
    const Snapshot s = in.snapshot();
    return number(s.instrument_time) + "," + number(s.simulated_time);
  });

  // TRUTh: the cell itself, as no sensor sees it.
  static constexpr const char* kTruth[] = {"TRUTh:FORCe", "TRUTh:TORQue", "TRUTh:POSition", "TRUTh:ANGLe[:UPPer]",
                                           "TRUTh:ANGLe:LOWer"};
  for (int i = 0; i < kSensorCount; ++i) {
    t.add(kTruth[i], "true value [SI: N, N m, m, rad, rad]", {}, [&in, i](const ParsedCommand& c) {
      expect_parameters(c, 0);
      return number(in.truth().value[i]);
    });
  }
  t.add("TRUTh:PARTicles", "number of particles in the cell", {}, [&in](const ParsedCommand& c) {
    expect_parameters(c, 0);
    return std::to_string(in.truth().particles);
  });
  t.add("SESSion:REPLay", "write the replay protocol into the session directory; its path", {},
        [this](const ParsedCommand& c) {
          expect_parameters(c, 0);
          return quoted_string(write_replay());
        });
}

void ControlChannel::set_effect_value(const std::string& effect, std::size_t parameter, double value) {
  EffectSetting setting = instrument_.effect(effect);
  setting.values[parameter] = value;
  instrument_.start_effect(setting);
  instrument_.wait_idle(60);  // an effect step is instantaneous: done before the next command
}

std::string ControlChannel::execute(std::string_view line) { return table_.execute(line, status_); }

std::string ControlChannel::write_replay() const {
  const std::string path = (std::filesystem::path(instrument_.session_directory()) / "replay.yaml").string();
  std::ofstream out(path);
  out << instrument_.replay_protocol();
  if (!out.flush()) throw ScpiException(kExecutionError, "cannot write " + path);
  return path;
}

}  // namespace vmst::instrument::serve
