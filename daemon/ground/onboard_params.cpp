#include "ground/onboard_params.hpp"

#include <stdexcept>
#include <string>

#include "hoverlink/params.h"

namespace hoverlink::ground {

OnboardConfig parse_onboard_config(ConfigReader& reader) {
  OnboardConfig c;
  auto attitude = reader.child_or_empty("attitude_loop");
  c.att_kp_roll = attitude.number_or("kp_roll", c.att_kp_roll, {0, 1e4, "1/s^2"});
  c.att_kd_roll = attitude.number_or("kd_roll", c.att_kd_roll, {0, 1e3, "1/s"});
  c.att_kp_pitch = attitude.number_or("kp_pitch", c.att_kp_pitch, {0, 1e4, "1/s^2"});
  c.att_kd_pitch = attitude.number_or("kd_pitch", c.att_kd_pitch, {0, 1e3, "1/s"});
  c.att_tau_limit_rps2 =
      attitude.number_or("tau_limit_rps2", c.att_tau_limit_rps2, {0, 200, "rad/s^2"});
  attitude.finish();
  c.torque_limit_rps2 =
      reader.number_or("torque_limit_rps2", c.torque_limit_rps2, {0, 200, "rad/s^2"});
  c.tilt_limit_rad = reader.number_or("tilt_limit_rad", c.tilt_limit_rad, {0.05, 1.4, "rad"});

  auto failsafe = reader.child_or_empty("failsafe");
  c.link_timeout_s = failsafe.number_or("link_timeout_s", c.link_timeout_s, {0.05, 5, "s"});
  c.failsafe_cutoff_s = failsafe.number_or("cutoff_s", c.failsafe_cutoff_s, {0.5, 60, "s"});
  c.descent_rate_mps = failsafe.number_or("descent_rate_mps", c.descent_rate_mps, {0.05, 2, "m/s"});
  c.descent_vel_gain =
      failsafe.number_or("descent_vel_gain", c.descent_vel_gain, {0.01, 50, "1/s"});
  c.hover_thrust_tau_s =
      failsafe.number_or("hover_thrust_tau_s", c.hover_thrust_tau_s, {0.05, 10, "s"});
  c.touchdown_time_s = failsafe.number_or("touchdown_time_s", c.touchdown_time_s, {0.05, 5, "s"});
  failsafe.finish();

  auto arming = reader.child_or_empty("arming");
  c.arm_thrust_max_n = arming.number_or("zero_thrust_max_n", c.arm_thrust_max_n, {0, 1, "N"});
  c.recovery_time_s = arming.number_or("recovery_time_s", c.recovery_time_s, {0.02, 5, "s"});
  arming.finish();

  auto radio = reader.child_or_empty("radio");
  c.radio_enable = radio.boolean_or("enable", c.radio_enable);
  c.radio_scale_thrust_n =
      radio.number_or("scale_thrust_n", c.radio_scale_thrust_n, {-50, 50, "N"});
  c.radio_scale_roll = radio.number_or("scale_roll_rps2", c.radio_scale_roll, {-50, 50, "rad/s^2"});
  c.radio_scale_pitch =
      radio.number_or("scale_pitch_rps2", c.radio_scale_pitch, {-50, 50, "rad/s^2"});
  c.radio_scale_yaw = radio.number_or("scale_yaw_rps2", c.radio_scale_yaw, {-50, 50, "rad/s^2"});
  radio.finish();

  c.telemetry_rate_hz = reader.number_or("telemetry_rate_hz", c.telemetry_rate_hz, {1, 50, "Hz"});
  reader.finish();
  return c;
}

link::OnboardParams build_onboard_params(const OnboardConfig& o, const VehicleParams& v,
                                         const control::YawUpload& yaw) {
  link::OnboardParams p{};
  auto set = [&p](hl_param_id id, double value) {
    p[static_cast<std::size_t>(id)] = static_cast<float>(value);
  };
  set(HL_P_PSI_K_ANGLE, yaw.k_angle);
  set(HL_P_PSI_K_RATE, yaw.k_rate);
  set(HL_P_PSI_K_INTEGRAL, yaw.k_integral);
  set(HL_P_PSI_PERIOD_S, yaw.period_s);
  set(HL_P_PSI_INTEGRAL_LIMIT, yaw.integral_limit_rad_s);
  set(HL_P_PSI_TAU_LIMIT, yaw.tau_limit_rps2);
  set(HL_P_PSI_REF, yaw.psi_ref_rad);

  set(HL_P_ATT_KP_ROLL, o.att_kp_roll);
  set(HL_P_ATT_KD_ROLL, o.att_kd_roll);
  set(HL_P_ATT_KP_PITCH, o.att_kp_pitch);
  set(HL_P_ATT_KD_PITCH, o.att_kd_pitch);
  set(HL_P_ATT_TAU_LIMIT, o.att_tau_limit_rps2);
  set(HL_P_TORQUE_LIMIT, o.torque_limit_rps2);
  set(HL_P_TILT_LIMIT, o.tilt_limit_rad);

  set(HL_P_LINK_TIMEOUT_S, o.link_timeout_s);
  set(HL_P_FAILSAFE_CUTOFF_S, o.failsafe_cutoff_s);
  set(HL_P_DESCENT_RATE, o.descent_rate_mps);
  set(HL_P_DESCENT_VEL_GAIN, o.descent_vel_gain);
  set(HL_P_HOVER_THRUST_TAU_S, o.hover_thrust_tau_s);
  set(HL_P_TOUCHDOWN_TIME_S, o.touchdown_time_s);
  set(HL_P_ARM_THRUST_MAX_N, o.arm_thrust_max_n);
  set(HL_P_RECOVERY_TIME_S, o.recovery_time_s);

  set(HL_P_MASS_KG, v.mass_kg);
  set(HL_P_INERTIA_XX, v.inertia_kg_m2.xx);
  set(HL_P_INERTIA_YY, v.inertia_kg_m2.yy);
  set(HL_P_INERTIA_ZZ, v.inertia_kg_m2.zz);
  set(HL_P_ARM_LENGTH_M, v.arm_length_m);
  set(HL_P_YAW_MOMENT_RATIO, v.drag_to_thrust_ratio_m());
  set(HL_P_MIXER_LAYOUT, v.layout == AirframeLayout::kX ? 0.0 : 1.0);
  const ThrustCurve curve = thrust_curve(v);
  set(HL_P_THRUST_MAX_N, 4.0 * curve.max_thrust_N());

  // The shim's curve is written over the stop pulse (see thrust_curve_over).
  const ThrustCurve shim_curve = thrust_curve_over(v, v.motor.pwm_stop_us);
  set(HL_P_PWM_OFF_US, v.motor.pwm_stop_us);
  set(HL_P_PWM_IDLE_US, v.motor.pwm_min_us);
  set(HL_P_PWM_MAX_US, v.motor.pwm_max_us);
  set(HL_P_THRUST_C0, shim_curve.a0);
  set(HL_P_THRUST_C1, shim_curve.a1);
  set(HL_P_THRUST_C2, shim_curve.a2);

  set(HL_P_RADIO_SCALE_THRUST, o.radio_scale_thrust_n);
  set(HL_P_RADIO_SCALE_ROLL, o.radio_scale_roll);
  set(HL_P_RADIO_SCALE_PITCH, o.radio_scale_pitch);
  set(HL_P_RADIO_SCALE_YAW, o.radio_scale_yaw);
  set(HL_P_RADIO_ENABLE, o.radio_enable ? 1.0 : 0.0);
  set(HL_P_TELEMETRY_RATE_HZ, o.telemetry_rate_hz);

  for (unsigned i = 0; i < HL_PARAM_COUNT; ++i) {
    if (hl_param_value_ok(i, p[i]) == 0) {
      const hl_param_info* info = hl_param_info_of(i);
      throw std::runtime_error("onboard parameter " + std::string(info->name) + " = " +
                               std::to_string(p[i]) + " is outside what the vehicle accepts (" +
                               std::to_string(info->min) + " to " + std::to_string(info->max) +
                               " " + info->unit + "); check the config it comes from");
    }
  }
  const unsigned bad = hl_params_check_set(p.data());
  if (bad != HL_PARAM_COUNT) {
    const hl_param_info* info = hl_param_info_of(bad);
    throw std::runtime_error("onboard parameter set is inconsistent at " +
                             std::string(info != nullptr ? info->name : "?") +
                             " (the vehicle would refuse it); check the vehicle config");
  }
  return p;
}

}  // namespace hoverlink::ground
