// What the ground core needs from the config: the parsed sections it combines, and the
// "safety" section it owns.
#pragma once

#include <Eigen/Dense>

#include "common/config_reader.hpp"
#include "common/vehicle_params.hpp"
#include "control/config.hpp"
#include "estimation/config.hpp"
#include "ground/onboard_params.hpp"

namespace hoverlink::ground {

struct SafetyConfig {
  double mocap_timeout_s = 0.2;    // mocap older than this while flying: hold (issue: 200 ms)
  double mocap_hold_s = 1.0;       // hold this long for mocap to return, then the vehicle lands
  double arm_timeout_s = 3.0;      // the vehicle must report ARMED within this after arming
  double max_arm_tilt_rad = 0.25;  // refuse to arm a vehicle tilted more than this
  double touchdown_wait_s = 2.0;   // landing ramp done and no touchdown reported: stop motors
  // ... meanwhile the thrust is lowered from the hover thrust to this fraction of it.
  double touchdown_thrust_fraction = 0.5;
  double shutdown_timeout_s = 30.0;  // SIGTERM in flight: land, give up waiting after this
  // While holding without mocap, "level" is a PD on the vehicle's own IMU attitude from its
  // TELEMETRY (tau = -(kp angle + kd angle rate), rad/s^2), used while that telemetry is at
  // most hold_level_max_age_s old; without it the torques are zero. A torque of zero alone does
  // not level the vehicle: the paper's model has no attitude stiffness.
  double hold_level_kp = 16.0;  // 1/s^2 (natural frequency 4 rad/s)
  double hold_level_kd = 5.6;   // 1/s (damping ratio 0.7, before the onboard damping)
  double hold_level_max_age_s = 0.2;
  // The flying volume (world frame): goto targets outside are refused; leaving it lands.
  Eigen::Vector3d fence_min{-2.0, -2.0, -0.1};
  Eigen::Vector3d fence_max{2.0, 2.0, 2.0};
};

SafetyConfig parse_safety_config(ConfigReader& reader);

struct FlightConfig {
  VehicleParams vehicle;
  control::ControlConfig control;
  estimation::EstimatorConfig estimation;
  OnboardConfig onboard;
  SafetyConfig safety;
};

}  // namespace hoverlink::ground
