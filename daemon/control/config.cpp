#include "control/config.hpp"

namespace hoverlink::control {

const char* to_string(ControllerKind kind) {
  switch (kind) {
    case ControllerKind::oic:
      return "oic";
    case ControllerKind::lqr:
      return "lqr";
    case ControllerKind::pid:
      return "pid";
  }
  return "?";
}

SubsystemWeights default_weights(Subsystem s, Augmentation form) {
  // Position-integral form, model order [e, e', (angle, angle'), sigma].
  std::vector<double> q;
  double r = 1.0;
  switch (s) {
    case Subsystem::z:
      q = {50.0, 1.0, 1.0};  // paper Q_z = diag(50, 1, 1, 1): the second integral weight dropped
      r = 490.0;
      break;
    case Subsystem::psi:
      q = {18.0, 171.0, 0.1};  // paper Q_psi = diag(18, 171, 0.1, 1)
      r = 180.0;
      break;
    case Subsystem::x_theta:
      // Attitude pair at 7.5 rad/s, position pair at 1.5 rad/s, integrator at 0.37 rad/s
      // (README.md "Weights"): q_theta ~ w_a^4 R, q_x ~ q_theta w_p^4 / g^2, rounded.
      q = {6500.0, 650.0, 125000.0, 250.0, 900.0};
      r = 40.0;  // paper R_xtheta
      break;
    case Subsystem::y_phi: {
      // The same closed loop as x-theta: Q scaled by the paper's R ratio 31/40.
      r = 31.0;  // paper R_yphi
      for (const double v : {6500.0, 650.0, 125000.0, 250.0, 900.0}) {
        q.push_back(v * r / 40.0);
      }
      break;
    }
  }
  if (form == Augmentation::none) {
    q.pop_back();
  } else if (form == Augmentation::paper_literal) {
    // The literal form integrates every state: the paper's integral weights, i.e. the
    // position-integral weight and 1 for the others (the paper's trailing entries).
    const double sigma = q.back();
    q.pop_back();
    const std::size_t n = q.size();
    q.push_back(sigma);
    for (std::size_t i = 1; i < n; ++i) {
      q.push_back(1.0);
    }
  }
  return {q, r};
}

ControlConfig default_control_config() {
  ControlConfig c;
  for (const Subsystem s : kSubsystems) {
    c.weights[static_cast<std::size_t>(s)] = default_weights(s, c.form);
  }
  return c;
}

namespace {

PidAxisGains parse_gains(ConfigReader& parent, std::string_view key) {
  auto g = parent.child(key);
  PidAxisGains gains;
  gains.kp = g.number("kp", {0.0, 1e5});
  gains.ki = g.number("ki", {0.0, 1e5});
  gains.kd = g.number("kd", {0.0, 1e5});
  g.finish();
  return gains;
}

}  // namespace

ControlConfig parse_control_config(ConfigReader& section) {
  ControlConfig c;
  const std::string controller = section.choice_or("controller", "oic", {"oic", "lqr", "pid"});
  c.controller = controller == "oic"   ? ControllerKind::oic
                 : controller == "lqr" ? ControllerKind::lqr
                                       : ControllerKind::pid;
  // The serial line sets the real lower bound (app/config.cpp refuses a period whose COMMANDs
  // would fill it).
  c.period_s = section.number_or("period_s", c.period_s, {0.001, kMaxControlPeriodS, "s"});
  c.form = section.choice_or("form", "position_integral", {"position_integral", "paper_literal"}) ==
                   "position_integral"
               ? Augmentation::position_integral
               : Augmentation::paper_literal;
  c.velocity_feedforward = section.boolean_or("velocity_feedforward", c.velocity_feedforward);
  c.acceleration_feedforward =
      section.boolean_or("acceleration_feedforward", c.acceleration_feedforward);

  auto weights = section.child_or_empty("weights");
  for (const Subsystem s : kSubsystems) {
    SubsystemWeights defaults = default_weights(s, c.form);
    auto w = weights.child_or_empty(to_string(s));
    SubsystemWeights& out = c.weights[static_cast<std::size_t>(s)];
    out.q =
        w.numbers_or("q", defaults.q, static_cast<std::size_t>(state_count(s, c.form)), {0.0, 1e9});
    out.r = w.number_or("r", defaults.r, {1e-9, 1e9});
    w.finish();
  }
  weights.finish();

  auto limits = section.child_or_empty("limits");
  auto& l = c.limits;
  l.max_tilt_rad = limits.number_or("max_tilt_rad", l.max_tilt_rad, {0.02, 1.2, "rad"});
  l.tau_limit_rps2 = limits.number_or("tau_limit_rps2", l.tau_limit_rps2, {0.01, 200.0, "rad/s^2"});
  l.integral_limit_z_mps2 =
      limits.number_or("integral_limit_z_mps2", l.integral_limit_z_mps2, {0.0, 20.0, "m/s^2"});
  l.integral_limit_xy_mps2 =
      limits.number_or("integral_limit_xy_mps2", l.integral_limit_xy_mps2, {0.0, 20.0, "m/s^2"});
  l.yaw_tau_limit_rps2 =
      limits.number_or("yaw_tau_limit_rps2", l.yaw_tau_limit_rps2, {0.0, 200.0, "rad/s^2"});
  l.yaw_integral_limit_rps2 = limits.number_or("yaw_integral_limit_rps2", l.yaw_integral_limit_rps2,
                                               {0.0, 200.0, "rad/s^2"});
  l.conditional_integration =
      limits.boolean_or("conditional_integration", l.conditional_integration);
  limits.finish();

  auto pid = section.child_or_empty("pid");
  c.pid.tuning =
      pid.choice_or("tuning", "match_oic_bandwidth", {"match_oic_bandwidth", "manual"}) == "manual"
          ? PidTuningMode::manual
          : PidTuningMode::match_oic_bandwidth;
  if (c.pid.tuning == PidTuningMode::manual) {
    auto gains = pid.child("gains");
    c.pid.gains.z = parse_gains(gains, "z");
    c.pid.gains.x = parse_gains(gains, "x");
    c.pid.gains.y = parse_gains(gains, "y");
    c.pid.gains.theta = parse_gains(gains, "theta");
    c.pid.gains.phi = parse_gains(gains, "phi");
    gains.finish();
  } else if (pid.has("gains")) {
    throw pid.error_at("gains",
                       "gains are only read with \"tuning\": \"manual\" (with "
                       "\"match_oic_bandwidth\" they are computed from the OIC design)");
  }
  pid.finish();

  auto reference = section.child_or_empty("reference");
  auto& r = c.reference;
  r.hover_height_m = reference.number_or("hover_height_m", r.hover_height_m, {0.05, 5.0, "m"});
  r.climb_rate_mps = reference.number_or("climb_rate_mps", r.climb_rate_mps, {0.01, 3.0, "m/s"});
  r.descent_rate_mps =
      reference.number_or("descent_rate_mps", r.descent_rate_mps, {0.01, 3.0, "m/s"});
  r.horizontal_speed_mps =
      reference.number_or("horizontal_speed_mps", r.horizontal_speed_mps, {0.01, 5.0, "m/s"});
  r.max_accel_mps2 = reference.number_or("max_accel_mps2", r.max_accel_mps2, {0.05, 20.0, "m/s^2"});
  r.touchdown_margin_m =
      reference.number_or("touchdown_margin_m", r.touchdown_margin_m, {0.0, 0.5, "m"});
  r.yaw_rad =
      reference.number_or("yaw_rad", r.yaw_rad, {-3.14159265358979, 3.14159265358979, "rad"});
  reference.finish();

  section.finish();
  return c;
}

}  // namespace hoverlink::control
