/*
 * Mixer and motor curve: collective thrust and body torque -> per-motor thrust -> PWM.
 *
 * Geometry from hoverlink/shim/airframe.h: with per-motor thrust T_i,
 *   U = sum T_i,  M_x = sum y_i T_i,  M_y = sum -x_i T_i,  M_z = sum s_i k T_i
 * and the mixer is the inverse of that 4x4 map, computed once when a parameter set is applied.
 *
 * Saturation (like Crazyflie and PX4 without airmode): when a motor would exceed its maximum
 * thrust the collective is reduced, uniformly, until it fits, so the attitude differential is
 * kept; then every motor is clamped to [idle, max]. The collective is never raised to make
 * room at the bottom.
 *
 * Per-motor thrust curve T(d) = c0 + c1 d + c2 d^2 with d = (pwm - off) / (max - off); it is
 * inverted exactly (the root on the increasing branch).
 */
#ifndef HOVERLINK_SHIM_MIXER_H
#define HOVERLINK_SHIM_MIXER_H

#include <stdint.h>

#include "hoverlink/params.h"
#include "hoverlink/shim/airframe.h"

#ifdef __cplusplus
extern "C" {
#endif

/* C declarations, also read by C++ translation units: keep C's typedef. */
/* NOLINTBEGIN(modernize-use-using) */
typedef struct {
  float mix[HL_MOTOR_COUNT][4]; /* T_i = sum_j mix[i][j] w_j, w = (U, M_x, M_y, M_z) */
  float pwm_off_us, pwm_idle_us, pwm_max_us;
  float c0, c1, c2; /* thrust curve (N) */
  float d_idle;     /* normalised command at idle */
  float t_idle_n;   /* per-motor thrust at idle */
  float t_max_n;    /* per-motor thrust at max */
  float collective_max_n;
  uint16_t pwm_off, pwm_lo, pwm_hi; /* integral pulses: off, ceil(idle), floor(max) */
} hl_mixer;

typedef struct {
  float thrust_n[HL_MOTOR_COUNT]; /* per-motor thrust after saturation */
  float collective_n;             /* sum of thrust_n: the collective really produced */
  uint8_t collective_reduced;     /* the collective was lowered to keep the differential */
  uint8_t clamped;                /* at least one motor was clamped to idle or max */
  uint8_t non_finite;             /* an input was NaN/inf: every motor at idle */
} hl_mix_result;

/* Sets the mixer up from a complete parameter set (values as in hoverlink/params.h). Returns
 * HL_PARAM_COUNT on success, else the index of the parameter that makes it impossible
 * (unknown layout, singular geometry, PWM order, curve not increasing or negative); *m is
 * then unspecified (hl_shim_config_derive sets up a scratch copy and keeps the one in force). */
unsigned hl_mixer_init(hl_mixer* m, const float params[HL_PARAM_COUNT]);

/* Per-motor thrust T(d) of the curve, d in [0, 1]. */
float hl_thrust_curve(const hl_mixer* m, float d);

/* Exact inverse on [d_idle, 1]: the d whose thrust is `thrust_n` (clamped to the range). */
float hl_thrust_curve_inverse(const hl_mixer* m, float thrust_n);

/* PWM pulse (us) for a per-motor thrust, within [ceil(idle), floor(max)]. */
uint16_t hl_mixer_pulse_us(const hl_mixer* m, float thrust_n);

/* Mixes collective thrust (N) and body moment (N m, body FLU) into per-motor thrusts with the
 * saturation rule above. Non-finite inputs give every motor idle thrust (non_finite set). */
void hl_mixer_mix(const hl_mixer* m, float collective_n, const float moment_nm[3],
                  hl_mix_result* out);

/* The pulses for a mix result (armed). */
void hl_mixer_pulses(const hl_mixer* m, const hl_mix_result* r, uint16_t pulse_us[HL_MOTOR_COUNT]);
/* NOLINTEND(modernize-use-using) */

#ifdef __cplusplus
}
#endif

#endif /* HOVERLINK_SHIM_MIXER_H */
