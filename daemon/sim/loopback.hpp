// Loopback mode: the simulated vehicle in real time, behind the same interfaces as the lab.
// The simulator serves NatNet on 127.0.0.1 with natnet::Emulator (its server clock is the
// simulation's virtual clock, which runs at the wall clock's rate from the start) and opens a
// pseudo-terminal whose slave end the daemon opens as its serial port; the bytes in both
// directions go through the link model (38,400 baud 8N1, XBee packetization and RF timing).
//
// One io_context, no threads: a 1 ms timer steps the plant (and the real shim) up to the wall
// clock's elapsed time, several steps at once when the process was late, so virtual time never
// drifts from the wall clock; mocap frames are published as they are delivered; the daemon's
// writes are read from the pty master as they come and stamped with the current virtual time;
// the vehicle's bytes are written to the master when the link model delivers them.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/posix/stream_descriptor.hpp>
#include <boost/asio/steady_timer.hpp>

#include "common/config_reader.hpp"
#include "estimation/conventions.hpp"
#include "hoverlink/protocol.hpp"
#include "natnet/emulator.hpp"
#include "sim/pty.hpp"
#include "sim/vehicle_sim.hpp"

namespace hoverlink::sim {

// The "loopback" section (config/loopback-sim.json).
struct LoopbackConfig {
  std::string pty_link = "/tmp/hoverlink-sim/pty";  // symlink to the pty slave, recreated at start
  natnet::EmulatorConfig natnet;                    // 127.0.0.1:1510, multicast 239.255.42.99:1511
  estimation::MotiveUpAxis up_axis = estimation::MotiveUpAxis::y;  // Motive's streaming axes
  std::int32_t rigid_body_id = 1;
  std::string rigid_body_name = "quad";
  protocol::Key key{};    // the vehicle's link key (must match the daemon's)
  bool insecure = false;  // the all-zero key, explicitly
  double tick_s = 0.001;  // real-time timer period
  std::size_t max_downlink_backlog_bytes = 4096;  // the daemon not reading: older bytes dropped
};

// Keys: pty_link, natnet {address, command_port, data_port, transport ("multicast" |
// "unicast"), multicast_group, version, up_axis ("y" | "z")}, rigid_body {id, name}, auth
// ("required" | "insecure-no-key"), key_file, tick_s. Unknown keys are errors.
[[nodiscard]] LoopbackConfig parse_loopback_config(ConfigReader& section);
[[nodiscard]] LoopbackConfig load_loopback_config(const std::string& file_path);

struct LoopbackStats {
  std::uint64_t ticks = 0;
  std::uint64_t late_ticks = 0;  // ticks that had to run more than one plant step
  std::uint64_t max_catch_up_steps = 0;
  double max_lag_s = 0.0;  // wall time ahead of virtual time at a tick (before stepping)
  std::uint64_t mocap_frames_published = 0;
  std::uint64_t uplink_bytes = 0;            // read from the daemon
  std::uint64_t downlink_bytes = 0;          // written to the daemon
  std::uint64_t downlink_bytes_dropped = 0;  // the daemon did not read
  std::uint64_t pty_errors = 0;
};

class LoopbackSim {
 public:
  LoopbackSim(boost::asio::io_context& io, const VehicleParams& vehicle, const SimConfig& sim,
              FaultWindows faults, LoopbackConfig config, std::uint32_t boot_id);
  ~LoopbackSim();
  LoopbackSim(const LoopbackSim&) = delete;
  LoopbackSim& operator=(const LoopbackSim&) = delete;

  // Opens the pty, binds the emulator, starts the clock. Throws std::runtime_error on failure.
  void start();
  // Stops the timers and the emulator, closes the pty and removes its symlink.
  void stop();

  // "ready pty=<link> natnet=<address>:<command port>": what a parent waits for on stdout.
  [[nodiscard]] std::string ready_line() const;
  [[nodiscard]] double virtual_time() const { return vehicle_.time(); }
  [[nodiscard]] const VehicleSim& vehicle() const { return vehicle_; }
  [[nodiscard]] const LoopbackStats& stats() const { return stats_; }
  [[nodiscard]] const natnet::Emulator& emulator() const { return *emulator_; }
  [[nodiscard]] std::uint16_t natnet_command_port() const;
  [[nodiscard]] const std::string& pty_slave_path() const;
  [[nodiscard]] const LoopbackConfig& config() const { return config_; }

 private:
  void arm_timer();
  void on_tick();
  void start_read();
  void publish(const MocapSample& frame);
  void flush_downlink();

  boost::asio::io_context& io_;
  LoopbackConfig config_;
  VehicleSim vehicle_;
  std::unique_ptr<natnet::Emulator> emulator_;
  std::unique_ptr<PseudoTerminal> pty_;
  std::unique_ptr<boost::asio::posix::stream_descriptor> master_;
  boost::asio::steady_timer timer_;
  std::chrono::steady_clock::time_point start_{};
  std::uint64_t tick_index_ = 0;
  bool running_ = false;
  std::vector<std::uint8_t> read_buffer_;
  std::vector<TimedByte> pending_down_;  // delivered by the link model, not yet written
  std::size_t pending_head_ = 0;
  std::vector<std::uint8_t> write_buffer_;
  LoopbackStats stats_;
  std::shared_ptr<bool> alive_ = std::make_shared<bool>(true);
};

}  // namespace hoverlink::sim
