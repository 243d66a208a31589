// A whole flight for the benchmarks, in one process and in real time: hoverlinkd's Daemon on
// its own io_context thread (the code the lab runs: NatNet client, estimator, GroundCore,
// GroundLink, SerialPort, recorder), the real shim behind a pty (ShimVehicle), Motive's
// handshake from the emulator on a second io_context thread, the frame stream from a
// MocapSender, and optionally the floor forwarder on its own pty beside it.
//
// The daemon's config is the repository's vehicle and control (config/vehicle.json,
// config/control.json) with the rig's control period, unicast NatNet on 127.0.0.1, a key made
// for the run, the recorder on (as in the lab) in a temporary directory.
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>
#include <nlohmann/json.hpp>

#include "app/daemon.hpp"
#include "floor_forwarder.hpp"
#include "mocap_sender.hpp"
#include "natnet/emulator.hpp"
#include "pty_far_end.hpp"
#include "shim_vehicle.hpp"

namespace hoverlink::bench {

struct RigOptions {
  double control_period_s = 0.01;  // the daemon's control.period_s
  double mocap_period_s = 0.01;    // the frame stream's (control period: a whole multiple)
  unsigned baud = 38400;           // the daemon's serial.baud (the pty is not paced by it)
  bool with_floor = false;         // the floor forwarder and its pty beside the daemon
  std::size_t max_frames = 0;      // per stream, and the trace buffers' size
  // Merged into the daemon's config last (e.g. a lab config's control, onboard, link.timings).
  nlohmann::json overrides = nlohmann::json::object();
};

// One COMMAND written by a control step that a mocap sample started (Daemon::CommandTrace).
struct CommandTrace {
  std::int32_t mocap_frame = 0;
  Clock::time_point received;
  Clock::time_point written;
  std::array<char, protocol::max_frame_size> bytes{};  // without the delimiter
  std::size_t size = 0;
  [[nodiscard]] std::string frame() const { return {bytes.data(), size}; }
};

class FlightRig {
 public:
  explicit FlightRig(RigOptions options);
  ~FlightRig();
  FlightRig(const FlightRig&) = delete;
  FlightRig& operator=(const FlightRig&) = delete;

  // Handshake and PARAMS, arm, take off: returns once the daemon is flying. Throws
  // std::runtime_error with the daemon's status when a stage does not complete in time.
  void take_off();

  // Runs `f(daemon)` on the daemon's thread and returns its result (before stop() only: after
  // it nothing runs the daemon's io_context).
  template <class F>
  auto on_daemon(F f) -> decltype(f(std::declval<app::Daemon&>())) {
    using R = decltype(f(std::declval<app::Daemon&>()));
    std::packaged_task<R()> task([&] { return f(*daemon_); });
    auto result = task.get_future();
    boost::asio::post(daemon_io_, [&task] { task(); });
    return result.get();
  }

  // Stops the stream, then the daemon's thread, the floor and the far ends. Idempotent.
  void stop();

  // COMMANDs traced so far (the first `count` are stable while the daemon runs).
  [[nodiscard]] std::size_t traced() const { return traced_.load(std::memory_order_acquire); }
  [[nodiscard]] const std::vector<CommandTrace>& traces() const { return traces_; }
  [[nodiscard]] MocapSender& sender() { return *sender_; }
  [[nodiscard]] PtyFarEnd& vehicle_end() { return *vehicle_end_; }
  [[nodiscard]] PtyFarEnd* floor_end() { return floor_end_.get(); }
  [[nodiscard]] FloorForwarder* forwarder() { return forwarder_.get(); }

 private:
  nlohmann::json daemon_config() const;
  template <class Pred>
  void wait_for(const char* stage, Pred done);

  // Made first and removed last, also when the constructor throws half-way.
  struct TempDir {
    TempDir();
    ~TempDir();
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    std::filesystem::path path;
  };

  RigOptions options_;
  TempDir temp_;
  const std::filesystem::path& dir_ = temp_.path;
  boost::asio::io_context service_io_;  // the emulator's handshake
  boost::asio::io_context daemon_io_;
  std::unique_ptr<natnet::Emulator> motive_;
  std::unique_ptr<PtyFarEnd> vehicle_end_;
  std::unique_ptr<ShimVehicle> vehicle_;
  std::unique_ptr<PtyFarEnd> floor_end_;
  std::unique_ptr<FloorForwarder> forwarder_;
  std::unique_ptr<app::Daemon> daemon_;
  std::unique_ptr<MocapSender> sender_;
  std::thread service_thread_;
  std::thread daemon_thread_;
  std::vector<CommandTrace> traces_;
  std::atomic<std::size_t> traced_{0};
  bool stopped_ = false;
};

}  // namespace hoverlink::bench
