/* Mixer and thrust curve (see hoverlink/shim/mixer.h). */
#include "hoverlink/shim/mixer.h"

#include <math.h>
#include <string.h>

static int finitef(float x) {
  return !isnan(x) && !isinf(x);
}

/* Inverts a 4x4 matrix by Gauss-Jordan elimination with partial pivoting. Returns 0 on
 * success, -1 if (numerically) singular. */
static int invert4(const float a_in[4][4], float inv[4][4]) {
  float a[4][4];
  int i = 0, j = 0, k = 0;
  memcpy(a, a_in, sizeof a);
  for (i = 0; i < 4; ++i) {
    for (j = 0; j < 4; ++j) {
      inv[i][j] = (i == j) ? 1.0f : 0.0f;
    }
  }
  for (k = 0; k < 4; ++k) {
    int piv = k;
    float best = fabsf(a[k][k]);
    float d = 0.0f;
    for (i = k + 1; i < 4; ++i) {
      if (fabsf(a[i][k]) > best) {
        best = fabsf(a[i][k]);
        piv = i;
      }
    }
    if (!(best > 1e-12f)) {
      return -1;
    }
    if (piv != k) {
      for (j = 0; j < 4; ++j) {
        float t = a[k][j];
        a[k][j] = a[piv][j];
        a[piv][j] = t;
        t = inv[k][j];
        inv[k][j] = inv[piv][j];
        inv[piv][j] = t;
      }
    }
    d = a[k][k];
    for (j = 0; j < 4; ++j) {
      a[k][j] /= d;
      inv[k][j] /= d;
    }
    for (i = 0; i < 4; ++i) {
      if (i != k) {
        const float f = a[i][k];
        for (j = 0; j < 4; ++j) {
          a[i][j] -= f * a[k][j];
          inv[i][j] -= f * inv[k][j];
        }
      }
    }
  }
  return 0;
}

float hl_thrust_curve(const hl_mixer* m, float d) {
  return m->c0 + (m->c1 + m->c2 * d) * d;
}

float hl_thrust_curve_inverse(const hl_mixer* m, float thrust_n) {
  float t = thrust_n;
  float disc = 0.0f, root = 0.0f, d = 0.0f;
  if (!finitef(t) || t <= m->t_idle_n) {
    return m->d_idle;
  }
  if (t >= m->t_max_n) {
    return 1.0f;
  }
  /* c2 d^2 + c1 d + (c0 - t) = 0, root on the increasing branch (c1 + 2 c2 d > 0):
   * d = (-c1 + sqrt(c1^2 + 4 c2 (t - c0))) / (2 c2), written without cancellation. */
  disc = m->c1 * m->c1 + 4.0f * m->c2 * (t - m->c0);
  root = sqrtf(disc > 0.0f ? disc : 0.0f);
  if (m->c1 >= 0.0f) {
    const float den = m->c1 + root;
    d = den > 0.0f ? 2.0f * (t - m->c0) / den : m->d_idle;
  } else {
    /* c1 < 0: an increasing curve on [d_idle, 1] needs c2 > 0 */
    d = (root - m->c1) / (2.0f * m->c2);
  }
  if (!(d >= m->d_idle)) {
    d = m->d_idle;
  }
  if (d > 1.0f) {
    d = 1.0f;
  }
  return d;
}

uint16_t hl_mixer_pulse_us(const hl_mixer* m, float thrust_n) {
  const float d = hl_thrust_curve_inverse(m, thrust_n);
  const float us = m->pwm_off_us + d * (m->pwm_max_us - m->pwm_off_us);
  uint16_t pulse = 0u;
  if (!(us > (float)m->pwm_lo)) {
    return m->pwm_lo;
  }
  if (us >= (float)m->pwm_hi) {
    return m->pwm_hi;
  }
  pulse = (uint16_t)(us + 0.5f);
  if (pulse < m->pwm_lo) {
    pulse = m->pwm_lo;
  }
  if (pulse > m->pwm_hi) {
    pulse = m->pwm_hi;
  }
  return pulse;
}

