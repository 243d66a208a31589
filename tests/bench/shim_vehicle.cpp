#include "shim_vehicle.hpp"

#include <chrono>

#include "monotonic.hpp"

namespace hoverlink::bench {
namespace {

constexpr auto kTick = std::chrono::milliseconds(1);  // the shim's IMU and control tick
constexpr float kBatteryV = 11.1F;                    // 3 cells, nominal

}  // namespace

ShimVehicle::ShimVehicle(PtyFarEnd& far_end, const protocol::Key& key, std::uint32_t boot_id)
    : far_end_(far_end) {
  hl_host_init(&vehicle_, key.data(), boot_id, 0);
  hl_host_set_battery(&vehicle_, kBatteryV);
  far_end_.start([this](std::span<const std::uint8_t> bytes) { feed(bytes); });
  ticker_ = std::thread([this] { tick_loop(); });
}

ShimVehicle::~ShimVehicle() {
  running_ = false;
  ticker_.join();
  far_end_.stop();
}

std::uint8_t ShimVehicle::state() {
  std::lock_guard lock(mutex_);
  return static_cast<std::uint8_t>(hl_host_shim(&vehicle_)->state);
}

void ShimVehicle::feed(std::span<const std::uint8_t> bytes) {
  std::lock_guard lock(mutex_);
  hl_host_serial_feed(&vehicle_, bytes.data(), bytes.size());
}

void ShimVehicle::tick_loop() {
  const auto start = std::chrono::steady_clock::now();
  auto next = start;
  std::uint8_t out[HL_HOST_TX_CAPACITY];
  while (running_) {
    next += kTick;
    sleep_until(next);
    const auto elapsed_ms =
        static_cast<std::uint32_t>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                       std::chrono::steady_clock::now() - start)
                                       .count());
    std::size_t n = 0;
    {
      std::lock_guard lock(mutex_);
      while (hl_host_now(&vehicle_) < elapsed_ms) {
        hl_imu_sample imu{};
        imu.fz = HL_STANDARD_GRAVITY;  // level, at rest
        hl_host_step(&vehicle_, 1, &imu);
      }
      n = hl_host_serial_take(&vehicle_, out, sizeof out);
    }
    if (n > 0) {
      far_end_.write(std::span<const std::uint8_t>(out, n));
    }
  }
}

}  // namespace hoverlink::bench
