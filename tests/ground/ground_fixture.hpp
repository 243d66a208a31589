// Shared pieces of the ground-core tests: the default flight config from config/*.json, and a
// ground link wired straight to the real shim on its host HAL (bytes delivered each
// millisecond, no line model: the simulator's link model is tested in tests/sim).
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "common/config_reader.hpp"
#include "ground/flight_config.hpp"
#include "hoverlink/shim/host_hal.h"
#include "link/ground_link.hpp"

namespace hoverlink::testing {

inline ground::FlightConfig default_flight_config() {
  ground::FlightConfig config;
  config.vehicle = load_vehicle_params(std::string(HOVERLINK_SOURCE_DIR) + "/config/vehicle.json");
  const auto control =
      ConfigReader::load_file(std::string(HOVERLINK_SOURCE_DIR) + "/config/control.json");
  ConfigReader root(control, "");
  auto control_section = root.child("control");
  config.control = control::parse_control_config(control_section);
  auto estimation_section = root.child("estimation");
  config.estimation = estimation::parse_estimation_config(estimation_section);
  return config;
}

inline const protocol::Key kTestKey = {0x10, 0x32, 0x54, 0x76, 0x98, 0xba, 0xdc, 0xfe,
                                       0x01, 0x23, 0x45, 0x67, 0x89, 0xab, 0xcd, 0xef};

// A ground link and a vehicle (real shim) joined by a perfect wire, on one virtual clock.
class LinkedVehicle {
 public:
  explicit LinkedVehicle(std::uint32_t boot_id = 1)
      : ground_(link_config(), [this] { return static_cast<std::uint32_t>(rng_()); }) {
    hl_host_init(&vehicle_, kTestKey.data(), boot_id, 0);
    hl_host_set_battery(&vehicle_, 11.1f);
  }

  static link::GroundLinkConfig link_config() {
    link::GroundLinkConfig config;
    config.key = kTestKey;
    return config;
  }

  // Advances one millisecond: vehicle tick (level IMU at rest), downlink to the ground, ground
  // duties; the ground's frames reach the vehicle before its next tick.
  void tick() {
    hl_imu_sample imu{};
    imu.fz = HL_STANDARD_GRAVITY;
    hl_host_step(&vehicle_, 1, &imu);
    now_ms_ += 1;
    std::uint8_t buffer[512];
    const std::size_t n = hl_host_serial_take(&vehicle_, buffer, sizeof buffer);
    ground_.on_bytes({buffer, n}, now_s(), sink());
    ground_.poll(now_s(), sink());
  }
  void run_ms(int ms) {
    for (int i = 0; i < ms; ++i) {
      tick();
    }
  }
  // Sends a COMMAND every 50 ms while running.
  void run_commanding_ms(int ms, const protocol::Command& command) {
    for (int i = 0; i < ms; ++i) {
      if (now_ms_ % 50 == 0) {
        ground_.send_command(command, now_s(), sink());
      }
      tick();
    }
  }
  // Bytes that reach the ground as if from the vehicle (e.g. an attacker's replay).
  void inject_downlink(std::span<const std::uint8_t> bytes) {
    ground_.on_bytes(bytes, now_s(), sink());
  }
  void reboot(std::uint32_t boot_id) {
    hl_host_init(&vehicle_, kTestKey.data(), boot_id, now_ms_);
    hl_host_set_battery(&vehicle_, 11.1f);
  }

  link::FrameSink sink() {
    return [this](std::span<const std::uint8_t> frame) {
      if (!connected) {
        return true;  // written to a port whose far end hears nothing
      }
      hl_host_serial_feed(&vehicle_, frame.data(), frame.size());
      return true;
    };
  }

  [[nodiscard]] double now_s() const { return static_cast<double>(now_ms_) * 1e-3; }
  link::GroundLink& ground() { return ground_; }
  hl_host_vehicle& vehicle() { return vehicle_; }
  [[nodiscard]] const hl_shim& shim() const { return *hl_host_shim(&vehicle_); }

  bool connected = true;

 private:
  std::mt19937 rng_{12345};
  link::GroundLink ground_;
  hl_host_vehicle vehicle_{};
  std::uint64_t now_ms_ = 0;
};

}  // namespace hoverlink::testing
