// The TCP transport of `vmst serve`: newline-terminated messages in, one reply line per message
// that holds a query. Bound to loopback unless told otherwise.
//
// One controlling client at a time on the instrument port: a second connection while one is
// open is refused (it receives one error line, -221, and is closed), so no two clients ever
// interleave commands. The control port (off unless given) takes one client at a time the same
// way. A message is executed only when its terminator has arrived: a client that disconnects
// mid-line leaves nothing half-applied; one that disconnects during *OPC? or *WAI ends the wait,
// and the running action completes as it would on the real instrument. A line longer than
// kMaxMessageLength is discarded up to its terminator and answered with -363.
#pragma once

#include <atomic>
#include <functional>
#include <string>

#include "vmst/instrument/serve/commands.h"

namespace vmst::instrument::serve {

struct ServerOptions {
  std::string address = "127.0.0.1";
  int port = 5025;        // 0: any free port (port() tells which)
  int control_port = -1;  // -1: no control channel; 0: any free port
};

class Server {
 public:
  // Binds and listens; throws std::runtime_error naming the address when it cannot.
  Server(InstrumentChannel& instrument, ControlChannel* control, const ServerOptions& options);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  int port() const { return port_; }
  int control_port() const { return control_port_; }
  // Serves until `should_stop` returns true (asked every 100 ms), then closes every connection.
  void run(const std::function<bool()>& should_stop);

 private:
  InstrumentChannel& instrument_;
  ControlChannel* control_;
  int listen_fd_ = -1, control_fd_ = -1;
  int port_ = 0, control_port_ = 0;
  std::atomic<bool> stopping_{false};
};

}  // namespace vmst::instrument::serve
