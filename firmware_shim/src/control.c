/* The shim's control laws (see hoverlink/shim/control.h). */
#include "hoverlink/shim/control.h"

#include <math.h>

#include "hoverlink/conventions.h"

#define HL_PI_F 3.14159265358979f
#define HL_TWO_PI_F 6.28318530717959f

float hl_wrap_pi(float angle) {
  float a = angle;
  if (!(fabsf(a) <= HL_PI_F)) {
    a = fmodf(a, HL_TWO_PI_F); /* now in (-2 pi, 2 pi) */
    if (a > HL_PI_F) {
      a -= HL_TWO_PI_F;
    } else if (a < -HL_PI_F) {
      a += HL_TWO_PI_F;
    }
  }
  return a;
}

float hl_clampf(float x, float limit) {
  if (x > limit) {
    return limit;
  }
  if (x < -limit) {
    return -limit;
  }
  return x;
}

void hl_imu_attitude_loop(const float p[HL_PARAM_COUNT], float phi, float theta, float phi_dot,
                          float theta_dot, float out[2]) {
  const float limit = p[HL_P_ATT_TAU_LIMIT];
  out[0] = hl_clampf(-(p[HL_P_ATT_KP_ROLL] * phi + p[HL_P_ATT_KD_ROLL] * phi_dot), limit);
  out[1] = hl_clampf(-(p[HL_P_ATT_KP_PITCH] * theta + p[HL_P_ATT_KD_PITCH] * theta_dot), limit);
}

void hl_yaw_oic_reset(hl_yaw_oic* y) {
  y->sigma = 0.0f;
  y->tau = 0.0f;
  y->last_ms = 0u;
  y->primed = 0u;
}

float hl_yaw_oic_step(hl_yaw_oic* y, const float params[HL_PARAM_COUNT], uint32_t period_ms,
                      float psi, float psi_dot, uint32_t now_ms) {
  const uint32_t period = period_ms == 0u ? 1u : period_ms;
  float e = 0.0f, limit = 0.0f;
  if (y->primed) {
    const uint32_t since = now_ms - y->last_ms;
    if (since < period) {
      return y->tau; /* hold */
    }
    /* keep the grid of update instants; after a long gap restart it here */
    y->last_ms = since < 2u * period ? y->last_ms + period : now_ms;
  } else {
    y->primed = 1u;
    y->last_ms = now_ms;
  }
  e = hl_wrap_pi(psi - params[HL_P_PSI_REF]);
  y->tau = hl_clampf(-(params[HL_P_PSI_K_ANGLE] * e + params[HL_P_PSI_K_RATE] * psi_dot +
                       params[HL_P_PSI_K_INTEGRAL] * y->sigma),
                     params[HL_P_PSI_TAU_LIMIT]);
  /* sigma(k+1) = sigma(k) + T e(k), T the period the gains were designed for */
  limit = params[HL_P_PSI_INTEGRAL_LIMIT];
  y->sigma = hl_clampf(y->sigma + params[HL_P_PSI_PERIOD_S] * e, limit);
  return y->tau;
}

void hl_body_moment(const float inertia[3], float phi, float theta, const float eta_dot[3],
                    const float omega[3], const float tau[3], float moment_nm[3]) {
  /* omega = W(phi, theta) eta'  (hoverlink/conventions.h):
   *   p = psi' c_ph s_th - phi' c_th,  q = -psi' s_ph - theta',  r = psi' c_ph c_th + phi' s_th
   * differentiated in time: omega' = W tau + (dW/dt) eta', where (dW/dt) eta' is */
  const float c_ph = cosf(phi), s_ph = sinf(phi), c_th = cosf(theta), s_th = sinf(theta);
  const float ph_d = eta_dot[0], th_d = eta_dot[1], ps_d = eta_dot[2];
  float wdot[3];
  float omega_dot[3];
  float jw[3];
  hl_paper_rates_to_body_rates(phi, theta, tau, wdot); /* W tau */
  omega_dot[0] = wdot[0] + ps_d * (-s_ph * ph_d * s_th + c_ph * c_th * th_d) + ph_d * s_th * th_d;
  omega_dot[1] = wdot[1] - ps_d * c_ph * ph_d;
  omega_dot[2] = wdot[2] + ps_d * (-s_ph * ph_d * c_th - c_ph * s_th * th_d) + ph_d * c_th * th_d;
  jw[0] = inertia[0] * omega[0];
  jw[1] = inertia[1] * omega[1];
  jw[2] = inertia[2] * omega[2];
  /* M = J omega' + omega x (J omega) */
  moment_nm[0] = inertia[0] * omega_dot[0] + (omega[1] * jw[2] - omega[2] * jw[1]);
  moment_nm[1] = inertia[1] * omega_dot[1] + (omega[2] * jw[0] - omega[0] * jw[2]);
  moment_nm[2] = inertia[2] * omega_dot[2] + (omega[0] * jw[1] - omega[1] * jw[0]);
}

float hl_world_vertical(float phi, float theta, const float v[3]) {
  /* R_WB = Rz(psi) Rx(-phi) Ry(-theta); Rz leaves the z row alone, and the z row of
   * Rx(-phi) Ry(-theta) is (c_ph s_th, -s_ph, c_ph c_th) */
  const float c_ph = cosf(phi);
  return c_ph * sinf(theta) * v[0] - sinf(phi) * v[1] + c_ph * cosf(theta) * v[2];
}

float hl_cos_tilt(float phi, float theta) {
  return cosf(phi) * cosf(theta);
}
