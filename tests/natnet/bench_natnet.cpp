// Parse throughput (frames/s): a one-rigid-body 3.0 frame and a 20-rigid-body 4.1 frame, as
// the emulator builds them (each body with 3 markers, labeled markers and marker sets), through
// the daemon's hot path (scan_frame + for_each_rigid_body + time mapping, no allocation) and
// through the full decode into structs.
#include <benchmark/benchmark.h>

#include "natnet/frame_builder.hpp"
#include "natnet/parser.hpp"
#include "natnet/sample.hpp"

namespace {

using namespace hoverlink::natnet;

std::vector<std::uint8_t> frame(Version v, int bodies) {
  FrameBuilder b(v);
  for (int i = 1; i <= bodies; ++i) {
    b.add_rigid_body(i, "body" + std::to_string(i));
    b.set_rigid_body(i, {0.1F * static_cast<float>(i), 1.0F, -0.5F},
                     {0, 0.38268343F, 0, 0.9238795F}, true);
  }
  std::vector<std::uint8_t> d;
  b.encode_next_frame(std::chrono::seconds(100), d);
  return d;
}

void hot_path(benchmark::State& state, Version v, int bodies) {
  const auto d = frame(v, bodies);
  const auto rx = std::chrono::steady_clock::now();
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark idiom
    auto info = scan_frame(d, v);
    if (!info) {
      state.SkipWithError("frame rejected");
      return;
    }
    const ExposureTime t = map_exposure_time(info->suffix, v, 10'000'000, rx);
    float sum = 0;
    for_each_rigid_body(d, *info, [&](const RigidBodyView& rb) {
      const RigidBodySample s = make_sample(rb, *info, {}, t, rx);
      sum += s.position.x;
    });
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations());  // items = frames
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(d.size()));
  state.counters["frame_bytes"] = static_cast<double>(d.size());
}

void full_decode(benchmark::State& state, Version v, int bodies) {
  const auto d = frame(v, bodies);
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark idiom
    auto f = decode_frame(d, v);
    benchmark::DoNotOptimize(f);
  }
  state.SetItemsProcessed(state.iterations());
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(d.size()));
}

void BM_HotPath_v30_1body(benchmark::State& s) {
  hot_path(s, {3, 0, 0, 0}, 1);
}
void BM_HotPath_v41_20bodies(benchmark::State& s) {
  hot_path(s, {4, 1, 0, 0}, 20);
}
void BM_FullDecode_v30_1body(benchmark::State& s) {
  full_decode(s, {3, 0, 0, 0}, 1);
}
void BM_FullDecode_v41_20bodies(benchmark::State& s) {
  full_decode(s, {4, 1, 0, 0}, 20);
}

BENCHMARK(BM_HotPath_v30_1body);
BENCHMARK(BM_HotPath_v41_20bodies);
BENCHMARK(BM_FullDecode_v30_1body);
BENCHMARK(BM_FullDecode_v41_20bodies);

}  // namespace
