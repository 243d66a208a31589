// The estimator in the loop, before the simulator exists: the linear plant integrated at 1 kHz
// (commands held for T), mocap samples at 100 Hz with 0.5 mm / 0.2 deg noise and 10 ms of
// latency, the command applied 15 ms after the control step (link), a smooth gusty
// disturbance. Closed loop with the Kalman filter vs the plain finite difference vs the true
// state: the Kalman filter must give the better loop. Prints the table of
// daemon/estimation/README.md.
#include <cmath>
#include <cstdio>
#include <deque>
#include <random>

#include <gtest/gtest.h>

#include "control/controller.hpp"
#include "control/design.hpp"
#include "estimation/estimator.hpp"
#include "plant.hpp"

namespace hoverlink::control {
namespace {

using estimation::FilterKind;

struct LoopResult {
  double horizontal_rms_m = 0.0;  // per axis, x and y
  double vertical_rms_m = 0.0;
  double tau_rms = 0.0;       // rad/s^2, per axis (phi, theta)
  double tau_step_rms = 0.0;  // rms change between periods: actuator jitter
  double thrust_rms_n = 0.0;  // rms deviation from hover thrust
};

enum class Feedback { kalman, finite_difference, truth };

LoopResult fly(Feedback feedback, ControllerKind kind, std::uint64_t seed) {
  const ControlConfig config = default_control_config();
  VehicleLimits v;
  v.mass_kg = 0.5;
  v.min_thrust_n = 0.5;
  v.max_thrust_n = 8.3;
  const ControlDesign design = design_controllers(config, v.gravity);
  auto controller = make_controller(kind, config, design, v);
  estimation::EstimatorConfig ec;
  ec.filter =
      feedback == Feedback::finite_difference ? FilterKind::finite_difference : FilterKind::kalman;
  estimation::Estimator estimator(ec);

  std::mt19937_64 rng(seed);
  std::normal_distribution<double> position_noise(0.0, 0.0005);
  std::normal_distribution<double> attitude_noise(0.0, 0.2 * std::numbers::pi / 180.0);

  testing::LinearPlant plant;
  plant.p = {0.0, 0.0, 0.3};
  Reference ref;
  ref.position = plant.p;
  const double h = 0.001;      // plant step
  const int per_sample = 10;   // mocap every 10 ms
  const int per_control = 50;  // control every 50 ms
  const int latency = 10;      // mocap latency, steps
  const int link = 15;         // command applied 15 ms after the step
  Command applied{v.mass_kg * v.gravity, 0.0, 0.0};
  std::deque<std::pair<int, estimation::PoseSample>> in_flight;
  std::deque<std::pair<int, Command>> commands;
  double h_sum = 0.0;
  double v_sum = 0.0;
  double tau_sum = 0.0;
  double step_sum = 0.0;
  double thrust_sum = 0.0;
  long count = 0;
  Command previous = applied;
  const int steps = 80'000;  // 80 s
  for (int k = 0; k < steps; ++k) {
    const double t = k * h;
    if (k % per_sample == 0) {
      estimation::PoseSample s;
      s.time_s = t;
      s.position_m =
          plant.p + Eigen::Vector3d(position_noise(rng), position_noise(rng), position_noise(rng));
      const Eigen::Vector3d n(attitude_noise(rng), attitude_noise(rng), attitude_noise(rng));
      s.orientation = estimation::quaternion_from_angles({plant.phi, plant.theta, plant.psi}) *
                      Eigen::Quaterniond(Eigen::AngleAxisd(n.norm(), n.normalized()));
      in_flight.emplace_back(k + latency, s);
    }
    while (!in_flight.empty() && in_flight.front().first <= k) {
      estimator.push(in_flight.front().second);
      in_flight.pop_front();
    }
    if (k % per_control == 0 && k > 0) {
      const VehicleState state =
          feedback == Feedback::truth ? plant.state() : from_estimate(estimator.estimate(t));
      const Command c = controller->step(t, state, ref).command;
      commands.emplace_back(k + link, c);
      if (t > 10.0) {
        h_sum += (plant.p - ref.position).head<2>().squaredNorm();
        v_sum += (plant.p.z() - ref.position.z()) * (plant.p.z() - ref.position.z());
        tau_sum += c.tau_phi * c.tau_phi + c.tau_theta * c.tau_theta;
        step_sum += (c.tau_phi - previous.tau_phi) * (c.tau_phi - previous.tau_phi) +
                    (c.tau_theta - previous.tau_theta) * (c.tau_theta - previous.tau_theta);
        thrust_sum += (c.thrust_n - v.mass_kg * v.gravity) * (c.thrust_n - v.mass_kg * v.gravity);
        ++count;
      }
      previous = c;
    }
    while (!commands.empty() && commands.front().first <= k) {
      applied = commands.front().second;
      commands.pop_front();
    }
    // A smooth gusty disturbance (m/s^2): horizontal gusts, a little vertical thrust ripple.
    const Eigen::Vector3d d(0.2 * std::sin(0.37 * t) + 0.15 * std::sin(1.3 * t + 1.0),
                            0.15 * std::sin(0.51 * t + 2.0) + 0.1 * std::sin(1.7 * t),
                            0.05 * std::sin(0.63 * t + 0.5));
    plant.step(applied, v, h, d);
  }
  LoopResult r;
  r.horizontal_rms_m = std::sqrt(h_sum / (2.0 * static_cast<double>(count)));
  r.vertical_rms_m = std::sqrt(v_sum / static_cast<double>(count));
  r.tau_rms = std::sqrt(tau_sum / (2.0 * static_cast<double>(count)));
  r.tau_step_rms = std::sqrt(step_sum / (2.0 * static_cast<double>(count)));
  r.thrust_rms_n = std::sqrt(thrust_sum / static_cast<double>(count));
  return r;
}

TEST(EstimatorInTheLoop, KalmanGivesTheBetterLoop) {
  for (const ControllerKind kind : {ControllerKind::oic, ControllerKind::pid}) {
    const LoopResult truth = fly(Feedback::truth, kind, 7);
    const LoopResult kf = fly(Feedback::kalman, kind, 7);
    const LoopResult fd = fly(Feedback::finite_difference, kind, 7);
    auto row = [&](const char* name, const LoopResult& r) {
      std::printf("| %-4s | %-17s | %8.2f | %8.2f | %8.3f | %8.3f | %8.4f |\n", to_string(kind),
                  name, r.horizontal_rms_m * 1000.0, r.vertical_rms_m * 1000.0, r.tau_rms,
                  r.tau_step_rms, r.thrust_rms_n);
    };
    std::printf(
        "| ctrl | feedback          | x,y mm   | z mm     | tau rms  | dtau rms | thrust N |\n");
    row("true state", truth);
    row("kalman", kf);
    row("finite_difference", fd);
    // The Kalman loop tracks at least as well and drives the actuators far more quietly.
    EXPECT_LE(kf.horizontal_rms_m, 1.02 * fd.horizontal_rms_m) << to_string(kind);
    EXPECT_LE(kf.vertical_rms_m, 1.02 * fd.vertical_rms_m) << to_string(kind);
    EXPECT_LT(kf.tau_step_rms, 0.5 * fd.tau_step_rms) << to_string(kind);
    EXPECT_LT(kf.thrust_rms_n, fd.thrust_rms_n) << to_string(kind);
    // And it is close to flying on the true state.
    EXPECT_LT(kf.horizontal_rms_m, 1.1 * truth.horizontal_rms_m + 0.001) << to_string(kind);
    EXPECT_LT(kf.vertical_rms_m, 1.1 * truth.vertical_rms_m + 0.001) << to_string(kind);
  }
}

}  // namespace
}  // namespace hoverlink::control
