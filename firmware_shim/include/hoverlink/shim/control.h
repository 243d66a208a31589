/*
 * The shim's own control laws, as pure functions (no state beyond what is passed in):
 * the IMU roll/pitch loop, the onboard yaw OIC, the map from the paper's normalised torques
 * to a body moment, and the world-vertical specific force used by the failsafe's
 * vertical-speed estimate. Conventions: hoverlink/conventions.h.
 */
#ifndef HOVERLINK_SHIM_CONTROL_H
#define HOVERLINK_SHIM_CONTROL_H

#include <stdint.h>

#include "hoverlink/params.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Wraps an angle into [-pi, pi]. */
float hl_wrap_pi(float angle);

/* Clamps x to [-limit, limit] (limit >= 0). */
float hl_clampf(float x, float limit);

/* IMU roll/pitch loop, tau_IMU = -(kp angle + kd angle'), each clamped to ATT_TAU_LIMIT.
 * angle' are the paper-angle rates (phi', theta'). out[0] = tau_phi,IMU, out[1] = tau_theta,IMU. */
void hl_imu_attitude_loop(const float params[HL_PARAM_COUNT], float phi, float theta, float phi_dot,
                          float theta_dot, float out[2]);

/* C declarations, also read by C++ translation units: keep C's typedef. */
/* NOLINTBEGIN(modernize-use-using) */
/* The yaw subsystem's OIC (facts/control.md: xi = [psi - psi_r, psi', sigma],
 * sigma(k+1) = sigma(k) + T (psi - psi_r)), run onboard at PSI_PERIOD_S from the IMU:
 *   tau_psi(k) = -(K_ANGLE e(k) + K_RATE psi'(k) + K_INTEGRAL sigma(k)),
 * clamped to PSI_TAU_LIMIT, sigma clamped to PSI_INTEGRAL_LIMIT. Between updates the last
 * torque is held (zero-order hold, as the design assumes). */
typedef struct {
  float sigma;      /* integral of the yaw error (rad s) */
  float tau;        /* torque held until the next update (rad/s^2) */
  uint32_t last_ms; /* time of the last update */
  uint8_t primed;   /* an update has run since the reset */
} hl_yaw_oic;

void hl_yaw_oic_reset(hl_yaw_oic* y);
/* Runs an update if one is due at `now_ms` (the first call after a reset always runs), and
 * returns the torque to apply. */
float hl_yaw_oic_step(hl_yaw_oic* y, const float params[HL_PARAM_COUNT], uint32_t period_ms,
                      float psi, float psi_dot, uint32_t now_ms);

/* Body moment (N m, FLU) that realises the paper's normalised torques tau = (phi'', theta'',
 * psi'') at the current attitude and rates: the exact inverse of the rotational dynamics,
 *   omega' = W(phi, theta) tau + W'(eta, eta') eta',   M = J omega' + omega x (J omega),
 * with the body rates omega = W eta' from the paper's rates eta_dot (hl_paper_rates_to_body_rates
 * in hoverlink/conventions.h) and J diagonal. At rest and level this is M = (-Jxx tau_phi, -Jyy
 * tau_theta, +Jzz tau_psi). */
void hl_body_moment(const float inertia[3], float phi, float theta, const float eta_dot[3],
                    const float omega[3], const float tau[3], float moment_nm[3]);

/* Vertical (world z) component of a body-frame vector, R_WB row 3 with
 * R_WB = Rz(psi) Rx(-phi) Ry(-theta): (cos(ph) sin(th), -sin(ph), cos(ph) cos(th)) . v.
 * Independent of psi. */
float hl_world_vertical(float phi, float theta, const float v_body[3]);

/* cos of the tilt (angle between body z and world z): cos(phi) cos(theta). */
float hl_cos_tilt(float phi, float theta);
/* NOLINTEND(modernize-use-using) */

#ifdef __cplusplus
}
#endif

#endif /* HOVERLINK_SHIM_CONTROL_H */
