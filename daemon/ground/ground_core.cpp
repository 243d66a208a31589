#include "ground/ground_core.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "control/gains_report.hpp"
#include "hoverlink/protocol.hpp"

namespace hoverlink::ground {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Time constant of the hover-thrust estimate used while holding without mocap.
constexpr double kHoverThrustTauS = 1.0;

std::string vehicle_reason_of(const link::LinkHealth& link) {
  return link.telemetry ? protocol::vehicle_reason_name(link.telemetry->reason) : "no telemetry";
}

nlohmann::json vector_json(const Eigen::Vector3d& v) {
  return {v.x(), v.y(), v.z()};
}

OperatorResult refuse(std::string why) {
  return {false, std::move(why)};
}
OperatorResult accept(std::string what) {
  return {true, std::move(what)};
}

control::VehicleLimits limits_of(const VehicleParams& vehicle) {
  const ThrustCurve curve = thrust_curve(vehicle);
  control::VehicleLimits limits;
  limits.mass_kg = vehicle.mass_kg;
  limits.gravity = vehicle.gravity_m_s2;
  limits.min_thrust_n = 4.0 * curve.min_thrust_N();  // all four motors at idle
  limits.max_thrust_n = 4.0 * curve.max_thrust_N();
  return limits;
}

}  // namespace

const char* to_string(Mode mode) {
  switch (mode) {
    case Mode::disarmed:
      return "disarmed";
    case Mode::arming:
      return "arming";
    case Mode::armed:
      return "armed";
    case Mode::flying:
      return "flying";
    case Mode::mocap_hold:
      return "mocap_hold";
    case Mode::failsafe_landing:
      return "failsafe_landing";
    case Mode::landed:
      return "landed";
    case Mode::killed:
      return "killed";
  }
  return "?";
}

GroundCore::GroundCore(FlightConfig config)
    : config_(std::move(config)),
      design_(control::design_controllers(config_.control, config_.vehicle.gravity_m_s2)),
      limits_(limits_of(config_.vehicle)),
      controller_(control::make_controller(config_.control, design_, limits_)),
      reference_(config_.control.reference),
      estimator_(config_.estimation),
      onboard_params_(build_onboard_params(config_.onboard, config_.vehicle, design_.yaw)),
      next_boundary_s_(-std::numeric_limits<double>::infinity()),
      hover_thrust_n_(config_.vehicle.weight_N()) {
  row_.assign(log_columns().size(), kNaN);
}

void GroundCore::set_mode(Mode mode, const std::string& why) {
  if (mode == mode_) {
    return;
  }
  events_.push_back(fmt::format("{} -> {}: {}", to_string(mode_), to_string(mode), why));
  mode_ = mode;
}

std::vector<std::string> GroundCore::drain_events() {
  std::vector<std::string> out;
  out.swap(events_);
  return out;
}

bool GroundCore::on_pose(const estimation::PoseSample& sample, double now_s) {
  estimator_.push(sample);
  return now_s >= next_boundary_s_ && !std::isinf(now_s);
}

bool GroundCore::step_overdue(double now_s) const {
  return now_s >= next_boundary_s_ + 0.5 * config_.control.period_s;
}

bool GroundCore::mocap_ok(double now_s) const {
  const auto health = estimator_.health(now_s);
  return health.initialised && health.sample_age_s <= config_.safety.mocap_timeout_s;
}

bool GroundCore::inside_fence(const Eigen::Vector3d& p) const {
  return (p.array() >= config_.safety.fence_min.array()).all() &&
         (p.array() <= config_.safety.fence_max.array()).all();
}

control::FlightPhase GroundCore::phase(double now_s) const {
  return reference_.phase(now_s);
}

