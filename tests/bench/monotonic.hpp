// The one clock of the benchmarks: std::chrono::steady_clock, which on Linux is
// CLOCK_MONOTONIC (libstdc++), the daemon's clock too; and a sleep to an absolute time on it.
#pragma once

#include <time.h>

#include <cerrno>
#include <chrono>

namespace hoverlink::bench {

using Clock = std::chrono::steady_clock;

// clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME): no drift from computing a relative sleep.
inline void sleep_until(Clock::time_point t) {
  const auto since_epoch =
      std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch());
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(since_epoch.count() / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(since_epoch.count() % 1'000'000'000);
  while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

[[nodiscard]] inline double microseconds(Clock::duration d) {
  return std::chrono::duration<double, std::micro>(d).count();
}

}  // namespace hoverlink::bench
