// A model of the radio serial link: UART pacing at the configured baud and framing, an XBee
// 802.15.4 module in transparent mode on each end (packetization after RO character times of
// silence or at max_packet_bytes, a bounded input buffer, RF air time with CSMA, ACK and MAC
// retries), and injected faults. Bytes go in with the time they were written and come out with
// the time their stop bit left the far module's UART. Pure: time is an argument.
//
// Use, per direction:
//   link.uplink().write(t, bytes);            // what the daemon wrote at time t (one write call)
//   link.uplink().advance_to(t, out);         // bytes that reached the vehicle's UART by t
//   link.uplink().next_event_time();          // when to call advance_to next (real-time driver)
// Times passed to write() and advance_to() must not decrease. The result does not depend on how
// often advance_to() is called.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <span>
#include <vector>

#include "sim/config.hpp"
#include "sim/rng.hpp"

namespace hoverlink::sim {

struct TimedByte {
  double t_s = 0;
  std::uint8_t byte = 0;
};

struct LinkDirectionStats {
  std::uint64_t writes = 0;
  std::uint64_t bytes_written = 0;
  std::uint64_t writes_lost = 0;           // whole write() calls dropped (fault injection)
  std::uint64_t input_overflow_bytes = 0;  // dropped: sending module's buffer full
  std::uint64_t packets = 0;               // RF packets formed
  std::uint64_t packets_timeout = 0;       // ... closed by the RO silence timeout
  std::uint64_t packets_full = 0;          // ... closed at max_packet_bytes
  std::uint64_t rf_attempts = 0;
  std::uint64_t packets_lost = 0;           // all attempts failed
  std::uint64_t output_overflow_bytes = 0;  // dropped: receiving module's buffer full
  std::uint64_t bytes_delivered = 0;
  std::uint64_t bits_flipped = 0;
  std::uint64_t bytes_inserted = 0;
  std::uint64_t bytes_deleted = 0;
};

class LinkDirection {
 public:
  LinkDirection(const LinkConfig& config, const LinkFaults& faults, std::uint64_t seed);

  void write(double t_s, std::span<const std::uint8_t> bytes);
  // Runs the model to t and appends every byte delivered by t (in order) to `out`.
  void advance_to(double t_s, std::vector<TimedByte>& out);
  [[nodiscard]] double next_event_time() const;
  [[nodiscard]] const LinkDirectionStats& stats() const { return stats_; }
  [[nodiscard]] double char_time_s() const { return char_s_; }
  // Bytes held in the sending module (current packet plus packets awaiting the radio).
  [[nodiscard]] int input_buffer_used() const { return buffer_used_; }
  // Bytes written but not yet clocked out of the sending UART at time t (>= the last call's
  // time): what a HAL subtracts from its UART buffer size to answer "tx space".
  [[nodiscard]] std::size_t sending_backlog_bytes(double t_s) const;

 private:
  struct Packet {
    std::vector<std::uint8_t> bytes;
    double ready_s = 0;
  };
  struct InFlight {
    Packet packet;
    double deliver_s = 0;  // end of the frame of the successful attempt (receiver has it)
    double done_s = 0;     // ACK received: the sender frees the buffer, the radio is free
    bool lost = false;
    bool delivered = false;
  };

  void run_until(double t_s);
  void close_packet(double t_s, bool full);
  void start_rf(double t_s);
  void deliver(const Packet& packet, double t_s);
  [[nodiscard]] double flush_time() const;
  [[nodiscard]] double rf_start_time() const;

  LinkConfig config_;
  LinkFaults faults_;
  Rng rng_;
  double char_s_;
  double ro_gap_s_;
  bool byte_faults_;  // any per-byte fault configured (else no draws per delivered byte)

  double now_s_ = 0;
  double next_event_s_ = 0;            // earliest pending event (cached; the state alone sets it)
  double uart_free_s_ = 0;             // sending UART idle from
  std::deque<TimedByte> din_;          // bytes on their way into the sending module
  std::vector<std::uint8_t> pending_;  // the packet being gathered
  double last_din_s_ = 0;
  int buffer_used_ = 0;
  std::deque<Packet> packets_;  // closed, awaiting the radio
  std::optional<InFlight> in_flight_;
  double radio_free_s_ = 0;
  double dout_free_s_ = 0;      // receiving UART idle from
  std::deque<TimedByte> dout_;  // scheduled output, not yet handed out
  LinkDirectionStats stats_;
};

// Both directions: uplink = ground station -> vehicle, downlink = vehicle -> ground station.
class LinkModel {
 public:
  LinkModel(const LinkConfig& config, std::uint64_t run_seed);
  [[nodiscard]] LinkDirection& uplink() { return uplink_; }
  [[nodiscard]] LinkDirection& downlink() { return downlink_; }
  [[nodiscard]] const LinkDirection& uplink() const { return uplink_; }
  [[nodiscard]] const LinkDirection& downlink() const { return downlink_; }

 private:
  LinkDirection uplink_;
  LinkDirection downlink_;
};

}  // namespace hoverlink::sim
