// The daemon's shell: one Boost.Asio io_context driving the pure ground core and ground link.
//
//   NatNet sample ──▶ PoseSample::from_motive ──▶ GroundCore::on_pose ──(step due)──▶
//       GroundCore::step ──▶ GroundLink::send_command ──▶ SerialPort::write_frame (one write)
//   10 ms timer ──▶ GroundLink::poll (heartbeats, SYNC and PARAMS retries),
//       GroundCore::step_overdue → step (mocap lost), warnings, status line, recorder flush,
//       shutdown progress
//   serial bytes ──▶ GroundLink::on_bytes (TELEMETRY, HELLO, PARAMS_ACK)
//   operator socket ──▶ handle_operator (arm, takeoff, land, disarm, kill, goto, status)
//   SIGINT / SIGTERM ──▶ land, disarm, flush, exit 0; a second signal: exit at once
//
// Time base: seconds on std::chrono::steady_clock since the daemon started; NatNet's
// mid-exposure times and the serial read times are mapped onto the same axis.
//
// Nothing here blocks: every handler runs to completion on the io_context's one thread.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>
#include <nlohmann/json.hpp>

#include "app/config.hpp"
#include "app/console.hpp"
#include "app/operator_server.hpp"
#include "app/recorder.hpp"
#include "app/stats.hpp"
#include "ground/ground_core.hpp"
#include "link/ground_link.hpp"
#include "link/serial_port.hpp"
#include "natnet/client.hpp"
#include "natnet/net.hpp"

namespace hoverlink::app {

struct DaemonOptions {
  std::string config_path;         // recorded in the sidecar
  nlohmann::json config_document;  // the merged config, recorded in the sidecar
  nlohmann::json extra_sidecar = nlohmann::json::object();  // more keys for the sidecar
  bool handle_signals = true;                   // SIGINT/SIGTERM (off in in-process tests)
  std::shared_ptr<StatusLine> status_line;      // null: none
  std::function<std::uint32_t()> nonce_source;  // null: getrandom(2)
};

class Daemon {
 public:
  using Clock = std::chrono::steady_clock;

  // Builds the core (designs the controllers, builds the onboard parameters): throws on a
  // configuration that cannot fly (the solver's or the parameter check's message).
  Daemon(boost::asio::io_context& io, DaemonConfig config, DaemonOptions options);
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  // Opens the recorder, the operator socket, the serial port and the NatNet client. Throws
  // std::runtime_error with a sentence on a startup error (socket in use, no directory, ...).
  void start();

  // Land (if flying), disarm, flush and finish with exit code 0 (or 1 after
  // safety.shutdown_timeout_s). A second request while one is in progress changes nothing.
  void request_shutdown(const std::string& why);
  // SIGINT/SIGTERM: the first is request_shutdown(); a second finishes at once (exit code 1),
  // leaving a vehicle in the air to its failsafe.
  void on_signal(const std::string& name);
  [[nodiscard]] bool shutting_down() const { return shutting_down_; }

  // Finishes now with `exit_code` (the simulator died, a fatal error): no landing.
  void abort(const std::string& why, int exit_code) {
    spdlog_error(why);
    finish(exit_code, why);
  }

  // One operator request (JSON object with "cmd"); never throws.
  nlohmann::json handle_operator(const nlohmann::json& request);
  [[nodiscard]] nlohmann::json status();

  [[nodiscard]] bool finished() const { return finished_; }
  [[nodiscard]] int exit_code() const { return exit_code_; }
  // Called at every 10 ms tick, after the daemon's own duties (the scenario player).
  std::function<void(double now_s)> on_tick_hook;
  // Called once when the daemon has finished (everything closed, the log complete).
  std::function<void()> on_finished;

  // Instrumentation for the end-to-end latency benchmark (tests/bench, docs/BENCHMARKS.md):
  // when set, called on the daemon's thread for each control step that a mocap sample started
  // and that wrote a COMMAND, right after that write(2) returned whole. The COMMAND is the
  // step's first frame (GroundLink::send_command writes it before any PARAMS page). Unset (the
  // default) it costs one test of an empty std::function per frame written. Must not block.
  struct CommandTrace {
    std::int32_t mocap_frame = 0;         // NatNet frame number of the sample behind the step
    Clock::time_point sample_received;    // the NatNet client's read of its datagram completed
    Clock::time_point written;            // write(2) of the COMMAND returned
    std::span<const std::uint8_t> frame;  // the bytes written (valid during the call)
  };
  std::function<void(const CommandTrace&)> on_command_written;