protocol::Command GroundCore::flying_command(double now_s,
                                             const estimation::StateEstimate& estimate) {
  last_reference_ = reference_.sample(now_s);
  last_output_ = controller_->step(now_s, control::from_estimate(estimate), last_reference_);
  const auto phase_now = reference_.phase(now_s);
  const bool landing =
      phase_now == control::FlightPhase::landing || phase_now == control::FlightPhase::landed;
  const double alpha = std::min(1.0, config_.control.period_s / kHoverThrustTauS);
  hover_thrust_n_ += alpha * (last_output_.command.thrust_n - hover_thrust_n_);
  protocol::Command command{};
  command.thrust_n = static_cast<float>(last_output_.command.thrust_n);
  command.tau_phi = static_cast<float>(last_output_.command.tau_phi);
  command.tau_theta = static_cast<float>(last_output_.command.tau_theta);
  command.flags = static_cast<std::uint8_t>(HL_CMD_FLAG_ARM | (landing ? HL_CMD_FLAG_LAND : 0));
  return command;
}

void GroundCore::level_on_imu(double now_s, const link::LinkHealth& link,
                              protocol::Command& command) const {
  // Without a fresh mocap attitude, "level" is a PD on the vehicle's own IMU attitude from its
  // TELEMETRY: zero torque alone leaves whatever rate the vehicle had (no attitude stiffness in
  // the paper's model). Without fresh telemetry the torques stay zero.
  if (!link.telemetry || now_s - link.telemetry_time_s > config_.safety.hold_level_max_age_s) {
    return;
  }
  const auto& t = *link.telemetry;
  const estimation::PaperAngles imu{t.roll, t.pitch, t.yaw};
  const Eigen::Vector3d rates =
      estimation::angle_rates_from_body_rates(imu, Eigen::Vector3d(t.rate_p, t.rate_q, t.rate_r));
  const double limit = config_.control.limits.tau_limit_rps2;
  const auto& sf = config_.safety;
  command.tau_phi = static_cast<float>(
      std::clamp(-(sf.hold_level_kp * imu.phi + sf.hold_level_kd * rates.x()), -limit, limit));
  command.tau_theta = static_cast<float>(
      std::clamp(-(sf.hold_level_kp * imu.theta + sf.hold_level_kd * rates.y()), -limit, limit));
}

