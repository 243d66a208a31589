// The floor of the latency benchmark: the least any program can do between a NatNet datagram
// and a frame on the serial line. One thread blocked in recvmsg(2) on a UDP socket on
// 127.0.0.1 writes, for each datagram, one frame the size of a COMMAND straight to a pty (the
// slave, opened raw by path as the daemon opens its serial port), with one write(2). No
// parsing beyond the frame number (4 bytes at a fixed offset), no estimator, no controller, no
// MAC: what is left is the kernel's UDP and pty paths and two thread wake-ups.
//
// The socket has SO_TIMESTAMPNS: the kernel's receive time of each datagram (CLOCK_REALTIME,
// mapped onto the monotonic clock at the read) shows how much of the latency is the loopback
// transfer itself.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "monotonic.hpp"

namespace hoverlink::bench {

class FloorForwarder {
 public:
  struct Trace {
    std::int32_t frame = 0;       // NatNet frame number of the datagram
    Clock::time_point kernel_rx;  // SO_TIMESTAMPNS, on the monotonic clock
    Clock::time_point received;   // recvmsg(2) returned
    Clock::time_point written;    // write(2) of the frame returned
    std::string bytes;            // the frame written, without its delimiter
  };

  // Opens `device` (the pty slave) raw and binds 127.0.0.1:0. Throws std::runtime_error.
  explicit FloorForwarder(const std::string& device);
  ~FloorForwarder();
  FloorForwarder(const FloorForwarder&) = delete;
  FloorForwarder& operator=(const FloorForwarder&) = delete;

  [[nodiscard]] std::uint16_t port() const { return port_; }
  void start();
  void stop();  // wakes the thread with a datagram of its own and joins it
  // Valid after stop().
  [[nodiscard]] const std::vector<Trace>& traces() const { return traces_; }

  // The frame written for NatNet frame `frame`: what the far end must see.
  [[nodiscard]] static std::string frame_for(std::int32_t frame);

 private:
  void run();

  int socket_ = -1;
  int tty_ = -1;
  std::uint16_t port_ = 0;
  std::atomic<bool> running_{false};
  std::thread thread_;
  std::vector<Trace> traces_;
};

}  // namespace hoverlink::bench