  // The origin of the daemon's time base (its seconds are seconds since this).
  [[nodiscard]] Clock::time_point start_time() const { return start_; }
  [[nodiscard]] double now_s() const { return to_seconds(Clock::now()); }
  [[nodiscard]] double to_seconds(Clock::time_point t) const {
    return std::chrono::duration<double>(t - start_).count();
  }
  [[nodiscard]] const ground::GroundCore& core() const { return core_; }
  [[nodiscard]] const link::GroundLink& ground_link() const { return link_; }
  [[nodiscard]] const link::SerialPort& serial() const { return serial_; }
  [[nodiscard]] const natnet::Client& mocap() const { return *mocap_; }
  [[nodiscard]] const DurationStats& state_age() const { return state_age_; }
  [[nodiscard]] std::string log_path() const { return recorder_ ? recorder_->csv_path() : ""; }
  [[nodiscard]] const DaemonConfig& config() const { return config_; }

 private:
  void on_sample(const natnet::RigidBodySample& sample);
  void run_step(double now);
  void on_tick();
  void arm_timer();
  void wait_signal();
  void drain_events();
  // Runs `action` on the recorder unless there is none or it failed; a failure (an exception)
  // stops the recording, said once, and the flight goes on.
  void use_recorder(const std::function<void(Recorder&)>& action);
  void check_warnings(double now, const link::LinkHealth& health);
  void update_link_use(double now);
  void update_status_line(double now);
  void check_shutdown(double now);
  void finish(int code, const std::string& why);
  static void spdlog_error(const std::string& text);
  nlohmann::json summary(double now);
  nlohmann::json kill(double now);
  bool write_frame(std::span<const std::uint8_t> frame);
  void warn_limited(natnet::RateLimit& limit, const std::string& text);

  boost::asio::io_context& io_;
  DaemonConfig config_;
  DaemonOptions options_;
  Clock::time_point start_;
  ground::GroundCore core_;
  link::GroundLink link_;
  link::SerialPort serial_;
  link::FrameSink sink_;
  std::unique_ptr<natnet::Client> mocap_;
  OperatorServer operator_;
  std::unique_ptr<Recorder> recorder_;
  bool recorder_failed_ = false;  // a write failed: recording stopped, flight goes on
  boost::asio::steady_timer timer_;
  Clock::time_point next_tick_;
  std::optional<boost::asio::signal_set> signals_;

  DurationStats state_age_{1e-4, 0.5};
  std::uint64_t steps_ = 0;
  std::uint64_t mocap_samples_ = 0;
  // The sample whose on_pose started the step in progress, until that step's first frame is
  // written (for on_command_written); null otherwise.
  const natnet::RigidBodySample* step_sample_ = nullptr;
  double last_status_s_ = -1e300;
  double last_flush_s_ = 0.0;

  // Link use over the last second (fraction of the line's capacity), and since start.
  double use_window_start_s_ = 0.0;
  std::uint64_t use_bytes_out_ = 0, use_bytes_in_ = 0;
  double uplink_use_ = 0.0, downlink_use_ = 0.0;

  // Repeated warnings, at most one per logging.repeat_interval_s each.
  natnet::RateLimit mocap_warning_;
  natnet::RateLimit link_warning_;
  natnet::RateLimit write_warning_;
  natnet::RateLimit counter_warning_;
  std::uint64_t warned_crc_ = 0, warned_auth_ = 0, warned_vehicle_crc_ = 0,
                warned_vehicle_auth_ = 0, warned_rejected_ = 0, warned_parse_ = 0;
  std::uint64_t write_failures_ = 0;

  bool shutting_down_ = false;
  double shutdown_at_s_ = 0.0;
  double shutdown_complete_at_s_ = -1.0;
  bool finished_ = false;
  int exit_code_ = 0;
  std::string end_reason_;
};

// The daemon's random source for session nonces and parameter generations (getrandom(2)).
std::uint32_t system_random_u32();

}  // namespace hoverlink::app