StepResult GroundCore::step(double now_s, const link::LinkHealth& link) {
  const double period = config_.control.period_s;
  next_boundary_s_ = (std::floor(now_s / period) + 1.0) * period;

  const auto estimate = estimator_.estimate(now_s);
  const auto health = estimator_.health(now_s);
  const bool mocap = mocap_ok(now_s);
  const auto vehicle = link.vehicle_state;
  const bool vehicle_is = vehicle.has_value();
  auto vstate_is = [&](std::uint8_t s) { return vehicle_is && *vehicle == s; };

  StepResult result;
  result.state_age_s = health.initialised ? health.sample_age_s : kNaN;
  protocol::Command zero{};

  switch (mode_) {
    case Mode::disarmed:
      result.command = zero;
      break;
    case Mode::arming:
      result.command = zero;
      result.command->flags = HL_CMD_FLAG_ARM;
      if (vstate_is(HL_SHIM_ARMED) || vstate_is(HL_SHIM_FLYING)) {
        set_mode(Mode::armed, "the vehicle reports ARMED");
      } else if (now_s - mode_since_s_ > config_.safety.arm_timeout_s) {
        set_mode(Mode::disarmed,
                 fmt::format("arming refused: the vehicle did not report ARMED within {} s "
                             "(its state: {}, reason: {})",
                             config_.safety.arm_timeout_s,
                             vehicle_is ? protocol::vehicle_state_name(*vehicle) : "unknown",
                             vehicle_reason_of(link)));
        result.command->flags = 0;
      }
      break;
    case Mode::armed:
      result.command = zero;
      result.command->flags = HL_CMD_FLAG_ARM;
      if (vstate_is(HL_SHIM_DISARMED)) {
        set_mode(Mode::disarmed,
                 "the vehicle disarmed itself (reason: " + vehicle_reason_of(link) + ")");
        result.command->flags = 0;
      }
      break;
    case Mode::flying:
    case Mode::mocap_hold:
      if (vstate_is(HL_SHIM_FAILSAFE)) {
        set_mode(Mode::failsafe_landing,
                 "the vehicle is in failsafe (reason: " + vehicle_reason_of(link) +
                     "): it lands by itself; re-arm needed after");
        break;
      }
      if (vstate_is(HL_SHIM_LANDED) || vstate_is(HL_SHIM_DISARMED)) {
        set_mode(vstate_is(HL_SHIM_LANDED) ? Mode::landed : Mode::disarmed,
                 "the vehicle reports " + std::string(protocol::vehicle_state_name(*vehicle)) +
                     " (reason: " + vehicle_reason_of(link) + ")");
        result.command = zero;
        break;
      }
      if (mode_ == Mode::flying && !mocap) {
        set_mode(Mode::mocap_hold,
                 fmt::format("mocap lost ({} s without a valid sample): holding thrust, level",
                             health.initialised ? health.sample_age_s : -1.0));
        mode_since_s_ = now_s;
      } else if (mode_ == Mode::mocap_hold && mocap) {
        set_mode(Mode::flying, "mocap is back");
        mode_since_s_ = now_s;
      }
      if (mode_ == Mode::mocap_hold) {
        if (now_s - mode_since_s_ > config_.safety.mocap_hold_s) {
          set_mode(Mode::failsafe_landing,
                   fmt::format("mocap lost for more than {} s: commands stopped, the "
                               "vehicle's failsafe levels and lands it",
                               config_.safety.mocap_hold_s));
          // The last COMMAND is what the vehicle holds until its link timeout: no torque in it.
          protocol::Command last{};
          last.thrust_n = static_cast<float>(hover_thrust_n_);
          last.flags = HL_CMD_FLAG_ARM;
          result.command = last;
          break;
        }
        protocol::Command hold{};
        hold.thrust_n = static_cast<float>(hover_thrust_n_);
        hold.flags = HL_CMD_FLAG_ARM;
        level_on_imu(now_s, link, hold);
        result.command = hold;
        break;
      }
      result.command = flying_command(now_s, estimate);
      result.controller_ran = true;
      if (health.sample_age_s > config_.estimation.max_prediction_s) {
        // The estimate stopped following the vehicle (no sample within the prediction horizon):
        // torques from it would be constant and blind; level on the vehicle's IMU instead.
        result.command->tau_phi = 0.0f;
        result.command->tau_theta = 0.0f;
        level_on_imu(now_s, link, *result.command);
      }
      if (!inside_fence(estimate.position) &&
          reference_.phase(now_s) != control::FlightPhase::landing &&
          reference_.phase(now_s) != control::FlightPhase::landed) {
        reference_.land(now_s);
        events_.push_back(fmt::format("left the fence at ({:.2f}, {:.2f}, {:.2f}) m: landing",
                                      estimate.position.x(), estimate.position.y(),
                                      estimate.position.z()));
      }
      if (reference_.phase(now_s) == control::FlightPhase::landed) {
        if (landed_ramp_since_s_ < 0) {
          landed_ramp_since_s_ = now_s;
        }
        // The ramp has ended but no touchdown is reported: the vehicle may still hang a little
        // above the floor (a slow altitude loop lags the ramp) or rest on it with nearly the
        // hover thrust, which the vehicle cannot tell from flight. Lower the thrust from the
        // hover thrust to touchdown_thrust_fraction of it over touchdown_wait_s: it settles on
        // the floor and the floor carries enough of the weight for the touchdown detection.
        const double f =
            std::clamp((now_s - landed_ramp_since_s_) / config_.safety.touchdown_wait_s, 0.0, 1.0);
        const double cap =
            hover_thrust_n_ * (1.0 - f * (1.0 - config_.safety.touchdown_thrust_fraction));
        result.command->thrust_n = std::min(result.command->thrust_n, static_cast<float>(cap));
        if (now_s - landed_ramp_since_s_ > config_.safety.touchdown_wait_s) {
          set_mode(Mode::landed, fmt::format("landing ramp ended {} s ago and the vehicle did "
                                             "not report touchdown: motors stopped",
                                             config_.safety.touchdown_wait_s));
          result.command = zero;
        }
      }
      break;
    case Mode::failsafe_landing:
      if (vstate_is(HL_SHIM_LANDED) || vstate_is(HL_SHIM_DISARMED)) {
        set_mode(vstate_is(HL_SHIM_LANDED) ? Mode::landed : Mode::disarmed,
                 "the vehicle reports " + std::string(protocol::vehicle_state_name(*vehicle)));
        result.command = zero;
      }
      break;  // no COMMAND: the vehicle's failsafe is landing it
    case Mode::landed:
      result.command = zero;  // ARM dropped: the vehicle goes from LANDED to DISARMED
      if (vstate_is(HL_SHIM_DISARMED)) {
        set_mode(Mode::disarmed, "the vehicle disarmed after landing");
      }
      break;
    case Mode::killed:
      result.command = zero;
      result.command->flags = HL_CMD_FLAG_KILL;
      result.kill = true;
      break;
  }
  vehicle_state_ = vehicle;
  if (result.command) {
    last_command_ = *result.command;
  }
  fill_row(now_s, estimate, link, result);
  return result;
}

