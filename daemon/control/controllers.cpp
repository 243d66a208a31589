// OIC (LQR + position integral), plain LQR and the PID baseline behind the Controller
// interface. The laws are in README.md "Control laws"; every sign follows
// estimation/conventions.hpp (x'' = -g theta, y'' = +g phi).
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "control/controller.hpp"

namespace hoverlink::control {

VehicleState from_estimate(const estimation::StateEstimate& e) {
  VehicleState s;
  s.position = e.position;
  s.velocity = e.velocity;
  s.angles = e.angles;
  s.angle_rates = e.angle_rates;
  return s;
}

namespace {

constexpr std::size_t kX = 0;
constexpr std::size_t kY = 1;
constexpr std::size_t kZ = 2;

double sign(double v) {
  return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0);
}

struct Clamped {
  double value;
  int saturated;  // +1 at the upper limit, -1 at the lower, 0 inside
};

Clamped clamp_symmetric(double v, double limit) {
  if (v > limit) {
    return {limit, 1};
  }
  if (v < -limit) {
    return {-limit, -1};
  }
  return {v, 0};
}

// Errors and feed-forward of one step, horizontal parts in the heading frame.
struct Step {
  Eigen::Vector3d e_pos;  // W
  Eigen::Vector3d e_vel;  // W
  Eigen::Vector3d a_ref;  // W
  double c = 1.0;         // cos(psi)
  double s = 0.0;         // sin(psi)
  [[nodiscard]] Eigen::Vector2d to_heading(const Eigen::Vector2d& w) const {
    return {c * w.x() + s * w.y(), -s * w.x() + c * w.y()};
  }
  [[nodiscard]] Eigen::Vector2d to_world(const Eigen::Vector2d& h) const {
    return {c * h.x() - s * h.y(), s * h.x() + c * h.y()};
  }
};

bool state_finite(const VehicleState& st, const Reference& ref) {
  return st.position.allFinite() && st.velocity.allFinite() && st.angle_rates.allFinite() &&
         std::isfinite(st.angles.phi) && std::isfinite(st.angles.theta) &&
         std::isfinite(st.angles.psi) && ref.position.allFinite() && ref.velocity.allFinite() &&
         ref.acceleration.allFinite();
}

class ControllerBase : public Controller {
 public:
  ControllerBase(const ControlConfig& config, const ControlDesign& design,
                 const VehicleLimits& vehicle)
      : config_(config), design_(design), vehicle_(vehicle) {
    if (!(vehicle.mass_kg > 0.0) || !(vehicle.gravity > 0.0) ||
        !(vehicle.max_thrust_n > vehicle.min_thrust_n) || !(vehicle.min_thrust_n >= 0.0)) {
      throw std::invalid_argument(
          "controller: vehicle limits need mass > 0, gravity > 0, 0 <= min thrust < max thrust");
    }
  }

  void reset() override {
    sigma_.setZero();
    have_previous_ = false;
    reset_extra();
  }
  [[nodiscard]] Eigen::Vector3d integrators() const override { return sigma_; }

  ControlOutput step(double time_s, const VehicleState& st, const Reference& ref) final {
    ControlOutput out;
    Diagnostics& d = out.diagnostics;
    const double T = config_.period_s;
    double dt = T;
    if (have_previous_) {
      dt = std::isfinite(time_s - previous_time_)
               ? std::clamp(time_s - previous_time_, 0.0, 3.0 * T)
               : 0.0;
    }
    if (std::isfinite(time_s)) {
      previous_time_ = time_s;
      have_previous_ = true;
    }
    d.integrators = sigma_;
    if (!state_finite(st, ref)) {
      // Never pass a NaN on: minimum thrust, no torque, integrators held.
      d.input_invalid = true;
      out.command = {vehicle_.min_thrust_n, 0.0, 0.0};
      d.thrust.thrust_n = vehicle_.min_thrust_n;
      d.thrust.saturated_low = true;
      return out;
    }
    d.dt_s = dt;

    Step s;
    s.e_pos = st.position - ref.position;
    s.e_vel = st.velocity - (config_.velocity_feedforward ? ref.velocity : Eigen::Vector3d::Zero());
    s.a_ref = config_.acceleration_feedforward ? ref.acceleration : Eigen::Vector3d::Zero();
    s.c = std::cos(st.angles.psi);
    s.s = std::sin(st.angles.psi);
    d.position_error = s.e_pos;
    d.velocity_error = s.e_vel;
    compute(st, s, dt, out);
    d.integrators = sigma_;
    return out;
  }

 protected:
  virtual void compute(const VehicleState& st, const Step& s, double dt, ControlOutput& out) = 0;
  virtual void reset_extra() {}

