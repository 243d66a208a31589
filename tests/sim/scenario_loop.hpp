// The paper's 200 s crosswind scenario with the whole simulated loop: world (plant, wind,
// Dryden turbulence), IMU at 200 Hz, mocap at 100 Hz, link traffic both ways (a 40-byte
// command frame at 20 Hz up, a 30-byte telemetry frame at 10 Hz down) and the stand-in
// controller at 200 Hz. Shared by the scenario test and the benchmark.
#pragma once

#include <cmath>
#include <vector>

#include "sim/link_model.hpp"
#include "sim/sensors.hpp"
#include "sim/world.hpp"
#include "standin_controller.hpp"

namespace hoverlink::sim::testing {

struct ScenarioResult {
  PlantState final_state;
  std::uint64_t steps = 0;
  std::uint64_t imu_samples = 0;
  std::uint64_t mocap_frames = 0;
  std::uint64_t uplink_bytes = 0;
  std::uint64_t downlink_bytes = 0;
  double mean_theta_in_wind = 0;  // paper pitch, 60..150 s
  double max_abs_x_in_wind = 0;   // 60..150 s
  double mean_z_before_wind = 0;  // 20..50 s, above the resting height
  double rest_height = 0;
};

inline ScenarioResult run_paper_scenario(const VehicleParams& v, const SimConfig& c,
                                         double duration) {
  World world(v, c);
  ImuModel imu(c.imu, c.seed);
  MocapModel mocap(c.mocap, v, c.seed);
  LinkModel link(c.link, c.seed);
  StandinController ctrl(v, world.plant());
  ScenarioResult r;
  r.rest_height = world.state().position_m.z();
  std::vector<TimedByte> up, down;
  std::vector<std::uint8_t> command(40, 0x55), telemetry(30, 0xAA);
  const double dt = world.step_s();
  int n_theta = 0, n_z = 0;
  const auto steps = static_cast<std::uint64_t>(std::llround(duration / dt));
  imu.capture(world.state(), world.outputs());  // the sample at t = 0
  ++r.imu_samples;
  for (std::uint64_t k = 0; k < steps; ++k) {
    const double t = world.time();
    if (k % 5 == 0) {
      world.set_pwm(ctrl.update(world.state(), paper_reference(t, r.rest_height), 5 * dt));
    }
    if (k % 50 == 0) link.uplink().write(t, command);
    if (k % 100 == 0) link.downlink().write(t, telemetry);
    world.step();
    if (imu.due(world.time())) {
      imu.capture(world.state(), world.outputs());
      ++r.imu_samples;
    }
    mocap.observe(world.previous_state(), world.state());
    while (mocap.pop(world.time())) ++r.mocap_frames;
    link.uplink().advance_to(world.time(), up);
    link.downlink().advance_to(world.time(), down);
    r.uplink_bytes += up.size();
    r.downlink_bytes += down.size();
    up.clear();
    down.clear();
    const double tn = world.time();
    const auto& s = world.state();
    if (tn >= 60.0 && tn < 150.0) {
      r.mean_theta_in_wind += estimation::angles_from_quaternion(s.attitude).theta;
      r.max_abs_x_in_wind = std::max(r.max_abs_x_in_wind, std::abs(s.position_m.x()));
      ++n_theta;
    }
    if (tn >= 20.0 && tn < 50.0) {
      r.mean_z_before_wind += s.position_m.z() - r.rest_height;
      ++n_z;
    }
  }
  r.mean_theta_in_wind /= std::max(n_theta, 1);
  r.mean_z_before_wind /= std::max(n_z, 1);
  r.final_state = world.state();
  r.steps = steps;
  return r;
}

}  // namespace hoverlink::sim::testing
