// The vehicle stand-in of the benchmarks: the real shim (firmware_shim on its host HAL) behind
// a PtyFarEnd, level and at rest (no plant: mocap says where the vehicle is, the shim's state
// machine, link, parameters and failsafe are all real). Bytes from the daemon reach the shim
// from the far end's reader thread; a ticker thread steps the shim in 1 ms ticks (its IMU rate)
// on the steady clock and writes what it sends back to the daemon.
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <span>
#include <thread>

#include "hoverlink/protocol.hpp"
#include "hoverlink/shim/host_hal.h"
#include "pty_far_end.hpp"

namespace hoverlink::bench {

class ShimVehicle {
 public:
  // Boots the shim with `key`; starts `far_end`'s reader (feeding the shim) and the ticker.
  ShimVehicle(PtyFarEnd& far_end, const protocol::Key& key, std::uint32_t boot_id);
  ~ShimVehicle();
  ShimVehicle(const ShimVehicle&) = delete;
  ShimVehicle& operator=(const ShimVehicle&) = delete;

  [[nodiscard]] std::uint8_t state();  // HL_SHIM_*

 private:
  void feed(std::span<const std::uint8_t> bytes);
  void tick_loop();

  PtyFarEnd& far_end_;
  std::mutex mutex_;  // the host HAL is single-threaded
  hl_host_vehicle vehicle_{};
  std::atomic<bool> running_{true};
  std::thread ticker_;
};

}  // namespace hoverlink::bench
