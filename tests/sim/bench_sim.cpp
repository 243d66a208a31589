// Simulator speed: plant steps per second, world steps with turbulence, and the whole 200 s
// paper scenario loop (world + IMU + mocap + link + stand-in controller). The counter
// "realtime_x" is simulated seconds per wall-clock second.
#include <benchmark/benchmark.h>

#include <cmath>

#include "scenario_loop.hpp"
#include "sim_test_util.hpp"

namespace hoverlink::sim {
namespace {

void BM_PlantStep(benchmark::State& state) {
  const VehicleParams v = testing::default_vehicle();
  Plant plant(v, testing::calm_config());
  const double pwm = hover_pwm_us(v);
  plant.set_state(testing::airborne(v, 1.0, pwm));
  std::uint64_t k = 0;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark idiom
    const double d = 5.0 * std::sin(0.001 * static_cast<double>(k++));
    plant.set_pwm({pwm + d, pwm - d, pwm + d, pwm - d});
    plant.step();
    benchmark::DoNotOptimize(plant.state());
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["realtime_x"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * plant.step_s(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PlantStep);

void BM_WorldStepWithTurbulence(benchmark::State& state) {
  const VehicleParams v = testing::default_vehicle();
  SimConfig c;
  c.wind.crosswind.window = {0.0, 1e9};
  World world(v, c);
  const double pwm = hover_pwm_us(v);
  world.plant().set_state(testing::airborne(v, 1.0, pwm));
  world.set_pwm(testing::all(pwm));
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark idiom
    world.step();
    benchmark::DoNotOptimize(world.state());
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["realtime_x"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * world.step_s(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_WorldStepWithTurbulence);

void BM_PaperScenario200s(benchmark::State& state) {
  const VehicleParams v = testing::default_vehicle();
  const SimConfig c = load_sim_config(std::string(HOVERLINK_SOURCE_DIR) + "/config/sim.json");
  double simulated = 0;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark idiom
    const auto r = testing::run_paper_scenario(v, c, 200.0);
    benchmark::DoNotOptimize(r.final_state);
    simulated += 200.0;
  }
  state.counters["realtime_x"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PaperScenario200s)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace hoverlink::sim
