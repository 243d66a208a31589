// The ground end of the vehicle link, as pure logic: handshake, uplink scheduling, parameter
// upload, downlink decoding and link health. No sockets, no clocks: bytes and times in, frames
// out through a sink (the serial port in the daemon, the link model in the simulator's batch
// mode), so that loopback, batch and the lab run the same code.
//
// Uplink policy (protocol/SPEC.md §5, §6):
// - COMMAND when the control step produces one: written at once, whatever else is queued.
// - HEARTBEAT when no uplink frame went out for heartbeat_period_s.
// - SYNC when a HELLO shows a session that is not ours; resent while the vehicle still offers
//   the challenge we answered. Not while authentic downlink in our session still arrives (within
//   downlink_timeout_s): the vehicle is demonstrably in our session, so such a HELLO is a
//   replay (SPEC §4.3) and answering it would break a working link; it is counted, said once
//   per session, and ignored.
// - PARAMS pages not yet acknowledged, every params_retry_s, only while the line's backlog is
//   short (so a COMMAND never waits behind them); a refusal is reported and not retried.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "common/config_reader.hpp"
#include "hoverlink/protocol.hpp"
#include "link/line_budget.hpp"

namespace hoverlink::link {

using OnboardParams = std::array<float, HL_PARAM_COUNT>;

struct GroundLinkConfig {
  protocol::Key key{};
  bool insecure = false;  // the explicit all-zero-key opt-out (SPEC §4.1)
  double baud = 38400;
  double heartbeat_period_s = 0.2;  // SPEC §5
  double params_retry_s = 0.2;      // SPEC §6
  double sync_retry_s = 0.25;
  double downlink_timeout_s = 1.0;  // no accepted downlink frame for this long: link down
  double max_backlog_s = 0.010;     // non-urgent frames only while the line's backlog is shorter
};

// Reads the key file (SPEC §4.1): 32 hex digits; the file must not be readable by group or
// others. Throws std::runtime_error with a sentence saying what to do.
protocol::Key load_key_file(const std::string& path);

// The "link" section minus "serial" (read by the caller with parse_serial_config):
// {"auth": "required" | "insecure-no-key", "key_file", "timings": {"heartbeat_period_s",
//  "params_retry_s", "sync_retry_s", "downlink_timeout_s", "max_backlog_s"}}. Loads the key
// file when auth is required. Does not call finish() on `reader` (the caller reads "serial").
GroundLinkConfig parse_ground_link_config(ConfigReader& reader, double baud);

// Vehicle receiver counters from TELEMETRY, unwrapped from 16 (8) bits by difference.
struct VehicleCounters {
  std::uint64_t accepted = 0, crc_failures = 0, auth_failures = 0, replays = 0, gaps = 0;
  std::uint64_t malformed = 0;
};

struct RttStats {
  std::uint64_t samples = 0;
  double last_s = 0.0;
  double min_s = 0.0;
  double max_s = 0.0;
  double mean_s = 0.0;
};

struct ParamsState {
  std::uint8_t generation = 0;  // 0: no parameter set given yet
  std::uint16_t staged_mask = 0;
  bool applied = false;  // APPLIED acknowledged in this session
  bool refused = false;
  std::string refusal;  // what and why, naming the parameter
};

struct LinkHealth {
  bool port_open = false;
  bool in_session = false;
  bool alive = false;  // a downlink frame was accepted within downlink_timeout_s
  double last_downlink_s = 0.0;
  double downlink_age_s = 0.0;
  std::uint32_t session_g = 0;
  std::uint64_t sessions = 0;
  // uplink
  std::uint64_t commands_sent = 0, heartbeats_sent = 0, params_sent = 0, syncs_sent = 0;
  std::uint64_t bytes_sent = 0;
  std::uint64_t send_refused = 0;  // the sink could not take a frame (port closed or busy)
  std::uint64_t encode_failures = 0;
  std::uint64_t saturated_commands = 0;
  // downlink
  protocol::Counters ground_rx{};  // the ground receiver's counters
  std::uint64_t telemetry_received = 0, hellos_received = 0, acks_received = 0;
  std::uint64_t hellos_ignored = 0;  // for another session while ours was alive (SPEC §4.3)
  VehicleCounters vehicle_rx;
  // Loss estimates from sequence gaps: lost / (accepted + lost).
  double uplink_loss = 0.0;
  double downlink_loss = 0.0;
  RttStats rtt;
  ParamsState params;
  std::optional<protocol::Telemetry> telemetry;  // the latest
  double telemetry_time_s = 0.0;
  std::optional<std::uint8_t> vehicle_state;  // from TELEMETRY or HELLO
  bool insecure = false;
};

// One frame per call, to be written in one write. Returns false if it could not be written.
using FrameSink = std::function<bool(std::span<const std::uint8_t>)>;

class GroundLink {
 public:
  // `nonce_source` gives the random non-zero session nonces (the daemon: the system's random
  // source; the simulator: a seeded generator).
  GroundLink(GroundLinkConfig config, std::function<std::uint32_t()> nonce_source);

