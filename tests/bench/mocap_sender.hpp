// Motive's frame stream for the benchmarks: a thread that sends NatNet FRAMEOFDATA datagrams of
// one resting rigid body at absolute times on the steady clock, and notes the time just before
// each sendto(2). That send time is the benchmark's "arrival at the socket" (the datagram's
// loopback transfer, a few microseconds, is inside the measured latency, for the daemon and the
// floor alike).
//
// Two streams at the same rate, interleaved so that they never overlap: datagram k to the
// daemon at epoch + (k + 1/2) T, the middle of the daemon's control period k (so each one
// starts exactly one control step: the daemon steps on the first sample after each boundary
// k T), and datagram k to the floor forwarder half a period later. The handshake (SERVERINFO,
// MODELDEF) is the Motive emulator's (natnet::Emulator with rate_hz = 0); frames come from
// this sender's own FrameBuilder, in the same NatNet version, from 127.0.0.1 like the server.
#pragma once

#include <atomic>
#include <cstdint>
#include <optional>
#include <thread>
#include <vector>

#include "monotonic.hpp"
#include "natnet/frame_builder.hpp"

namespace hoverlink::bench {

struct MocapStreams {
  natnet::Version version{4, 1, 0, 0};
  double period_s = 0.01;
  Clock::time_point epoch;        // the daemon's time origin: its boundaries are epoch + k T
  std::uint16_t daemon_port = 0;  // the NatNet client's command socket (unicast frames go there)
  std::optional<std::uint16_t> floor_port;  // the floor forwarder; none: the daemon's only
  std::size_t max_frames = 0;               // per stream: the sender stops after this many
};

class MocapSender {
 public:
  // The rigid body the emulator describes: id and name must match its MODELDEF.
  MocapSender(MocapStreams streams, std::int32_t body_id, const std::string& body_name,
              natnet::Vec3f position_motive);
  ~MocapSender();
  MocapSender(const MocapSender&) = delete;
  MocapSender& operator=(const MocapSender&) = delete;

  void start();
  void stop();  // joins; the send times are then stable

  // Send time of the daemon's (floor's) frame number n; nullopt if it was never sent.
  [[nodiscard]] std::optional<Clock::time_point> daemon_sent(std::int32_t frame) const;
  [[nodiscard]] std::optional<Clock::time_point> floor_sent(std::int32_t frame) const;
  [[nodiscard]] std::size_t send_errors() const { return send_errors_; }

 private:
  void run();
  bool send(std::uint16_t port, const std::vector<std::uint8_t>& datagram,
            std::vector<Clock::time_point>& sent);

  MocapStreams streams_;
  natnet::FrameBuilder daemon_frames_;
  natnet::FrameBuilder floor_frames_;
  int socket_ = -1;
  std::atomic<bool> running_{false};
  std::thread thread_;
  // Index: frame number - 1 (the builders number from 1).
  std::vector<Clock::time_point> daemon_sent_;
  std::vector<Clock::time_point> floor_sent_;
  std::size_t send_errors_ = 0;
};

}  // namespace hoverlink::bench
