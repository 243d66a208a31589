/*
 * The onboard parameter set uploaded in PARAMS pages (protocol/SPEC.md §6): the one place that
 * says which slot holds which parameter, its unit and the range the vehicle accepts. Values
 * come from the daemon's config; the shim refuses to arm until a complete set is applied.
 *
 * Each parameter is an IEEE 754 binary32 (little-endian on the wire). Floats, not scaled
 * integers, because gains span 1e-3 .. 1e3 and an LQR gain needs its relative precision;
 * every slot has a range, and non-finite values are refused at both ends.
 * Slots marked RESERVED must be 0: an older vehicle refuses a newer set instead of silently
 * ignoring a parameter it does not know.
 */
#ifndef HOVERLINK_PARAMS_H
#define HOVERLINK_PARAMS_H

#ifdef __cplusplus
extern "C" {
#endif
/* C declarations, also read by C++ translation units: keep C's typedef. */
/* NOLINTBEGIN(modernize-use-using) */

#define HL_PARAMS_PER_PAGE 8u
#define HL_PARAM_PAGES 6u
/* HL_PARAMS_PER_PAGE * HL_PARAM_PAGES, written out so that C++ does not widen an unsigned product
 * into std::size_t wherever it sizes an array (params.c checks that the two agree). */
#define HL_PARAM_COUNT 48u

/* X(NAME, index, min, max, unit, description). index = page * 8 + slot. */
#define HL_PARAM_TABLE(X)                                                                      \
  /* page 0: yaw OIC, run onboard from IMU yaw: tau_psi = -(k_a e_psi + k_r e_psi' + k_i s) */ \
  X(PSI_K_ANGLE, 0, -1.0e4f, 1.0e4f, "1/s^2", "yaw OIC gain on psi - psi_ref")                 \
  X(PSI_K_RATE, 1, -1.0e4f, 1.0e4f, "1/s", "yaw OIC gain on psi'")                             \
  X(PSI_K_INTEGRAL, 2, -1.0e4f, 1.0e4f, "1/s^3", "yaw OIC gain on the integral of e_psi")      \
  X(PSI_PERIOD_S, 3, 0.001f, 0.2f, "s", "period the yaw gains were designed for")              \
  X(PSI_INTEGRAL_LIMIT, 4, 0.0f, 100.0f, "rad*s", "clamp on the yaw integrator")               \
  X(PSI_TAU_LIMIT, 5, 0.0f, 200.0f, "rad/s^2", "clamp on tau_psi from the yaw OIC")            \
  X(PSI_REF, 6, -3.14159265f, 3.14159265f, "rad", "yaw reference")                             \
  X(RESERVED_7, 7, 0.0f, 0.0f, "", "reserved, must be 0")                                      \
  /* page 1: roll/pitch damping on the IMU: tau_IMU = -(kp angle + kd angle') */               \
  X(ATT_KP_ROLL, 8, 0.0f, 1.0e4f, "1/s^2", "IMU roll loop: gain on phi")                       \
  X(ATT_KD_ROLL, 9, 0.0f, 1.0e3f, "1/s", "IMU roll loop: gain on phi'")                        \
  X(ATT_KP_PITCH, 10, 0.0f, 1.0e4f, "1/s^2", "IMU pitch loop: gain on theta")                  \
  X(ATT_KD_PITCH, 11, 0.0f, 1.0e3f, "1/s", "IMU pitch loop: gain on theta'")                   \
  X(ATT_TAU_LIMIT, 12, 0.0f, 200.0f, "rad/s^2", "clamp on each IMU loop torque")               \
  X(TORQUE_LIMIT, 13, 0.0f, 200.0f, "rad/s^2", "clamp on each merged torque before the mixer") \
  X(TILT_LIMIT, 14, 0.05f, 1.4f, "rad", "tilt beyond which the shim goes to failsafe")         \
  X(RESERVED_15, 15, 0.0f, 0.0f, "", "reserved, must be 0")                                    \
  /* page 2: failsafe and arming */                                                            \
  X(LINK_TIMEOUT_S, 16, 0.05f, 5.0f, "s", "no valid COMMAND for this long: failsafe")          \
  X(FAILSAFE_CUTOFF_S, 17, 0.5f, 60.0f, "s", "failsafe longer than this: motors off")          \
  X(DESCENT_RATE, 18, 0.05f, 2.0f, "m/s", "failsafe descent speed")                            \
  X(DESCENT_VEL_GAIN, 19, 0.0f, 50.0f, "1/s", "failsafe vertical-speed loop gain")             \
  X(HOVER_THRUST_TAU_S, 20, 0.05f, 10.0f, "s", "time constant of the hover-thrust estimate")   \
  X(TOUCHDOWN_TIME_S, 21, 0.05f, 5.0f, "s", "ground contact held this long: touchdown")        \
  X(ARM_THRUST_MAX_N, 22, 0.0f, 1.0f, "N", "commanded thrust at or below this counts as zero") \
  X(RECOVERY_TIME_S, 23, 0.02f, 5.0f, "s", "valid commands needed before a re-arm")            \
  /* page 3: airframe */                                                                       \
  X(MASS_KG, 24, 0.05f, 50.0f, "kg", "vehicle mass")                                           \
  X(INERTIA_XX, 25, 1.0e-5f, 10.0f, "kg*m^2", "moment of inertia about body x")                \
  X(INERTIA_YY, 26, 1.0e-5f, 10.0f, "kg*m^2", "moment of inertia about body y")                \
  X(INERTIA_ZZ, 27, 1.0e-5f, 10.0f, "kg*m^2", "moment of inertia about body z")                \
  X(ARM_LENGTH_M, 28, 0.02f, 2.0f, "m", "centre to rotor axis")                                \
  X(YAW_MOMENT_RATIO, 29, 1.0e-4f, 1.0f, "m", "rotor drag torque / thrust, k_m / k_f")         \
  X(MIXER_LAYOUT, 30, 0.0f, 1.0f, "", "0 = X, 1 = + (hl_mixer_layout; integral value)")        \
  X(THRUST_MAX_N, 31, 0.1f, 500.0f, "N", "collective thrust limit")                            \
  /* page 4: motors and PWM; per-motor thrust T(d) = c0 + c1 d + c2 d^2, d = (pwm - off) /  */ \
  /* (max - off) in [0, 1] */                                                                  \
  X(PWM_OFF_US, 32, 500.0f, 2500.0f, "us", "pulse for motors off (disarmed)")                  \
  X(PWM_IDLE_US, 33, 500.0f, 2500.0f, "us", "lowest pulse while armed")                        \
  X(PWM_MAX_US, 34, 500.0f, 2500.0f, "us", "highest pulse")                                    \
  X(THRUST_C0, 35, -100.0f, 100.0f, "N", "thrust curve constant term")                         \
  X(THRUST_C1, 36, -1000.0f, 1000.0f, "N", "thrust curve linear term")                         \
  X(THRUST_C2, 37, -1000.0f, 1000.0f, "N", "thrust curve quadratic term")                      \
  X(RESERVED_38, 38, 0.0f, 0.0f, "", "reserved, must be 0")                                    \
  X(RESERVED_39, 39, 0.0f, 0.0f, "", "reserved, must be 0")                                    \
  /* page 5: radio calibration offsets (offset = scale * normalised input), telemetry */       \
  X(RADIO_SCALE_THRUST, 40, -50.0f, 50.0f, "N", "u_c per unit of radio input")                 \
  X(RADIO_SCALE_ROLL, 41, -50.0f, 50.0f, "rad/s^2", "tau_phi_c per unit of radio input")       \
  X(RADIO_SCALE_PITCH, 42, -50.0f, 50.0f, "rad/s^2", "tau_theta_c per unit of radio input")    \
  X(RADIO_SCALE_YAW, 43, -50.0f, 50.0f, "rad/s^2", "tau_psi_c per unit of radio input")        \
  X(RADIO_ENABLE, 44, 0.0f, 1.0f, "", "1 = add radio calibration offsets (integral value)")    \
  X(TELEMETRY_RATE_HZ, 45, 1.0f, 50.0f, "Hz", "TELEMETRY frames per second (48 B each)")       \
  X(RESERVED_46, 46, 0.0f, 0.0f, "", "reserved, must be 0")                                    \
  X(RESERVED_47, 47, 0.0f, 0.0f, "", "reserved, must be 0")

typedef enum {
#define HL_PARAM_ENUM(name, index, min, max, unit, doc) HL_P_##name = (index),
  HL_PARAM_TABLE(HL_PARAM_ENUM)
#undef HL_PARAM_ENUM
      HL_P_COUNT_ = HL_PARAM_COUNT
} hl_param_id;

typedef struct {
  const char* name;
  float min;
  float max;
  const char* unit;
  const char* doc;
} hl_param_info;

/* Metadata of parameter `index` (0 .. HL_PARAM_COUNT-1), or a null pointer. */
const hl_param_info* hl_param_info_of(unsigned index);

/* Checks one value against its range (and finiteness; the integral slots MIXER_LAYOUT and
 * RADIO_ENABLE must hold whole numbers; reserved slots must be 0). Returns 1 if acceptable. */
int hl_param_value_ok(unsigned index, float value);

/* Cross-checks a complete set. Returns HL_PARAM_COUNT if consistent, else the index of the
 * first offending parameter. In this order (SPEC §6):
 *   every value passes hl_param_value_ok (its own index);
 *   PWM_IDLE_US >= PWM_OFF_US (PWM_IDLE_US); PWM_MAX_US > PWM_IDLE_US (PWM_MAX_US);
 *   with d_idle = (idle - off) / (max - off): the thrust curve is strictly increasing over
 *   [d_idle, 1] (THRUST_C1) and T(d_idle) >= 0 (THRUST_C0);
 *   THRUST_MAX_N <= 4 T(1), reachable by the four motors, and THRUST_MAX_N > MASS_KG * g, so
 *   the vehicle can hover (THRUST_MAX_N);
 *   ARM_THRUST_MAX_N < MASS_KG * g (ARM_THRUST_MAX_N); TORQUE_LIMIT > 0 (TORQUE_LIMIT).
 * Positive inertias and integral switch slots are part of the per-value checks. */
unsigned hl_params_check_set(const float values[HL_PARAM_COUNT]);

/* NOLINTEND(modernize-use-using) */
#ifdef __cplusplus
}
#endif

#endif /* HOVERLINK_PARAMS_H */