OperatorResult GroundCore::arm(double now_s, const link::LinkHealth& link) {
  if (mode_ != Mode::disarmed) {
    return refuse(
        fmt::format("arm refused: the ground station is {} (arm from disarmed)", to_string(mode_)));
  }
  const auto health = estimator_.health(now_s);
  if (!mocap_ok(now_s)) {
    return refuse(health.initialised
                      ? fmt::format("arm refused: no fresh mocap (last valid sample {:.2f} s "
                                    "ago; limit {} s)",
                                    health.sample_age_s, config_.safety.mocap_timeout_s)
                      : "arm refused: no valid mocap sample yet (is Motive streaming the rigid "
                        "body named in mocap.rigid_body?)");
  }
  if (!link.alive) {
    return refuse(link.in_session
                      ? fmt::format("arm refused: the link is down (nothing heard from the "
                                    "vehicle for {:.1f} s)",
                                    link.downlink_age_s)
                      : "arm refused: no link session with the vehicle yet (is it powered, is "
                        "the serial port right, do the keys match?)");
  }
  if (!link.params.applied) {
    return refuse(link.params.refused ? "arm refused: " + link.params.refusal
                                      : "arm refused: the onboard parameters are not "
                                        "acknowledged yet");
  }
  if (!link.vehicle_state ||
      (*link.vehicle_state != HL_SHIM_DISARMED && *link.vehicle_state != HL_SHIM_LANDED)) {
    return refuse(fmt::format(
        "arm refused: the vehicle is {} (it must be DISARMED)",
        link.vehicle_state ? protocol::vehicle_state_name(*link.vehicle_state) : "unknown"));
  }
  const auto estimate = estimator_.estimate(now_s);
  const double tilt = std::max(std::abs(estimate.angles.phi), std::abs(estimate.angles.theta));
  if (tilt > config_.safety.max_arm_tilt_rad) {
    return refuse(fmt::format("arm refused: the vehicle is tilted {:.1f} deg (limit {:.1f} deg)",
                              tilt * 180.0 / M_PI, config_.safety.max_arm_tilt_rad * 180.0 / M_PI));
  }
  if (!inside_fence(estimate.position)) {
    return refuse("arm refused: the vehicle is outside the safety fence");
  }
  controller_->reset();  // integrators reset on arming
  reference_.hold(now_s, estimate.position);
  landed_ramp_since_s_ = -1.0;
  mode_since_s_ = now_s;
  set_mode(Mode::arming, "operator: arm");
  return accept("arming");
}

OperatorResult GroundCore::takeoff(double now_s) {
  if (mode_ != Mode::armed) {
    return refuse(
        fmt::format("takeoff refused: the ground station is {} (arm first, and wait "
                    "for armed)",
                    to_string(mode_)));
  }
  if (!mocap_ok(now_s)) {
    return refuse("takeoff refused: no fresh mocap");
  }
  const auto estimate = estimator_.estimate(now_s);
  controller_->reset();
  reference_.takeoff(now_s, estimate.position);
  hover_thrust_n_ = config_.vehicle.weight_N();
  landed_ramp_since_s_ = -1.0;
  mode_since_s_ = now_s;
  set_mode(Mode::flying,
           fmt::format("operator: takeoff to {} m", reference_.config().hover_height_m));
  return accept("taking off");
}

