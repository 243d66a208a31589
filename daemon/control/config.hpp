// Configuration of the control module: the "control" section of the daemon config. Keys,
// defaults, units and the reasons for the default weights: daemon/control/README.md; the
// defaults below are what config/control.json spells out.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "common/config_reader.hpp"
#include "control/models.hpp"

namespace hoverlink::control {

enum class ControllerKind { oic, lqr, pid };
[[nodiscard]] const char* to_string(ControllerKind kind);

// LQR weights of one subsystem: Q = diag(q) over the subsystem's states (model order), R = r.
struct SubsystemWeights {
  std::vector<double> q;
  double r = 1.0;
};

// Paper weights for z and psi (redundant integral weights dropped, facts/control.md), and the
// project's choice for x-theta and y-phi (the paper lost them; README.md "Weights").
[[nodiscard]] SubsystemWeights default_weights(Subsystem s, Augmentation form);

struct LimitsConfig {
  double max_tilt_rad = 0.35;            // tilt used by the thrust linearization; PID angle refs
  double tau_limit_rps2 = 40.0;          // |tau_phi|, |tau_theta| sent to the vehicle
  double integral_limit_z_mps2 = 3.0;    // largest vertical acceleration the integrator may hold
  double integral_limit_xy_mps2 = 2.5;   // largest horizontal acceleration (g tan(tilt)) held
  double yaw_tau_limit_rps2 = 10.0;      // onboard yaw OIC: |tau_psi| (uploaded)
  double yaw_integral_limit_rps2 = 2.0;  // onboard yaw OIC: largest tau_psi the integrator holds
  bool conditional_integration = true;   // anti-windup: hold an integrator that would push a
                                         // saturated output further (false only for experiments)
};

struct PidAxisGains {
  double kp = 0.0;
  double ki = 0.0;
  double kd = 0.0;
};

struct PidGains {
  PidAxisGains z;      // u1 = -(kp e_z + ki sigma_z + kd e_zdot)            (m/s^2)
  PidAxisGains x;      // a_x = -(kp e_x + ki sigma_x + kd e_xdot); theta_ref = -a_x / g
  PidAxisGains y;      // a_y = -(kp e_y + ki sigma_y + kd e_ydot); phi_ref = a_y / g
  PidAxisGains theta;  // tau_theta = -(kp (theta - theta_ref) + ki sigma_theta + kd theta_dot)
  PidAxisGains phi;    // tau_phi = -(kp (phi - phi_ref) + ki sigma_phi + kd phi_dot)
};

enum class PidTuningMode { match_oic_bandwidth, manual };

// match_oic_bandwidth (README.md "PID baseline"): the attitude PD gets the natural frequency
// and damping of the OIC's attitude pole pair; the altitude and position PIDs a triple real
// pole chosen so that their position bandwidth equals the OIC's. manual: the gains below.
struct PidConfig {
  PidTuningMode tuning = PidTuningMode::match_oic_bandwidth;
  PidGains gains;  // used when tuning = manual
};

struct ReferenceConfig {
  double hover_height_m = 0.3;        // world z of the hover (paper: 0.3 m)
  double climb_rate_mps = 0.45;       // takeoff ramp (paper: "z_ref = 0.45 t", read as m/s)
  double descent_rate_mps = 0.2;      // landing ramp
  double horizontal_speed_mps = 0.5;  // goto
  double max_accel_mps2 = 1.0;        // every move starts and ends with this acceleration
  double touchdown_margin_m = 0.05;   // the landing ramp ends this far below the takeoff height
  double yaw_rad = 0.0;               // yaw reference (the paper: 0)
};

// The longest control period accepted: the vehicle runs the yaw OIC designed for this period and
// takes PSI_PERIOD_S up to 0.2 s (protocol/include/hoverlink/params.h; a test checks they agree).
inline constexpr double kMaxControlPeriodS = 0.2;

struct ControlConfig {
  ControllerKind controller = ControllerKind::oic;
  double period_s = 0.05;  // T (the paper: 50 ms); at most kMaxControlPeriodS
  Augmentation form = Augmentation::position_integral;
  bool velocity_feedforward = true;  // errors use zdot - zdot_ref (else zdot)
  bool acceleration_feedforward =
      true;  // u1 += z''_ref; theta_ref = -x''_ref/g; phi_ref = y''_ref/g
  std::array<SubsystemWeights, 4> weights{};  // indexed by Subsystem
  LimitsConfig limits;
  PidConfig pid;
  ReferenceConfig reference;

  [[nodiscard]] const SubsystemWeights& weights_of(Subsystem s) const {
    return weights[static_cast<std::size_t>(s)];
  }
};

[[nodiscard]] ControlConfig default_control_config();

// Reads the "control" object (every key optional; defaults above) and rejects unknown keys.
// Throws ConfigError naming the key path. Does not design anything: a paper_literal form parses
// (and is refused by design_controllers, with the solver's message).
[[nodiscard]] ControlConfig parse_control_config(ConfigReader& section);

}  // namespace hoverlink::control
