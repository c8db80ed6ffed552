#include "vmst/instrument/serve/server.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <thread>
#include <vector>

namespace vmst::instrument::serve {
namespace {

int listen_on(const std::string& address, int port, int& bound_port) {
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  if (inet_pton(AF_INET, address.c_str(), &addr.sin_addr) != 1)
    throw std::runtime_error("serve: '" + address + "' is not an IPv4 address");
  const int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) throw std::runtime_error(std::string("serve: socket: ") + std::strerror(errno));
  const int one = 1;
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 || listen(fd, 4) != 0) {
    const std::string why = std::strerror(errno);
    close(fd);
    throw std::runtime_error("serve: cannot listen on " + address + ":" + std::to_string(port) + ": " + why);
  }
  socklen_t size = sizeof addr;
  getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &size);
  bound_port = ntohs(addr.sin_port);
  return fd;
}

void send_all(int fd, const std::string& text) {
  std::size_t sent = 0;
  while (sent < text.size()) {
    const ssize_t n = send(fd, text.data() + sent, text.size() - sent, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;  // the client is gone; nothing to tell it
    sent += static_cast<std::size_t>(n);
  }
}

bool is_connected(int fd) {
  pollfd p{fd, POLLRDHUP, 0};
  return poll(&p, 1, 0) == 0 || !(p.revents & (POLLRDHUP | POLLHUP | POLLERR));
}

// One client: lines in, replies out, until it leaves or the server stops.
using Execute = std::function<std::string(std::string_view line, const KeepWaiting& keep_waiting)>;

void serve_client(int fd, const Execute& execute, StatusModel& status, const std::atomic<bool>& stopping) {
  std::string line;
  bool is_discarding = false;  // the rest of an over-long line
  char chunk[4096];
  const KeepWaiting keep_waiting = [&] { return !stopping && is_connected(fd); };
  while (!stopping) {
    pollfd p{fd, POLLIN, 0};
    const int ready = poll(&p, 1, 100);
    if (ready < 0 && errno != EINTR) break;
    if (ready <= 0) continue;
    const ssize_t n = recv(fd, chunk, sizeof chunk, 0);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // disconnected: a partial line is dropped unexecuted
    for (ssize_t i = 0; i < n; ++i) {
      const char c = chunk[i];
      if (c == '\n') {
        if (!is_discarding) {
          const std::string reply = execute(line, keep_waiting);
          if (!reply.empty()) send_all(fd, reply + "\n");
        }
        line.clear();
        is_discarding = false;
      } else if (!is_discarding) {
        if (line.size() >= kMaxMessageLength + 1) {  // +1: a '\r' before the '\n'
          status.push_error({error_code::kInputBufferOverrun,
                             "message longer than " + std::to_string(kMaxMessageLength) + " bytes"});
          line.clear();
          is_discarding = true;
        } else {
          line.push_back(c);
        }
      }
    }
  }
  close(fd);
}

}  // namespace

Server::Server(InstrumentChannel& instrument, ControlChannel* control, const ServerOptions& options)
    : instrument_(instrument), control_(control) {
  listen_fd_ = listen_on(options.address, options.port, port_);
  if (control_ && options.control_port >= 0) {
    try {
      control_fd_ = listen_on(options.address, options.control_port, control_port_);
    } catch (...) {
      close(listen_fd_);
      throw;
    }
  }
}

Server::~Server() {
  if (listen_fd_ >= 0) close(listen_fd_);
  if (control_fd_ >= 0) close(control_fd_);
}

void Server::run(const std::function<bool()>& should_stop) {
  struct Slot {
    std::thread thread;
    std::shared_ptr<std::atomic<bool>> is_done = std::make_shared<std::atomic<bool>>(true);
  };
  Slot slots[2];  // the instrument client, the control client
  const Execute execute_instrument = [this](std::string_view line, const KeepWaiting& keep) {
    return instrument_.execute(line, keep);
  };
  const Execute execute_control = [this](std::string_view line, const KeepWaiting&) {
    return control_->execute(line);
  };
  while (!should_stop()) {
    pollfd fds[2] = {{listen_fd_, POLLIN, 0}, {control_fd_, POLLIN, 0}};
    const int ready = poll(fds, control_fd_ >= 0 ? 2 : 1, 100);
    if (ready <= 0) continue;
    for (int k = 0; k < 2; ++k) {
      if (fds[k].fd < 0 || !(fds[k].revents & POLLIN)) continue;
      const int client = accept4(fds[k].fd, nullptr, nullptr, SOCK_CLOEXEC);
      if (client < 0) continue;
      Slot& slot = slots[k];
      if (!*slot.is_done) {
        send_all(client, std::to_string(error_code::kSettingsConflict) + "," +
                             quoted_string("Settings conflict;another client controls the instrument") + "\n");
        close(client);
        continue;
      }
      if (slot.thread.joinable()) slot.thread.join();
      *slot.is_done = false;
      StatusModel& status = k == 0 ? instrument_.status() : control_->status();
      const Execute& execute = k == 0 ? execute_instrument : execute_control;
      slot.thread = std::thread([client, &execute, &status, this, done = slot.is_done] {
        serve_client(client, execute, status, stopping_);
        *done = true;
      });
    }
  }
  stopping_ = true;
  for (Slot& slot : slots)
    if (slot.thread.joinable()) slot.thread.join();
}

}  // namespace vmst::instrument::serve