  // Thrust through the exact linearization; torques clamped.
  void finish_command(double u1, double tau_phi, double tau_theta, const VehicleState& st,
                      ControlOutput& out, Clamped& phi, Clamped& theta) const {
    Diagnostics& d = out.diagnostics;
    d.u1 = u1;
    d.tau_phi_unclamped = tau_phi;
    d.tau_theta_unclamped = tau_theta;
    phi = clamp_symmetric(tau_phi, config_.limits.tau_limit_rps2);
    theta = clamp_symmetric(tau_theta, config_.limits.tau_limit_rps2);
    d.tau_phi_saturated = phi.saturated != 0;
    d.tau_theta_saturated = theta.saturated != 0;
    d.thrust = linearized_thrust(u1, st.angles, vehicle_, config_.limits.max_tilt_rad);
    out.command = {d.thrust.thrust_n, phi.value, theta.value};
  }

  // Conditional integration: the integrator may move unless the output it drives is saturated
  // and the move would push it further into saturation. Then the clamp.
  [[nodiscard]] double integrate(double sigma, double delta, double effect_on_output, int saturated,
                                 double limit, bool& frozen, bool& clamped) const {
    frozen = config_.limits.conditional_integration && saturated != 0 &&
             sign(effect_on_output) == static_cast<double>(saturated);
    const double next = frozen ? sigma : sigma + delta;
    clamped = std::abs(next) >= limit;
    return std::clamp(next, -limit, limit);
  }

  const ControlConfig config_;
  const ControlDesign design_;
  const VehicleLimits vehicle_;
  Eigen::Vector3d sigma_ = Eigen::Vector3d::Zero();  // x, y (W), z; m*s
  double previous_time_ = 0.0;
  bool have_previous_ = false;
};

// ---- OIC and plain LQR ----------------------------------------------------------------------

class StateFeedbackController final : public ControllerBase {
 public:
  StateFeedbackController(const ControlConfig& config, const ControlDesign& design,
                          const VehicleLimits& vehicle, bool integral)
      : ControllerBase(config, design, vehicle), integral_(integral) {
    const auto& set = integral ? design.oic : design.lqr;
    kz_ = set[static_cast<std::size_t>(Subsystem::z)].gain();
    kx_ = set[static_cast<std::size_t>(Subsystem::x_theta)].gain();
    ky_ = set[static_cast<std::size_t>(Subsystem::y_phi)].gain();
    const Eigen::Index n_plain = integral ? 1 : 0;
    if (kz_.size() != 2 + n_plain || kx_.size() != 4 + n_plain || ky_.size() != 4 + n_plain) {
      throw std::invalid_argument(integral ? "OIC controller needs the position_integral design"
                                           : "LQR controller needs the plain design");
    }
    if (!(kx_(2) > 0.0) || !(ky_(2) > 0.0)) {
      throw std::invalid_argument(
          "controller: the attitude gains of x_theta and y_phi must be positive (a stabilizing "
          "design has them positive)");
    }
  }
  [[nodiscard]] ControllerKind kind() const override {
    return integral_ ? ControllerKind::oic : ControllerKind::lqr;
  }