unsigned hl_mixer_init(hl_mixer* m, const float p[HL_PARAM_COUNT]) {
  float fwd[4][4];
  float inv[4][4];
  hl_mixer_layout layout = HL_MIXER_X;
  int i = 0;
  const float layout_value = p[HL_P_MIXER_LAYOUT];
  const float arm = p[HL_P_ARM_LENGTH_M];
  const float k = p[HL_P_YAW_MOMENT_RATIO];
  float off = p[HL_P_PWM_OFF_US], idle = p[HL_P_PWM_IDLE_US], max = p[HL_P_PWM_MAX_US];
  hl_mixer* const out = m; /* filled in place: on failure *m is unspecified */

  memset(out, 0, sizeof *out);
  if (layout_value == 0.0f) {
    layout = HL_MIXER_X;
  } else if (layout_value == 1.0f) {
    layout = HL_MIXER_PLUS;
  } else {
    return HL_P_MIXER_LAYOUT;
  }
  if (!finitef(arm) || !(arm > 0.0f)) {
    return HL_P_ARM_LENGTH_M;
  }
  if (!finitef(k) || !(k > 0.0f)) {
    return HL_P_YAW_MOMENT_RATIO;
  }
  for (i = 0; i < HL_MOTOR_COUNT; ++i) {
    hl_motor_geometry g;
    if (hl_airframe_motor(layout, arm, i, &g) != 0) {
      return HL_P_MIXER_LAYOUT;
    }
    fwd[0][i] = 1.0f;
    fwd[1][i] = g.y_m;
    fwd[2][i] = -g.x_m;
    fwd[3][i] = g.spin * k;
  }
  if (invert4((const float(*)[4])fwd, inv) != 0) {
    return HL_P_ARM_LENGTH_M;
  }
  memcpy(out->mix, inv, sizeof inv);

  if (!finitef(off) || !finitef(idle) || !finitef(max) || idle < off) {
    return HL_P_PWM_IDLE_US;
  }
  if (!(max > idle) || !(max > off) || max > 65535.0f) {
    return HL_P_PWM_MAX_US;
  }
  out->pwm_off_us = off;
  out->pwm_idle_us = idle;
  out->pwm_max_us = max;
  out->pwm_off = (uint16_t)(off + 0.5f);
  out->pwm_lo = (uint16_t)ceilf(idle);
  out->pwm_hi = (uint16_t)floorf(max);
  if (out->pwm_hi < out->pwm_lo) {
    return HL_P_PWM_MAX_US;
  }
  out->c0 = p[HL_P_THRUST_C0];
  out->c1 = p[HL_P_THRUST_C1];
  out->c2 = p[HL_P_THRUST_C2];
  if (!finitef(out->c0) || !finitef(out->c1) || !finitef(out->c2)) {
    return HL_P_THRUST_C0;
  }
  out->d_idle = (idle - off) / (max - off);
  /* increasing on [d_idle, 1]: the derivative c1 + 2 c2 d is linear, check both ends */
  if (!(out->c1 + 2.0f * out->c2 * out->d_idle > 0.0f) || !(out->c1 + 2.0f * out->c2 > 0.0f)) {
    return HL_P_THRUST_C1;
  }
  out->t_idle_n = hl_thrust_curve(out, out->d_idle);
  out->t_max_n = hl_thrust_curve(out, 1.0f);
  if (!(out->t_idle_n >= 0.0f) || !(out->t_max_n > out->t_idle_n)) {
    return HL_P_THRUST_C0;
  }
  out->collective_max_n = p[HL_P_THRUST_MAX_N];
  if (!finitef(out->collective_max_n) || !(out->collective_max_n > 0.0f)) {
    return HL_P_THRUST_MAX_N;
  }
  return HL_PARAM_COUNT;
}

void hl_mixer_mix(const hl_mixer* m, float collective_n, const float moment_nm[3],
                  hl_mix_result* out) {
  float w[4];
  float hi = 0.0f;
  int i = 0, j = 0;
  memset(out, 0, sizeof *out);
  if (!finitef(collective_n) || !finitef(moment_nm[0]) || !finitef(moment_nm[1]) ||
      !finitef(moment_nm[2])) {
    out->non_finite = 1;
    for (i = 0; i < HL_MOTOR_COUNT; ++i) {
      out->thrust_n[i] = m->t_idle_n;
      out->collective_n += m->t_idle_n;
    }
    return;
  }
  w[0] = collective_n < 0.0f ? 0.0f : collective_n;
  if (w[0] > m->collective_max_n) {
    w[0] = m->collective_max_n;
  }
  w[1] = moment_nm[0];
  w[2] = moment_nm[1];
  w[3] = moment_nm[2];
  hi = 0.0f;
  for (i = 0; i < HL_MOTOR_COUNT; ++i) {
    float t = 0.0f;
    for (j = 0; j < 4; ++j) {
      t += m->mix[i][j] * w[j];
    }
    out->thrust_n[i] = t;
    if (i == 0 || t > hi) {
      hi = t;
    }
  }
  /* give up collective first: shift every motor down by the same amount (for a symmetric
   * airframe the collective column of the mixer is uniform, so the shift changes U only) */
  if (hi > m->t_max_n) {
    const float shift = hi - m->t_max_n;
    out->collective_reduced = 1;
    for (i = 0; i < HL_MOTOR_COUNT; ++i) {
      out->thrust_n[i] -= shift;
    }
  }
  for (i = 0; i < HL_MOTOR_COUNT; ++i) {
    float t = out->thrust_n[i];
    if (!finitef(t)) {
      /* only reachable through overflow of absurd inputs */
      t = m->t_idle_n;
      out->non_finite = 1;
    }
    if (t < m->t_idle_n) {
      t = m->t_idle_n;
      out->clamped = 1;
    } else if (t > m->t_max_n) {
      t = m->t_max_n;
      out->clamped = 1;
    }
    out->thrust_n[i] = t;
    out->collective_n += t;
  }
}

void hl_mixer_pulses(const hl_mixer* m, const hl_mix_result* r, uint16_t pulse_us[HL_MOTOR_COUNT]) {
  int i = 0;
  for (i = 0; i < HL_MOTOR_COUNT; ++i) {
    pulse_us[i] = hl_mixer_pulse_us(m, r->thrust_n[i]);
  }
}
