// Batch-mode speed: the 200 s paper crosswind scenario with everything in the loop (plant at
// 1 kHz RK4, wind and turbulence, IMU, the real shim polled every millisecond, mocap encoded to
// NatNet 4.1 and parsed back, the estimator, the OIC, the ground link and both directions of the
// link model), without and with the flight log, and the setup (controller design) alone.
// Counter "realtime_x": simulated seconds per second of CPU time.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "batch_util.hpp"

namespace hoverlink::sim {
namespace {

void BM_BatchSetup(benchmark::State& state) {
  const BatchSetup setup = testing::setup_of("paper-crosswind");
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark idiom
    BatchRunner runner(setup);
    benchmark::DoNotOptimize(runner.time());
  }
}
BENCHMARK(BM_BatchSetup)->Unit(benchmark::kMillisecond);

void run_paper(benchmark::State& state, bool with_log) {
  const BatchSetup setup = testing::setup_of("paper-crosswind");
  const std::string csv =
      with_log ? (std::filesystem::temp_directory_path() / "hoverlink-bench-batch.csv").string()
               : std::string();
  double simulated = 0.0;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark idiom
    state.PauseTiming();
    auto runner = std::make_unique<BatchRunner>(setup);
    state.ResumeTiming();
    const BatchResult result = runner->run(csv);
    simulated += result.summary["simulated_s"].get<double>();
    benchmark::DoNotOptimize(result.summary);
    state.PauseTiming();
    runner.reset();
    state.ResumeTiming();
  }
  state.counters["realtime_x"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
  if (with_log) {
    std::error_code ec;
    std::filesystem::remove(csv, ec);
    std::filesystem::remove(FlightLog::sidecar_path_for(csv), ec);
  }
}

void BM_BatchPaperCrosswind200s(benchmark::State& state) {
  run_paper(state, false);
}
BENCHMARK(BM_BatchPaperCrosswind200s)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_BatchPaperCrosswind200sWithLog(benchmark::State& state) {
  run_paper(state, true);
}
BENCHMARK(BM_BatchPaperCrosswind200sWithLog)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
}  // namespace hoverlink::sim
