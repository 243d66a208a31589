// Order statistics of a latency sample, in microseconds: nearest-rank percentiles (the value
// below which p % of the samples lie, always one of the samples), the mean and the extremes.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numeric>
#include <vector>

#include <nlohmann/json.hpp>

namespace hoverlink::bench {

struct LatencySummary {
  std::size_t count = 0;
  double min = 0, p50 = 0, p90 = 0, p99 = 0, p999 = 0, max = 0, mean = 0;
};

// Nearest rank: the ceil(p n)-th smallest of n sorted samples.
[[nodiscard]] inline double nearest_rank(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return 0.0;
  const auto rank = static_cast<std::size_t>(std::ceil(p * static_cast<double>(sorted.size())));
  return sorted[std::clamp<std::size_t>(rank, 1, sorted.size()) - 1];
}

[[nodiscard]] inline LatencySummary summarize(std::vector<double> samples) {
  LatencySummary s;
  s.count = samples.size();
  if (samples.empty()) return s;
  std::sort(samples.begin(), samples.end());
  s.min = samples.front();
  s.p50 = nearest_rank(samples, 0.50);
  s.p90 = nearest_rank(samples, 0.90);
  s.p99 = nearest_rank(samples, 0.99);
  s.p999 = nearest_rank(samples, 0.999);
  s.max = samples.back();
  s.mean = std::accumulate(samples.begin(), samples.end(), 0.0) / static_cast<double>(s.count);
  return s;
}

[[nodiscard]] inline nlohmann::json to_json(const LatencySummary& s) {
  return {{"count", s.count}, {"min", s.min},    {"p50", s.p50}, {"p90", s.p90},
          {"p99", s.p99},     {"p99.9", s.p999}, {"max", s.max}, {"mean", s.mean}};
}

}  // namespace hoverlink::bench