 protected:
  void compute(const VehicleState& st, const Step& s, double dt, ControlOutput& out) override {
    Diagnostics& d = out.diagnostics;
    const double g = design_.gravity;
    const double max_tilt = config_.limits.max_tilt_rad;
    const Eigen::Vector2d eh = s.to_heading(s.e_pos.head<2>());
    const Eigen::Vector2d evh = s.to_heading(s.e_vel.head<2>());
    const Eigen::Vector2d ah = s.to_heading(s.a_ref.head<2>());
    Eigen::Vector2d sh = s.to_heading(sigma_.head<2>());
    // Acceleration feed-forward as attitude targets: x'' = -g theta, y'' = g phi.
    const double theta_ff = clamp_symmetric(-ah.x() / g, max_tilt).value;
    const double phi_ff = clamp_symmetric(ah.y() / g, max_tilt).value;

    // The horizontal laws tau = -K xi, evaluated in the equivalent nested form
    //   angle_cmd = angle_ff - (k_e e + k_v e' + k_s sigma) / k_angle,   clamped to +-max_tilt
    //   tau       = -k_angle (angle - angle_cmd) - k_rate angle'
    // which is -K xi exactly while angle_cmd is inside the clamp, and bounds the tilt target
    // when it is not (a saturated linear law on this chain of four integrators can diverge).
    const double sx = integral_ ? sh.x() : 0.0;
    const double sy = integral_ ? sh.y() : 0.0;
    const double ks_x = integral_ ? kx_(4) : 0.0;
    const double ks_y = integral_ ? ky_(4) : 0.0;
    const Clamped theta_cmd = clamp_symmetric(
        theta_ff - (kx_(0) * eh.x() + kx_(1) * evh.x() + ks_x * sx) / kx_(2), max_tilt);
    const Clamped phi_cmd = clamp_symmetric(
        phi_ff - (ky_(0) * eh.y() + ky_(1) * evh.y() + ks_y * sy) / ky_(2), max_tilt);
    d.theta_ref = theta_cmd.value;
    d.phi_ref = phi_cmd.value;
    d.angle_ref_clamped = theta_cmd.saturated != 0 || phi_cmd.saturated != 0;
    const double tau_theta =
        -kx_(2) * (st.angles.theta - theta_cmd.value) - kx_(3) * st.angle_rates.y();
    const double tau_phi = -ky_(2) * (st.angles.phi - phi_cmd.value) - ky_(3) * st.angle_rates.x();
    Eigen::VectorXd xi_z(kz_.size());
    xi_z.head<2>() << s.e_pos.z(), s.e_vel.z();
    if (integral_) {
      xi_z(2) = sigma_.z();
    }
    const double u1 = s.a_ref.z() - kz_.dot(xi_z);
    Clamped phi{};
    Clamped theta{};
    finish_command(u1, tau_phi, tau_theta, st, out, phi, theta);
    if (!integral_) {
      return;
    }

    const auto& lim = design_.oic_sigma_limit;
    // z: sigma's effect on u1 is -k_sigma * delta.
    const int z_sat = d.thrust.saturated_high ? 1 : (d.thrust.saturated_low ? -1 : 0);
    const double dz = dt * s.e_pos.z();
    sigma_.z() =
        integrate(sigma_.z(), dz, -kz_(2) * dz, z_sat, lim[static_cast<std::size_t>(Subsystem::z)],
                  d.integration_frozen[kZ], d.integrator_clamped[kZ]);
    // x, y: delta moves angle_cmd by -k_s delta / k_angle and tau by -k_s delta (k_angle > 0);
    // saturated: the angle target at its clamp, else the torque.
    const double dx = dt * eh.x();
    sh.x() = integrate(sh.x(), dx, -kx_(4) * dx,
                       theta_cmd.saturated != 0 ? theta_cmd.saturated : theta.saturated,
                       lim[static_cast<std::size_t>(Subsystem::x_theta)], d.integration_frozen[kX],
                       d.integrator_clamped[kX]);
    const double dy = dt * eh.y();
    sh.y() = integrate(sh.y(), dy, -ky_(4) * dy,
                       phi_cmd.saturated != 0 ? phi_cmd.saturated : phi.saturated,
                       lim[static_cast<std::size_t>(Subsystem::y_phi)], d.integration_frozen[kY],
                       d.integrator_clamped[kY]);
    sigma_.head<2>() = s.to_world(sh);
  }

 private:
  bool integral_;
  Eigen::RowVectorXd kz_;
  Eigen::RowVectorXd kx_;
  Eigen::RowVectorXd ky_;
};

// ---- PID ------------------------------------------------------------------------------------

class PidController final : public ControllerBase {
 public:
  PidController(const ControlConfig& config, const ControlDesign& design,
                const VehicleLimits& vehicle)
      : ControllerBase(config, design, vehicle), gains_(design.pid.gains) {}
  [[nodiscard]] ControllerKind kind() const override { return ControllerKind::pid; }

 protected:
  void reset_extra() override { inner_sigma_.setZero(); }

