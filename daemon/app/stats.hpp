// Running statistics of a duration (state age at the control step, round-trip time): count,
// mean, min, max and percentiles from a fixed histogram (no allocation after construction,
// bounded memory however long the daemon runs).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

namespace hoverlink::app {

class DurationStats {
 public:
  // Buckets of `resolution_s` from 0 to `range_s`; longer values fall in the last bucket (their
  // max is still exact).
  explicit DurationStats(double resolution_s = 1e-4, double range_s = 1.0)
      : resolution_s_(resolution_s),
        buckets_(static_cast<std::size_t>(std::ceil(range_s / resolution_s)) + 1, 0) {}

  void add(double seconds) {
    if (!std::isfinite(seconds)) {
      return;
    }
    const double clamped = std::max(0.0, seconds);
    const auto index =
        std::min(buckets_.size() - 1, static_cast<std::size_t>(clamped / resolution_s_));
    ++buckets_[index];
    min_s_ = count_ == 0 ? seconds : std::min(min_s_, seconds);
    max_s_ = count_ == 0 ? seconds : std::max(max_s_, seconds);
    ++count_;
    sum_s_ += seconds;
    last_s_ = seconds;
  }

  [[nodiscard]] std::uint64_t count() const { return count_; }
  [[nodiscard]] double mean_s() const {
    return count_ == 0 ? 0.0 : sum_s_ / static_cast<double>(count_);
  }
  [[nodiscard]] double min_s() const { return min_s_; }
  [[nodiscard]] double max_s() const { return max_s_; }
  [[nodiscard]] double last_s() const { return last_s_; }
  // The upper edge of the bucket holding the q-quantile (0 < q <= 1), capped at max.
  [[nodiscard]] double quantile_s(double q) const {
    if (count_ == 0) {
      return 0.0;
    }
    const auto target = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_)));
    std::uint64_t seen = 0;
    for (std::size_t i = 0; i < buckets_.size(); ++i) {
      seen += buckets_[i];
      if (seen >= std::max<std::uint64_t>(target, 1)) {
        return std::min(max_s_, static_cast<double>(i + 1) * resolution_s_);
      }
    }
    return max_s_;
  }

  // {"count", "mean_ms", "min_ms", "p50_ms", "p95_ms", "p99_ms", "max_ms", "last_ms"}
  [[nodiscard]] nlohmann::json json_ms() const {
    return {{"count", count_},
            {"mean_ms", mean_s() * 1e3},
            {"min_ms", min_s_ * 1e3},
            {"p50_ms", quantile_s(0.50) * 1e3},
            {"p95_ms", quantile_s(0.95) * 1e3},
            {"p99_ms", quantile_s(0.99) * 1e3},
            {"max_ms", max_s_ * 1e3},
            {"last_ms", last_s_ * 1e3}};
  }

 private:
  double resolution_s_;
  std::vector<std::uint64_t> buckets_;
  std::uint64_t count_ = 0;
  double sum_s_ = 0.0, min_s_ = 0.0, max_s_ = 0.0, last_s_ = 0.0;
};

}  // namespace hoverlink::app
