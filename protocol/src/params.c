/* The onboard parameter set (protocol/SPEC.md §6): metadata, range checks and the cross-checks of
 * a complete set. Freestanding C99. */
#include "hoverlink/params.h"
#include "hoverlink/conventions.h"

/* C99 has no static_assert: an array of negative size fails to compile if the count is wrong. */
#define HL_PARAM_COUNT_AGREES (HL_PARAM_COUNT == HL_PARAMS_PER_PAGE * HL_PARAM_PAGES)
typedef char hl_param_count_check[HL_PARAM_COUNT_AGREES ? 1 : -1];

static const hl_param_info param_infos[HL_PARAM_COUNT] = {
#define HL_PARAM_INFO(name, index, min, max, unit, doc) {#name, min, max, unit, doc},
    HL_PARAM_TABLE(HL_PARAM_INFO)
#undef HL_PARAM_INFO
};

static int is_finite(float v) {
  return (v == v) && (v - v == 0.0f);
}

/* Slots that hold an enumeration or a switch: the value must be a whole number. */
static int is_integral_slot(unsigned index) {
  return index == (unsigned)HL_P_MIXER_LAYOUT || index == (unsigned)HL_P_RADIO_ENABLE;
}

const hl_param_info* hl_param_info_of(unsigned index) {
  return index < HL_PARAM_COUNT ? &param_infos[index] : (const hl_param_info*)0;
}

int hl_param_value_ok(unsigned index, float value) {
  const hl_param_info* info = hl_param_info_of(index);
  if (info == (const hl_param_info*)0 || !is_finite(value)) {
    return 0;
  }
  if (value < info->min || value > info->max) {
    return 0;
  }
  /* The ranges of the integral slots lie within +-2^15, so the conversion is defined. */
  if (is_integral_slot(index) && (float)(long)value != value) {
    return 0;
  }
  return 1;
}

/* Per-motor thrust curve T(d) = c0 + c1 d + c2 d^2 over the normalised command d in [0, 1]. */
static float thrust_at(const float v[HL_PARAM_COUNT], float d) {
  return v[HL_P_THRUST_C0] + d * (v[HL_P_THRUST_C1] + d * v[HL_P_THRUST_C2]);
}

static float thrust_slope_at(const float v[HL_PARAM_COUNT], float d) {
  return v[HL_P_THRUST_C1] + 2.0f * v[HL_P_THRUST_C2] * d;
}

unsigned hl_params_check_set(const float values[HL_PARAM_COUNT]) {
  unsigned i = 0;
  float d_idle = 0.0f;
  if (values == (const float*)0) {
    return 0u;
  }
  for (i = 0; i < HL_PARAM_COUNT; ++i) {
    if (!hl_param_value_ok(i, values[i])) {
      return i;
    }
  }
  /* PWM: off <= idle < max. */
  if (values[HL_P_PWM_IDLE_US] < values[HL_P_PWM_OFF_US]) {
    return (unsigned)HL_P_PWM_IDLE_US;
  }
  if (!(values[HL_P_PWM_MAX_US] > values[HL_P_PWM_IDLE_US])) {
    return (unsigned)HL_P_PWM_MAX_US;
  }
  /* Thrust curve strictly increasing over [d_idle, 1]: its slope is linear in d, so positive
   * at both ends is positive throughout. Then non-negative from idle on. */
  d_idle = (values[HL_P_PWM_IDLE_US] - values[HL_P_PWM_OFF_US]) /
           (values[HL_P_PWM_MAX_US] - values[HL_P_PWM_OFF_US]);
  if (!(thrust_slope_at(values, d_idle) > 0.0f) || !(thrust_slope_at(values, 1.0f) > 0.0f)) {
    return (unsigned)HL_P_THRUST_C1;
  }
  if (thrust_at(values, d_idle) < 0.0f) {
    return (unsigned)HL_P_THRUST_C0;
  }
  /* The collective limit is reachable by the four motors at full command, and above the
   * vehicle's weight (else it cannot hover). */
  if (values[HL_P_THRUST_MAX_N] > 4.0f * thrust_at(values, 1.0f) ||
      !(values[HL_P_THRUST_MAX_N] > values[HL_P_MASS_KG] * HL_STANDARD_GRAVITY)) {
    return (unsigned)HL_P_THRUST_MAX_N;
  }
  /* Zero-thrust band for arming below the hover thrust. */
  if (!(values[HL_P_ARM_THRUST_MAX_N] < values[HL_P_MASS_KG] * HL_STANDARD_GRAVITY)) {
    return (unsigned)HL_P_ARM_THRUST_MAX_N;
  }
  /* A vehicle with no torque authority cannot be flown. */
  if (!(values[HL_P_TORQUE_LIMIT] > 0.0f)) {
    return (unsigned)HL_P_TORQUE_LIMIT;
  }
  return HL_PARAM_COUNT;
}