  // The parameter set to upload. A set different from the current one starts a new generation.
  void set_params(const OnboardParams& values);
  // The port opened or was lost: forget the line backlog; a new port needs a new handshake.
  void on_port_state(bool open, double now_s);
  // Received bytes. May answer a HELLO with a SYNC through `sink` at once.
  void on_bytes(std::span<const std::uint8_t> bytes, double now_s, const FrameSink& sink);
  // Sends one COMMAND now; then any parameter page the line has room for. Returns whether the
  // COMMAND was written.
  bool send_command(const protocol::Command& command, double now_s, const FrameSink& sink);
  // Periodic duties: heartbeats, SYNC and PARAMS retries. Call at least every 50 ms.
  void poll(double now_s, const FrameSink& sink);
  // KILL carried by heartbeats as well (the daemon latches it until disarm).
  void set_kill(bool kill) { kill_ = kill; }

  [[nodiscard]] const LinkHealth& health(double now_s);
  [[nodiscard]] const LinkHealth& health() const { return health_; }
  [[nodiscard]] bool params_applied() const { return health_.params.applied; }
  [[nodiscard]] const protocol::Endpoint& endpoint() const { return endpoint_; }
  [[nodiscard]] const LineBudget& budget() const { return budget_; }

  // Hooks (optional): every accepted TELEMETRY; human-readable link events for the log.
  std::function<void(const protocol::Telemetry&, double now_s)> on_telemetry;
  std::function<void(const std::string& event)> on_event;

 private:
  bool write(std::span<const std::uint8_t> frame, double now_s, const FrameSink& sink);
  void handle(const protocol::Received& received, double now_s, const FrameSink& sink);
  void handle_hello(const protocol::Hello& hello, double now_s, const FrameSink& sink);
  void handle_ack(const protocol::ParamsAck& ack);
  void handle_telemetry(const protocol::Telemetry& telemetry, double now_s);
  void send_params_pages(double now_s, const FrameSink& sink);
  void start_session(std::uint32_t challenge, double now_s, const FrameSink& sink);
  void restart_params_upload();
  void event(const std::string& text);

  GroundLinkConfig config_;
  std::function<std::uint32_t()> nonce_source_;
  protocol::Endpoint endpoint_;
  LineBudget budget_;
  LinkHealth health_;
  OnboardParams params_{};
  bool have_params_ = false;
  std::array<double, HL_PARAM_PAGES> page_sent_at_{};
  bool kill_ = false;
  double last_uplink_s_ = -1e300;
  double last_sync_s_ = -1e300;
  // When the last authentic downlink frame of the current session arrived (none yet: empty).
  std::optional<double> session_downlink_s_;
  bool hello_ignored_said_ = false;  // this session
  // Command send times by seq, for the round trip echoed in TELEMETRY.
  struct SentCommand {
    std::uint16_t seq = 0;
    double time_s = 0.0;
    bool valid = false;
  };
  std::array<SentCommand, 256> sent_commands_{};
  std::optional<protocol::Telemetry> previous_telemetry_;  // for unwrapping the counters
  double rtt_sum_s_ = 0.0;
};

}  // namespace hoverlink::link
