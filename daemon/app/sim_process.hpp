// `hoverlinkd loopback`: the simulator (`hoverlink-sim loopback`) as a child process.
//
// The child gets its own process group (a Ctrl-C at the terminal reaches the daemon only, which
// lands the simulated vehicle before it stops the simulator), /dev/null as stdin, the daemon's
// stderr, and a pipe as stdout. Its first line of interest is the ready line,
//   ready pty=/tmp/hoverlink-sim/pty natnet=127.0.0.1:1510
// which the daemon waits for (with a timeout) before it starts; later lines are logged. The
// child is told to stop (SIGTERM, then SIGKILL after a grace period) when the daemon exits, and
// dies with the daemon (PR_SET_PDEATHSIG) if the daemon is killed.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/posix/stream_descriptor.hpp>
#include <boost/asio/streambuf.hpp>

namespace hoverlink::app {

struct SimReady {
  std::string line;
  std::string pty;          // the serial device the daemon opens
  std::string natnet_host;  // Motive emulator's command address
  std::uint16_t natnet_port = 0;
};

// Parses a ready line; nullopt when it is not one (or lacks pty= or natnet=HOST:PORT).
std::optional<SimReady> parse_ready_line(const std::string& line);

// The simulator program: $HOVERLINK_SIM, else hoverlink-sim next to this executable or in the
// build tree's daemon/sim, else "hoverlink-sim" (found on PATH).
std::string find_sim_program();

class SimProcess {
 public:
  SimProcess(boost::asio::io_context& io, std::string program, std::vector<std::string> args);
  ~SimProcess();
  SimProcess(const SimProcess&) = delete;
  SimProcess& operator=(const SimProcess&) = delete;

  // Starts the child and blocks until its ready line, at most `timeout`. Throws
  // std::runtime_error when it cannot start, exits, or says nothing ready in time.
  SimReady start(std::chrono::milliseconds timeout);
  // From now on the child's output lines go to the log, and `on_exit` hears of its exit.
  void forward_output(std::function<void(int status)> on_exit);
  // Stops reading the child's output (so that the io_context can run out of work).
  void stop_forwarding();
  // SIGTERM, wait up to `grace`, then SIGKILL. Returns the wait status (or -1).
  int stop(std::chrono::milliseconds grace = std::chrono::milliseconds(3000));

  [[nodiscard]] pid_t pid() const { return pid_; }
  [[nodiscard]] bool running() const { return pid_ > 0; }

 private:
  void read_line();
  bool reap(bool block, int& status);

  boost::asio::io_context& io_;
  std::string program_;
  std::vector<std::string> args_;
  pid_t pid_ = -1;
  int stdout_fd_ = -1;
  std::string pending_;  // bytes read before the ready line and not yet a whole line
  std::unique_ptr<boost::asio::posix::stream_descriptor> output_;
  boost::asio::streambuf buffer_;
  std::function<void(int)> on_exit_;
};

}  // namespace hoverlink::app