  void compute(const VehicleState& st, const Step& s, double dt, ControlOutput& out) override {
    Diagnostics& d = out.diagnostics;
    const double g = design_.gravity;
    const double max_tilt = config_.limits.max_tilt_rad;
    const Eigen::Vector2d eh = s.to_heading(s.e_pos.head<2>());
    const Eigen::Vector2d evh = s.to_heading(s.e_vel.head<2>());
    const Eigen::Vector2d ah = s.to_heading(s.a_ref.head<2>());
    Eigen::Vector2d sh = s.to_heading(sigma_.head<2>());

    // Outer loops: acceleration commands, then attitude targets.
    const double a_x =
        ah.x() - (gains_.x.kp * eh.x() + gains_.x.kd * evh.x() + gains_.x.ki * sh.x());
    const double a_y =
        ah.y() - (gains_.y.kp * eh.y() + gains_.y.kd * evh.y() + gains_.y.ki * sh.y());
    const Clamped theta_ref = clamp_symmetric(-a_x / g, max_tilt);
    const Clamped phi_ref = clamp_symmetric(a_y / g, max_tilt);
    d.theta_ref = theta_ref.value;
    d.phi_ref = phi_ref.value;
    d.angle_ref_clamped = theta_ref.saturated != 0 || phi_ref.saturated != 0;
    // Inner loops.
    const double theta_err = st.angles.theta - theta_ref.value;
    const double phi_err = st.angles.phi - phi_ref.value;
    const double tau_theta = -(gains_.theta.kp * theta_err + gains_.theta.kd * st.angle_rates.y() +
                               gains_.theta.ki * inner_sigma_.x());
    const double tau_phi = -(gains_.phi.kp * phi_err + gains_.phi.kd * st.angle_rates.x() +
                             gains_.phi.ki * inner_sigma_.y());
    const double u1 = s.a_ref.z() - (gains_.z.kp * s.e_pos.z() + gains_.z.kd * s.e_vel.z() +
                                     gains_.z.ki * sigma_.z());
    Clamped phi{};
    Clamped theta{};
    finish_command(u1, tau_phi, tau_theta, st, out, phi, theta);

    const auto& lim = design_.pid_sigma_limit;
    const int z_sat = d.thrust.saturated_high ? 1 : (d.thrust.saturated_low ? -1 : 0);
    if (gains_.z.ki > 0.0) {
      const double dz = dt * s.e_pos.z();
      sigma_.z() = integrate(sigma_.z(), dz, -gains_.z.ki * dz, z_sat,
                             lim[static_cast<std::size_t>(Subsystem::z)], d.integration_frozen[kZ],
                             d.integrator_clamped[kZ]);
    }
    // x: delta moves a_x by -ki delta, theta_ref by +ki delta / g, tau_theta the same way
    // (kp_theta > 0). Saturated: the angle target at its clamp, or the torque.
    if (gains_.x.ki > 0.0) {
      const double dx = dt * eh.x();
      const int sat = theta_ref.saturated != 0 ? theta_ref.saturated : theta.saturated;
      sh.x() = integrate(sh.x(), dx, gains_.x.ki * dx, sat,
                         lim[static_cast<std::size_t>(Subsystem::x_theta)],
                         d.integration_frozen[kX], d.integrator_clamped[kX]);
    }
    // y: delta moves a_y by -ki delta, phi_ref by -ki delta / g, tau_phi the same way.
    if (gains_.y.ki > 0.0) {
      const double dy = dt * eh.y();
      const int sat = phi_ref.saturated != 0 ? phi_ref.saturated : phi.saturated;
      sh.y() = integrate(sh.y(), dy, -gains_.y.ki * dy, sat,
                         lim[static_cast<std::size_t>(Subsystem::y_phi)], d.integration_frozen[kY],
                         d.integrator_clamped[kY]);
    }
    sigma_.head<2>() = s.to_world(sh);
    // Attitude integrators (zero gain by default), limited to the torque range.
    bool frozen = false;
    bool clamped = false;
    if (gains_.theta.ki > 0.0) {
      const double delta = dt * theta_err;
      inner_sigma_.x() =
          integrate(inner_sigma_.x(), delta, -gains_.theta.ki * delta, theta.saturated,
                    config_.limits.tau_limit_rps2 / gains_.theta.ki, frozen, clamped);
    }
    if (gains_.phi.ki > 0.0) {
      const double delta = dt * phi_err;
      inner_sigma_.y() = integrate(inner_sigma_.y(), delta, -gains_.phi.ki * delta, phi.saturated,
                                   config_.limits.tau_limit_rps2 / gains_.phi.ki, frozen, clamped);
    }
  }

 private:
  PidGains gains_;
  Eigen::Vector2d inner_sigma_ = Eigen::Vector2d::Zero();  // theta, phi
};

}  // namespace

std::unique_ptr<Controller> make_controller(ControllerKind kind, const ControlConfig& config,
                                            const ControlDesign& design,
                                            const VehicleLimits& vehicle) {
  switch (kind) {
    case ControllerKind::oic:
      return std::make_unique<StateFeedbackController>(config, design, vehicle, true);
    case ControllerKind::lqr:
      return std::make_unique<StateFeedbackController>(config, design, vehicle, false);
    case ControllerKind::pid:
      return std::make_unique<PidController>(config, design, vehicle);
  }
  throw std::invalid_argument("make_controller: unknown controller kind");
}

std::unique_ptr<Controller> make_controller(const ControlConfig& config,
                                            const ControlDesign& design,
                                            const VehicleLimits& vehicle) {
  return make_controller(config.controller, config, design, vehicle);
}

}  // namespace hoverlink::control
