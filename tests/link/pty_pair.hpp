// A pseudo-terminal pair for tests: the test holds the master, the code under test opens the
// slave by path (optionally through a symlink that a test can re-point, as the simulator does).
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <stdlib.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/system.hpp"

namespace hoverlink::testing {

class PtyPair {
 public:
  PtyPair() {
    auto pty = open_pty_master(O_RDWR | O_NOCTTY | O_NONBLOCK);
    master_ = pty.fd;
    slave_path_ = std::move(pty.slave_path);
  }
  PtyPair(const PtyPair&) = delete;
  PtyPair& operator=(const PtyPair&) = delete;
  ~PtyPair() { close_master(); }

  [[nodiscard]] const std::string& slave_path() const { return slave_path_; }
  [[nodiscard]] int master() const { return master_; }

  void close_master() {
    if (master_ >= 0) {
      ::close(master_);
      master_ = -1;
    }
  }

  void write(const std::vector<std::uint8_t>& bytes) const {
    if (::write(master_, bytes.data(), bytes.size()) != static_cast<ssize_t>(bytes.size())) {
      throw std::runtime_error("pty master write failed");
    }
  }

  // Reads until `count` bytes arrived or the timeout (which only bounds a failure) expires.
  std::vector<std::uint8_t> read(std::size_t count, std::chrono::milliseconds timeout) const {
    std::vector<std::uint8_t> out;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (out.size() < count && std::chrono::steady_clock::now() < deadline) {
      pollfd pfd{master_, POLLIN, 0};
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (::poll(&pfd, 1, static_cast<int>(std::max<long>(1, left.count()))) <= 0) {
        continue;
      }
      std::uint8_t buffer[256];
      const ssize_t n = ::read(master_, buffer, sizeof buffer);
      if (n > 0) {
        out.insert(out.end(), buffer, buffer + n);
      }
    }
    return out;
  }

 private:
  int master_ = -1;
  std::string slave_path_;
};

}  // namespace hoverlink::testing