OperatorResult GroundCore::land(double now_s) {
  switch (mode_) {
    case Mode::flying: {
      const auto phase_now = reference_.phase(now_s);
      if (phase_now == control::FlightPhase::landing || phase_now == control::FlightPhase::landed) {
        return accept("already landing");
      }
      reference_.land(now_s);
      events_.push_back("operator: land");
      return accept("landing");
    }
    case Mode::mocap_hold:
      set_mode(Mode::failsafe_landing,
               "operator: land without mocap: the vehicle's failsafe lands it");
      return accept("landing by the vehicle's failsafe (no mocap)");
    case Mode::arming:
    case Mode::armed:
      set_mode(Mode::disarmed, "operator: land on the ground = disarm");
      return accept("disarmed (was on the ground)");
    case Mode::failsafe_landing:
      return accept("already landing (vehicle failsafe)");
    default:
      return refuse(
          fmt::format("land refused: not flying (the ground station is {})", to_string(mode_)));
  }
}

OperatorResult GroundCore::disarm(double now_s) {
  (void)now_s;
  switch (mode_) {
    case Mode::flying:
    case Mode::mocap_hold:
    case Mode::failsafe_landing:
      return refuse(
          "disarm refused: the vehicle is in the air; land first, or kill to stop the "
          "motors at once");
    case Mode::disarmed:
      return accept("already disarmed");
    default:
      set_mode(Mode::disarmed, "operator: disarm");
      return accept("disarmed");
  }
}

OperatorResult GroundCore::go_to(double now_s, const Eigen::Vector3d& target) {
  if (mode_ != Mode::flying) {
    return refuse(
        fmt::format("goto refused: not flying (the ground station is {})", to_string(mode_)));
  }
  const auto phase_now = reference_.phase(now_s);
  if (phase_now == control::FlightPhase::landing || phase_now == control::FlightPhase::landed) {
    return refuse("goto refused: landing in progress");
  }
  if (!target.allFinite() || !inside_fence(target)) {
    return refuse(fmt::format(
        "goto refused: ({:.2f}, {:.2f}, {:.2f}) m is outside the safety "
        "fence [{:.2f}, {:.2f}] x [{:.2f}, {:.2f}] x [{:.2f}, {:.2f}] m",
        target.x(), target.y(), target.z(), config_.safety.fence_min.x(),
        config_.safety.fence_max.x(), config_.safety.fence_min.y(), config_.safety.fence_max.y(),
        config_.safety.fence_min.z(), config_.safety.fence_max.z()));
  }
  if (target.z() < reference_.ground_height() + 0.05) {
    return refuse("goto refused: the target is on or below the ground; use land");
  }
  reference_.go_to(now_s, target);
  events_.push_back(
      fmt::format("operator: goto ({:.2f}, {:.2f}, {:.2f}) m", target.x(), target.y(), target.z()));
  return accept("going");
}

StepResult GroundCore::kill(double now_s) {
  (void)now_s;
  set_mode(Mode::killed, "operator: KILL (motors off)");
  StepResult result;
  protocol::Command command{};
  command.flags = HL_CMD_FLAG_KILL;
  result.command = command;
  result.kill = true;
  last_command_ = command;
  return result;
}

OperatorResult GroundCore::request_shutdown(double now_s) {
  shutdown_requested_ = true;
  if (mode_ == Mode::flying) {
    return land(now_s);
  }
  if (mode_ == Mode::mocap_hold) {
    return land(now_s);
  }
  if (mode_ == Mode::arming || mode_ == Mode::armed) {
    set_mode(Mode::disarmed, "shutdown: disarm");
  }
  return accept("shutting down");
}

bool GroundCore::shutdown_complete(double now_s) const {
  (void)now_s;
  return shutdown_requested_ &&
         (mode_ == Mode::disarmed || mode_ == Mode::killed || mode_ == Mode::landed);
}

