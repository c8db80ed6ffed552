// `vmst serve PROTOCOL [--preset P] [--port N] [--control-port N] [-o SESSION]`: the virtual
// instrument behind an SCPI command server (instrument/include/vmst/instrument/serve/). The
// protocol gives the sample, seed, limits, scan defaults and effects; its steps only size the
// run as `vmst run` would (the contact stiffness from the highest load, the time compression
// from the fastest rotation at the lowest load), so a session that stays within them replays
// exactly. SIGINT or SIGTERM stops it: a move stops, the step is recorded, the replay protocol
// is written to SESSION/replay.yaml.
#include <signal.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "protocol_input.h"
#include "subcommands.h"
#include "vmst/instrument/join/prepared_run.h"
#include "vmst/instrument/serve/server.h"

namespace vmst::cli {

using namespace vmst::instrument;

int run_serve(std::span<const std::string> args) {
  Options options("serve", "Serves the virtual instrument over TCP (SCPI) and records the session.", args);
  const auto output = options.value("output", "session directory (-o); default: out/<protocol name>-served");
  const std::string preset_name = options.value_or("preset", "quick", "quick, standard, or tiny (tests)");
  const std::string address = options.value_or("address", "127.0.0.1", "address to listen on (loopback by default)");
  const long port = options.integer_or("port", 5025, "instrument port (0: any free port)");
  const long control_port = options.integer_or("control-port", -1, "control channel port (off unless given; 0: any)");
  const long threads = options.integer_or("threads", 0, "DEM threads (0: automatic)");
  const auto files = options.positionals("PROTOCOL", 1, 1);
  if (!options.finish()) return 0;
  if (port < 0 || port > 65535 || control_port < -1 || control_port > 65535)
    throw UsageError("serve: ports are 0 to 65535");
  const Preset& preset = choose_preset(preset_name, false);
  auto protocol = read_protocol(files[0]);
  if (!protocol) return kExitUsage;
  const std::string session_dir = output ? *output : "out/" + protocol->name + "-served";
  if (std::filesystem::exists(session_dir) && !std::filesystem::is_empty(session_dir))
    throw UsageError("serve: '" + session_dir + "' exists and is not empty");

  // SIGINT and SIGTERM are read from a descriptor by the server loop: blocked in every thread
  // (before any is started, the DEM's included), so none is interrupted mid-step.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  const int signal_fd = signalfd(-1, &signals, SFD_NONBLOCK | SFD_CLOEXEC);
  if (signal_fd < 0) throw std::runtime_error("serve: signalfd failed");

  // The run as `vmst run` prepares it for this protocol and preset; the session's expanded
  // protocol is that of the replay protocol, kept up to date by the instrument.
  join::PrepareOptions prepare;
  prepare.threads = static_cast<int>(threads);
  join::PreparedRun prepared = join::prepare_run(*protocol, preset, prepare);
  join::DemCell& cell = *prepared.cell;
  serve::InstrumentSetup setup;
  setup.config = prepared.config;
  setup.levers = preset.levers;
  setup.session_directory = session_dir;
  setup.protocol = *protocol;
  SessionWriter session = SessionWriter::create(session_dir, prepared.metadata);

  serve::StatusModel status;
  serve::Instrument instrument(setup, cell, *prepared.scanner, session, status);
  serve::InstrumentChannel channel(instrument, status, setup);
  std::optional<serve::ControlChannel> control;
  if (control_port >= 0) control.emplace(instrument);
  serve::ServerOptions server_options;
  server_options.address = address;
  server_options.port = static_cast<int>(port);
  server_options.control_port = static_cast<int>(control_port);
  serve::Server server(channel, control ? &*control : nullptr, server_options);
  std::printf("vmst serve: %zu beads, session %s\n", cell.figures().particles, session_dir.c_str());
  std::printf("vmst serve: listening on %s:%d", address.c_str(), server.port());
  if (control) std::printf(" (control %s:%d)", address.c_str(), server.control_port());
  std::printf("\n");
  std::fflush(stdout);

  int signal_number = 0;
  server.run([&] {
    signalfd_siginfo info;
    if (read(signal_fd, &info, sizeof info) == static_cast<ssize_t>(sizeof info))
      signal_number = static_cast<int>(info.ssi_signo);
    return signal_number != 0;
  });
  close(signal_fd);
  instrument.shutdown();
  const std::string replay = (std::filesystem::path(session_dir) / "replay.yaml").string();
  std::ofstream(replay) << instrument.replay_protocol();
  std::printf("vmst serve: stopped (%s); %lld steps recorded; replay protocol %s\n", strsignal(signal_number),
              static_cast<long long>(instrument.snapshot().steps), replay.c_str());
  return 0;
}

}  // namespace vmst::cli
