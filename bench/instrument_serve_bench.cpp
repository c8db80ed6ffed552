// Speed of vmst serve's layers on the spring model cell (no DEM): parsing a message, a query
// answered from the snapshot, the same query over TCP (loopback, one client), and one recorded
// action (protocol re-parse and expansion, execution, session step written and fsync'ed).
#include <arpa/inet.h>
#include <benchmark/benchmark.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <thread>

#include "../tests/instrument/serve_fixture.h"
#include "vmst/instrument/serve/server.h"

namespace {

using namespace vmst::instrument;
using namespace vmst::instrument::serve;

void BM_ParseCompoundMessage(benchmark::State& state) {
  for (auto _ : state) {
    ParsedMessage m = parse_message("LOAD:STR 0.5 kPa;RATE 10;:SHE:VEL?;*OPC?;STEP 0.5 deg");
    benchmark::DoNotOptimize(m.commands.data());
  }
}
BENCHMARK(BM_ParseCompoundMessage);

void BM_QueryFromSnapshot(benchmark::State& state) {
  testing::ServedModel m("bench_query");
  for (auto _ : state) benchmark::DoNotOptimize(m.send("MEAS:FORC?"));
}
BENCHMARK(BM_QueryFromSnapshot);

void BM_TcpQueryRoundTrip(benchmark::State& state) {
  testing::ServedModel m("bench_tcp");
  ServerOptions options;
  options.port = 0;
  Server server(*m.channel, nullptr, options);
  std::atomic<bool> stop{false};
  std::thread serving([&] { server.run([&] { return stop.load(); }); });
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(server.port()));
  inet_pton(AF_INET, "127.0.0.1", &addr.sin_addr);
  while (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) std::this_thread::yield();
  char reply[256];
  for (auto _ : state) {
    send(fd, "MEAS:FORC?\n", 11, 0);
    std::size_t got = 0;
    while (got == 0 || reply[got - 1] != '\n') {
      const ssize_t n = recv(fd, reply + got, sizeof reply - got, 0);
      if (n <= 0) break;
      got += static_cast<std::size_t>(n);
    }
  }
  close(fd);
  stop = true;
  serving.join();
}
BENCHMARK(BM_TcpQueryRoundTrip)->Unit(benchmark::kMicrosecond);

// One recorded action (a 1 s hold) after `range(0)` recorded ones: the whole protocol text is
// parsed and expanded again for each, so the cost grows with the session.
void BM_RecordedHold(benchmark::State& state) {
  testing::ServedModel m("bench_hold");
  m.send("LOAD:SETT 1;:LOAD:STR 500;*WAI");
  for (std::int64_t i = 0; i < state.range(0); ++i) m.send("HOLD 1;*WAI");
  for (auto _ : state) m.send("HOLD 1;*WAI");
}
BENCHMARK(BM_RecordedHold)->Arg(0)->Arg(200)->Iterations(50)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