const std::vector<std::string>& GroundCore::log_columns() {
  static const std::vector<std::string> kColumns = {"t_s",
                                                    "mode",
                                                    "phase",
                                                    "state_age_s",
                                                    "x_ref_m",
                                                    "y_ref_m",
                                                    "z_ref_m",
                                                    "vx_ref_mps",
                                                    "vy_ref_mps",
                                                    "vz_ref_mps",
                                                    "x_m",
                                                    "y_m",
                                                    "z_m",
                                                    "vx_mps",
                                                    "vy_mps",
                                                    "vz_mps",
                                                    "phi_rad",
                                                    "theta_rad",
                                                    "psi_rad",
                                                    "phi_rate_rps",
                                                    "theta_rate_rps",
                                                    "psi_rate_rps",
                                                    "ex_m",
                                                    "ey_m",
                                                    "ez_m",
                                                    "sigma_x_ms",
                                                    "sigma_y_ms",
                                                    "sigma_z_ms",
                                                    "u_n",
                                                    "tau_phi_rps2",
                                                    "tau_theta_rps2",
                                                    "cmd_flags",
                                                    "controller_ran",
                                                    "thrust_saturated",
                                                    "tau_saturated",
                                                    "imu_phi_rad",
                                                    "imu_theta_rad",
                                                    "imu_psi_rad",
                                                    "imu_p_rps",
                                                    "imu_q_rps",
                                                    "imu_r_rps",
                                                    "pwm0_us",
                                                    "pwm1_us",
                                                    "pwm2_us",
                                                    "pwm3_us",
                                                    "battery_v",
                                                    "vehicle_state",
                                                    "vehicle_reason",
                                                    "link_alive",
                                                    "rtt_s",
                                                    "uplink_loss",
                                                    "downlink_loss",
                                                    "mocap_rejected",
                                                    "mocap_rate_hz"};
  return kColumns;
}

void GroundCore::fill_row(double now_s, const estimation::StateEstimate& e,
                          const link::LinkHealth& link, const StepResult& result) {
  const auto health = estimator_.health(now_s);
  const auto& ref = last_reference_;
  const auto& d = last_output_.diagnostics;
  const bool ran = result.controller_ran;
  auto value_if = [&](bool valid, double v) { return valid ? v : kNaN; };
  const auto& t = link.telemetry;
  const bool tm = t.has_value();
  const auto cmd = result.command.value_or(protocol::Command{});
  row_ = {now_s,
          static_cast<double>(mode_),
          static_cast<double>(reference_.phase(now_s)),
          result.state_age_s,
          ref.position.x(),
          ref.position.y(),
          ref.position.z(),
          ref.velocity.x(),
          ref.velocity.y(),
          ref.velocity.z(),
          value_if(e.initialised, e.position.x()),
          value_if(e.initialised, e.position.y()),
          value_if(e.initialised, e.position.z()),
          value_if(e.initialised, e.velocity.x()),
          value_if(e.initialised, e.velocity.y()),
          value_if(e.initialised, e.velocity.z()),
          value_if(e.initialised, e.angles.phi),
          value_if(e.initialised, e.angles.theta),
          value_if(e.initialised, e.angles.psi),
          value_if(e.initialised, e.angle_rates.x()),
          value_if(e.initialised, e.angle_rates.y()),
          value_if(e.initialised, e.angle_rates.z()),
          value_if(ran, d.position_error.x()),
          value_if(ran, d.position_error.y()),
          value_if(ran, d.position_error.z()),
          value_if(ran, d.integrators.x()),
          value_if(ran, d.integrators.y()),
          value_if(ran, d.integrators.z()),
          value_if(result.command.has_value(), cmd.thrust_n),
          value_if(result.command.has_value(), cmd.tau_phi),
          value_if(result.command.has_value(), cmd.tau_theta),
          value_if(result.command.has_value(), cmd.flags),
          ran ? 1.0 : 0.0,
          value_if(ran, (d.thrust.saturated_high || d.thrust.saturated_low) ? 1.0 : 0.0),
          value_if(ran, (d.tau_phi_saturated || d.tau_theta_saturated) ? 1.0 : 0.0),
          value_if(tm, tm ? t->roll : 0.0),
          value_if(tm, tm ? t->pitch : 0.0),
          value_if(tm, tm ? t->yaw : 0.0),
          value_if(tm, tm ? t->rate_p : 0.0),
          value_if(tm, tm ? t->rate_q : 0.0),
          value_if(tm, tm ? t->rate_r : 0.0),
          value_if(tm, tm ? t->pwm_us[0] : 0.0),
          value_if(tm, tm ? t->pwm_us[1] : 0.0),
          value_if(tm, tm ? t->pwm_us[2] : 0.0),
          value_if(tm, tm ? t->pwm_us[3] : 0.0),
          value_if(tm, tm ? t->battery_v : 0.0),
          value_if(tm, tm ? t->state : 0.0),
          value_if(tm, tm ? t->reason : 0.0),
          link.alive ? 1.0 : 0.0,
          value_if(link.rtt.samples > 0, link.rtt.last_s),
          link.uplink_loss,
          link.downlink_loss,
          static_cast<double>(health.rejected_total()),
          health.rate_hz};
}

