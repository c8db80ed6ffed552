// The IEEE 488.2 / SCPI-99 status model of the served instrument: the error queue, the
// standard event status register (ESR/ESE), the status byte (STB/SRE) and the SCPI
// OPERation and QUEStionable registers (condition, event, enable). Thread-safe: the command
// thread and the instrument's worker both update it.
//
//   STB bit 2 error queue not empty, 3 QUEStionable summary, 4 MAV (a reply is queued: set
//       while the rest of a message runs after a query answered, so `MEAS:FORC?;*STB?` has it;
//       replies are sent when the message ends), 5 ESB (ESR & ESE), 6 MSS/RQS (the service
//       request: any bit of the status byte that *SRE enables), 7 OPERation summary
//   ESR bit 0 OPC, 2 query error, 3 device-dependent error, 4 execution error,
//       5 command error, 7 power on
//   OPERation bit 1 SETTling (the load servo ramps or settles), 3 SWEeping (the upper
//       piston turns), 4 MEASuring (a scan runs)
//   QUEStionable bit 9 FAULt (the instrument is in fault), 10 DROPout (a sensor delivers no
//       data), 11 ABORted (the last scan was aborted: it has no tomogram; cleared when a scan
//       completes)
#pragma once

#include <cstdint>
#include <deque>
#include <mutex>

#include "vmst/instrument/serve/scpi.h"

namespace vmst::instrument::serve {

namespace esr {
inline constexpr std::uint8_t kOperationComplete = 1 << 0;
inline constexpr std::uint8_t kQueryError = 1 << 2;
inline constexpr std::uint8_t kDeviceError = 1 << 3;
inline constexpr std::uint8_t kExecutionError = 1 << 4;
inline constexpr std::uint8_t kCommandError = 1 << 5;
inline constexpr std::uint8_t kPowerOn = 1 << 7;
}  // namespace esr

namespace stb {
inline constexpr std::uint8_t kErrorQueue = 1 << 2;
inline constexpr std::uint8_t kQuestionable = 1 << 3;
inline constexpr std::uint8_t kMessageAvailable = 1 << 4;
inline constexpr std::uint8_t kEventSummary = 1 << 5;
inline constexpr std::uint8_t kMasterSummary = 1 << 6;
inline constexpr std::uint8_t kOperation = 1 << 7;
}  // namespace stb

namespace operation {
inline constexpr std::uint16_t kSettling = 1 << 1;
inline constexpr std::uint16_t kSweeping = 1 << 3;
inline constexpr std::uint16_t kMeasuring = 1 << 4;
}  // namespace operation

namespace questionable {
inline constexpr std::uint16_t kFault = 1 << 9;
inline constexpr std::uint16_t kDropout = 1 << 10;
inline constexpr std::uint16_t kAborted = 1 << 11;
}  // namespace questionable

// SCPI-99 vol. 2, 21.8: at least 2; the reference proposal asks for 30.
inline constexpr std::size_t kErrorQueueDepth = 30;

// A condition register with its event register (latched on 0 -> 1 transitions) and enable.
struct StatusRegister {
  std::uint16_t condition = 0, event = 0, enable = 0;
  void set_condition(std::uint16_t bits) {
    event |= static_cast<std::uint16_t>(bits & ~condition);
    condition = bits;
  }
};

class StatusModel {
 public:
  StatusModel();  // power on: ESR has PON set

  // Queues an error and sets its ESR bit (-1xx CME, -2xx EXE, -3xx and positive DDE, -4xx QYE).
  // When the queue is full its newest entry is replaced by -350 "Queue overflow" and the new
  // error is dropped (SCPI-99 vol. 2, 21.8.2).
  void push_error(const ScpiError& error);
  ScpiError pop_error();  // the oldest; 0,"No error" when empty
  std::size_t error_count() const;

  std::uint8_t read_and_clear_esr();  // *ESR?
  std::uint8_t esr() const;
  void set_ese(std::uint8_t mask);
  std::uint8_t ese() const;
  void set_sre(std::uint8_t mask);
  std::uint8_t sre() const;
  std::uint8_t status_byte() const;  // *STB? (does not clear anything)
  void set_message_available(bool is_queued);  // MAV: output is queued for the client

  // *OPC: set ESR bit 0 when the instrument is next done (now, if it is).
  void request_opc(bool is_done_now);
  void operations_complete();  // called by the instrument when its last action ends

  void set_operation(std::uint16_t condition);
  void set_questionable(std::uint16_t condition);
  StatusRegister operation() const;
  StatusRegister questionable() const;
  std::uint16_t read_and_clear_operation_event();
  std::uint16_t read_and_clear_questionable_event();
  void set_operation_enable(std::uint16_t mask);
  void set_questionable_enable(std::uint16_t mask);

  void clear();   // *CLS: error queue, ESR, event registers, a pending *OPC
  void preset();  // STATus:PRESet: the enable registers of OPERation and QUEStionable to 0

 private:
  std::uint8_t status_byte_locked() const;

  mutable std::mutex mutex_;
  std::deque<ScpiError> errors_;
  std::uint8_t esr_ = 0, ese_ = 0, sre_ = 0;
  bool opc_pending_ = false;
  bool message_available_ = false;
  StatusRegister operation_, questionable_;
};

}  // namespace vmst::instrument::serve
