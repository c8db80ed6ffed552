// The command tables of `vmst serve`, each in one place: the instrument channel (what a real
// micro shear tester would offer: IEEE 488.2 common commands, SYSTem, STATus, LOAD, SHEar,
// HOLD, SCAN, MEASure, INSTrument, SESSion) and the control channel (what it would not: FAULt
// injection, SIMulation clock, TRUTh). The instrument channel never answers with ground truth.
//
// Numbers may carry a unit (`0.5 kPa`, `10 deg/s`, `2 min`); without one they are in Pa, Pa/s,
// s, m, N, N m, and angles in deg and deg/s, and queries answer in the same units.
#pragma once

#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "vmst/instrument/serve/instrument.h"
#include "vmst/instrument/serve/scpi.h"
#include "vmst/instrument/serve/status.h"

namespace vmst::instrument::serve {

// A handler returns the reply of a query ("" for a command) or throws ScpiException.
using Handler = std::function<std::string(const ParsedCommand&)>;

struct CommandEntry {
  HeaderPattern pattern;
  std::string_view help;
  Handler set;    // the command form; empty: none
  Handler query;  // the query form (with '?'); empty: none
};

class CommandTable {
 public:
  void add(std::string_view pattern, std::string_view help, Handler set, Handler query);
  // The entry a command names, or nullptr.
  const CommandEntry* find(const ParsedCommand& command) const;
  std::span<const CommandEntry> entries() const { return entries_; }
  // Executes one message: every command in order, each error queued in `status`; returns the
  // replies of its queries joined by ';' ("" when there was none).
  std::string execute(std::string_view line, StatusModel& status) const;

 private:
  std::vector<CommandEntry> entries_;
};

// What a blocking command (*OPC?, *WAI) asks while it waits: false to give up (the client left,
// the server stops); the query is then left without a reply.
using KeepWaiting = std::function<bool()>;

// The instrument channel: its table, the settings the next action will use (load rate,
// tolerance, settle time, velocity, scan settings) and the instrument's status model.
class InstrumentChannel {
 public:
  InstrumentChannel(Instrument& instrument, StatusModel& status, const InstrumentSetup& setup);
  std::string execute(std::string_view line, const KeepWaiting& keep_waiting = {});
  const CommandTable& table() const { return table_; }
  StatusModel& status() { return status_; }

 private:
  void defaults();  // the settings after power-on and *RST
  void wait_until_idle();
  std::string reading(SensorId sensor) const;

  Instrument& instrument_;
  StatusModel& status_;
  ScanSettings scan_defaults_;
  double cell_radius_;
  SetLoad load_;
  double velocity_ = 0;  // [rad/s]
  ScanSettings scan_;
  KeepWaiting keep_waiting_;
  CommandTable table_;
};

// The control channel: its own status model and error queue.
class ControlChannel {
 public:
  explicit ControlChannel(Instrument& instrument);
  std::string execute(std::string_view line);
  const CommandTable& table() const { return table_; }
  StatusModel& status() { return status_; }
  // Writes the replay protocol into the session directory; returns its path.
  std::string write_replay() const;

 private:
  void set_effect_value(const std::string& effect, std::size_t parameter, double value);
  Instrument& instrument_;
  StatusModel status_;
  CommandTable table_;
};

}  // namespace vmst::instrument::serve