nlohmann::json GroundCore::log_sidecar() const {
  nlohmann::json modes = nlohmann::json::object();
  for (int m = 0; m <= static_cast<int>(Mode::killed); ++m) {
    modes[std::to_string(m)] = to_string(static_cast<Mode>(m));
  }
  nlohmann::json phases = nlohmann::json::object();
  for (int p = 0; p <= static_cast<int>(control::FlightPhase::landed); ++p) {
    phases[std::to_string(p)] = control::to_string(static_cast<control::FlightPhase>(p));
  }
  return {{"mode_codes", modes},
          {"phase_codes", phases},
          {"controller", control::to_string(config_.control.controller)},
          {"period_s", config_.control.period_s},
          {"gains", control::gains_json(config_.control, design_, limits_)},
          {"onboard_params", onboard_params_}};
}

nlohmann::json GroundCore::status(double now_s, const link::LinkHealth& link) const {
  const auto e = estimator_.estimate(now_s);
  const auto h = estimator_.health(now_s);
  nlohmann::json status = {{"mode", to_string(mode_)},
                           {"phase", control::to_string(reference_.phase(now_s))},
                           {"controller", control::to_string(config_.control.controller)},
                           {"mocap",
                            {{"valid", mocap_ok(now_s)},
                             {"sample_age_s", h.initialised ? h.sample_age_s : -1.0},
                             {"rate_hz", h.rate_hz},
                             {"accepted", h.accepted},
                             {"rejected", h.rejected_total()},
                             {"relocations", h.relocations}}},
                           {"state",
                            {{"position_m", vector_json(e.position)},
                             {"velocity_mps", vector_json(e.velocity)},
                             {"angles_rad", vector_json(e.angles.vector())}}},
                           {"reference", {{"position_m", vector_json(last_reference_.position)}}},
                           {"command",
                            {{"thrust_n", last_command_.thrust_n},
                             {"tau_phi_rps2", last_command_.tau_phi},
                             {"tau_theta_rps2", last_command_.tau_theta},
                             {"flags", last_command_.flags}}},
                           {"link",
                            {{"port_open", link.port_open},
                             {"in_session", link.in_session},
                             {"alive", link.alive},
                             {"auth", link.insecure ? "INSECURE (no key)" : "SipHash-2-4"},
                             {"downlink_age_s", link.downlink_age_s},
                             {"rtt_ms", link.rtt.samples > 0 ? link.rtt.last_s * 1e3 : -1.0},
                             {"rtt_mean_ms", link.rtt.mean_s * 1e3},
                             {"uplink_loss", link.uplink_loss},
                             {"downlink_loss", link.downlink_loss},
                             {"commands_sent", link.commands_sent},
                             {"crc_failures", link.ground_rx.crc_failures},
                             {"auth_failures", link.ground_rx.auth_failures},
                             {"replays", link.ground_rx.replays},
                             {"vehicle_crc_failures", link.vehicle_rx.crc_failures},
                             {"vehicle_auth_failures", link.vehicle_rx.auth_failures},
                             {"params_applied", link.params.applied},
                             {"params_refusal", link.params.refusal}}}};
  if (link.vehicle_state) {
    status["vehicle"]["state"] = protocol::vehicle_state_name(*link.vehicle_state);
  }
  if (link.telemetry) {
    const auto& t = *link.telemetry;
    status["vehicle"]["reason"] = protocol::vehicle_reason_name(t.reason);
    status["vehicle"]["battery_v"] = t.battery_v;
    status["vehicle"]["imu_angles_rad"] = {t.roll, t.pitch, t.yaw};
    status["vehicle"]["pwm_us"] = {t.pwm_us[0], t.pwm_us[1], t.pwm_us[2], t.pwm_us[3]};
  }
  return status;
}

}  // namespace hoverlink::ground
