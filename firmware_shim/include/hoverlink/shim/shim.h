/*
 * The onboard shim: link endpoint, parameter staging, state machine, calibration merge,
 * IMU attitude loop, yaw OIC, failsafe, mixer. Freestanding C99: all state in one struct
 * (hl_shim), no heap, no recursion, fixed buffers.
 *
 * Two ways in:
 *  - hl_shim_start + hl_shim_poll: the firmware's main loop through the HAL (hal.h). This
 *    is what the vehicle runs and what the host HAL (host_hal.h) drives.
 *  - hl_shim_init, hl_shim_receive, hl_shim_control, hl_shim_next_frame, hl_shim_idle:
 *    the pure core the loop is built from (bytes, samples and times in; values and bytes
 *    out), and the message layer below them (hl_shim_on_command, ...), for tests.
 *
 * States (hl_shim_state in hoverlink/messages.h) and why they change: firmware_shim/README.md.
 */
#ifndef HOVERLINK_SHIM_SHIM_H
#define HOVERLINK_SHIM_SHIM_H

#include <stddef.h>
#include <stdint.h>

#include "hoverlink/link.h"
#include "hoverlink/messages.h"
#include "hoverlink/params.h"
#include "hoverlink/shim/airframe.h"
#include "hoverlink/shim/control.h"
#include "hoverlink/shim/hal.h"
#include "hoverlink/shim/mixer.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- build-time constants (a port may override any of them with -D) ---------------------- */
#ifndef HL_SHIM_LINE_BYTES_PER_S
#define HL_SHIM_LINE_BYTES_PER_S 3840u /* 38,400 baud 8N1 */
#endif
#ifndef HL_SHIM_TX_BURST_BYTES
#define HL_SHIM_TX_BURST_BYTES 100u /* XBee packetises at 100 bytes; its buffer holds 202 */
#endif
#ifndef HL_SHIM_ACK_QUEUE
#define HL_SHIM_ACK_QUEUE 8u /* pending PARAMS_ACKs (a generation is 6 pages) */
#endif
#ifndef HL_SHIM_HELLO_PERIOD_NO_SESSION_MS
#define HL_SHIM_HELLO_PERIOD_NO_SESSION_MS 250u /* 4 Hz */
#endif
#ifndef HL_SHIM_HELLO_PERIOD_SESSION_MS
#define HL_SHIM_HELLO_PERIOD_SESSION_MS 1000u /* 1 Hz */
#endif
#ifndef HL_SHIM_DEFAULT_TELEMETRY_HZ
#define HL_SHIM_DEFAULT_TELEMETRY_HZ 10.0f /* before a parameter set is applied */
#endif
#ifndef HL_SHIM_DEFAULT_PWM_OFF_US
#define HL_SHIM_DEFAULT_PWM_OFF_US 1000u /* motors-off pulse before a parameter set */
#endif
#ifndef HL_SHIM_IMU_TIMEOUT_MS
#define HL_SHIM_IMU_TIMEOUT_MS 50u /* armed and no IMU sample this long: motors off */
#endif
#ifndef HL_SHIM_BAD_IMU_MS
#define HL_SHIM_BAD_IMU_MS 50u /* armed and only invalid IMU samples this long: motors off */
#endif
#ifndef HL_SHIM_MAX_TICK_DT_MS
#define HL_SHIM_MAX_TICK_DT_MS 50u /* integration step cap */
#endif
#ifndef HL_SHIM_RX_MAX_PER_POLL
#define HL_SHIM_RX_MAX_PER_POLL 256u /* serial bytes consumed per loop pass, at most */
#endif
/* Failsafe leveling term added to the IMU loop: omega_n = 6 rad/s, zeta = 0.7. */
#ifndef HL_SHIM_LEVEL_KP
#define HL_SHIM_LEVEL_KP 36.0f
#endif
#ifndef HL_SHIM_LEVEL_KD
#define HL_SHIM_LEVEL_KD 8.4f
#endif
/* Failsafe vertical loop: |a_cmd| <= this (m/s^2), thrust slew <= this fraction of hover
 * thrust per second, velocity estimate leak time constants (s): the leak bounds what an
 * accelerometer bias does to the estimate (bias x tau), at the price of a drift of the true
 * speed of about DESCENT_RATE / tau per second during a descent. */
#ifndef HL_SHIM_FAILSAFE_ACCEL_MAX
#define HL_SHIM_FAILSAFE_ACCEL_MAX (0.3f * 9.80665f)
#endif
#ifndef HL_SHIM_FAILSAFE_SLEW_PER_S
#define HL_SHIM_FAILSAFE_SLEW_PER_S 0.5f
#endif
#ifndef HL_SHIM_VZ_LEAK_TAU_S
#define HL_SHIM_VZ_LEAK_TAU_S 3.0f /* outside the failsafe: re-anchors the estimate at rest */
#endif
#ifndef HL_SHIM_VZ_LEAK_FAILSAFE_TAU_S
#define HL_SHIM_VZ_LEAK_FAILSAFE_TAU_S 10.0f /* in the failsafe: keeps the descent speed */
#endif
/* Touchdown: measured body-z specific force exceeding what the produced thrust explains (the
 * ground carries part of the weight), after a first-order filter of HL_SHIM_TOUCHDOWN_FILTER_S.
 * Contact starts when the excess passes HL_SHIM_TOUCHDOWN_EXCESS (0.1 g: the impact, or a
 * tenth of the weight on the ground) and lasts while it stays above HL_SHIM_TOUCHDOWN_HOLD
 * (0.04 g); held for TOUCHDOWN_TIME_S it is a touchdown. */
#ifndef HL_SHIM_TOUCHDOWN_EXCESS
#define HL_SHIM_TOUCHDOWN_EXCESS (0.1f * 9.80665f)
#endif
#ifndef HL_SHIM_TOUCHDOWN_HOLD
#define HL_SHIM_TOUCHDOWN_HOLD (0.04f * 9.80665f)
#endif
#ifndef HL_SHIM_TOUCHDOWN_FILTER_S
#define HL_SHIM_TOUCHDOWN_FILTER_S 0.05f
#endif
/* The hover-thrust estimate learns only while the collective is above this fraction of
 * MASS_KG * g (airborne) and the body-z specific force is within [0.5 g, 2 g]. */
#ifndef HL_SHIM_HOVER_LEARN_MIN
#define HL_SHIM_HOVER_LEARN_MIN 0.5f
#endif
/* Sensor plausibility (beyond finiteness). */
#ifndef HL_SHIM_MAX_BODY_RATE
#define HL_SHIM_MAX_BODY_RATE 35.0f /* rad/s (the 3DM-GX3 reads up to 1200 deg/s) */
#endif
#ifndef HL_SHIM_MAX_SPECIFIC_FORCE
#define HL_SHIM_MAX_SPECIFIC_FORCE 200.0f /* m/s^2 (about 20 g) */
#endif
#ifndef HL_SHIM_MAX_BATTERY_V
#define HL_SHIM_MAX_BATTERY_V 60.0f
#endif

/* C declarations, also read by C++ translation units: keep C's typedef. */
/* NOLINTBEGIN(modernize-use-using) */
/* ---- the parameter set in force, with what is derived from it ----------------------------- */
typedef struct {
  float p[HL_PARAM_COUNT]; /* values, slot order of hoverlink/params.h */
  uint8_t generation;      /* 0: none applied */
  hl_mixer mixer;
  float inertia[3];
  float cos_tilt_limit;
  uint32_t link_timeout_ms, cutoff_ms, touchdown_ms, recovery_ms, psi_period_ms;
  uint8_t radio_enable;
} hl_shim_config;

/* Checks what the shim itself needs of a complete set, beyond hl_params_check_set (mixer
 * geometry invertible, a descent loop that can descend), and derives the rest. Returns
 * HL_PARAM_COUNT when usable, else the index of the offending parameter (cfg unchanged). */
unsigned hl_shim_config_derive(const float params[HL_PARAM_COUNT], uint8_t generation,
                               hl_shim_config* cfg);

/* ---- counters: every input refused or output dropped is counted ----------------------------- */
typedef struct {
  uint32_t ticks;        /* control ticks run */
  uint32_t bad_imu;      /* IMU samples refused (non-finite or implausible) */
  uint32_t bad_radio;    /* radio readings refused (offsets taken as zero) */
  uint32_t bad_battery;  /* battery readings refused */
  uint32_t bad_command;  /* authentic COMMANDs refused (thrust above THRUST_MAX_N, ...) */
  uint32_t imu_timeouts; /* armed with no IMU sample for HL_SHIM_IMU_TIMEOUT_MS */
  uint32_t commands;     /* COMMANDs accepted */
  uint32_t heartbeats;
  uint32_t kills;             /* KILL flags honoured */
  uint32_t arm_refusals;      /* arm requests refused (reason in last_fault) */
  uint32_t sessions;          /* sessions started (accepted SYNCs) */
  uint32_t params_pages;      /* PARAMS pages received */
  uint32_t params_applied;    /* parameter sets applied */
  uint32_t params_refused;    /* pages refused (OUT_OF_RANGE, BAD_PAGE, INCONSISTENT) */
  uint32_t mixer_saturations; /* ticks where the collective gave way */
  uint32_t mixer_clamps;      /* ticks with a motor clamped to idle or max */
  uint32_t nonfinite_outputs; /* ticks whose merged command was not finite: motors idle */
  uint32_t tx_frames, tx_bytes;
  uint32_t tx_dropped_telemetry, tx_dropped_hello, tx_dropped_ack;
  uint32_t tx_short_writes; /* the HAL took less than a whole frame (must not happen) */
  uint8_t last_fault;       /* hl_shim_reason of the last refused input or arm request */
} hl_shim_counters;

/* ---- inputs of one control tick -------------------------------------------------------------- */
typedef struct {
  hl_imu_sample imu;
  float radio[HL_RADIO_CHANNELS]; /* normalised [-1, 1] */
  float battery_v;
} hl_shim_inputs;

/* ---- the whole state --------------------------------------------------------------------------
 */
typedef struct {
  hl_link link;
  hl_shim_config cfg; /* in force */

  /* parameter pages being staged */
  float staged[HL_PARAM_COUNT];
  uint8_t staged_generation;
  uint16_t staged_mask;

  /* latest accepted COMMAND */
  hl_command cmd;
  uint16_t cmd_seq;
  uint32_t cmd_ms;          /* when it arrived */
  uint32_t stream_start_ms; /* start of the current unbroken run of valid COMMANDs */
  uint8_t have_cmd;         /* cmd is valid */
  uint8_t stream_ok;        /* stream_start_ms is valid (no refusal or gap since) */
  uint8_t arm_released;     /* a COMMAND without ARM has been seen since the last lock-out */
  uint8_t arm_request;      /* ARM was raised after being dropped; pending until armed */
  uint8_t kill_latched;

  /* flight state */
  uint8_t state;  /* hl_shim_state */
  uint8_t reason; /* hl_shim_reason of the last state change or refusal */
  uint32_t state_since_ms;

  /* sensors */
  hl_imu_sample imu;    /* last valid sample */
  uint8_t imu_valid;    /* imu holds a valid sample */
  float paper_rates[3]; /* phi', theta', psi' of the last valid sample */
  float battery_v;      /* last valid reading (0 if none) */
  uint32_t last_imu_ms; /* arrival of the last sample, valid or not */
  uint32_t bad_imu_since_ms;
  uint8_t bad_imu_run; /* the samples since bad_imu_since_ms were all invalid */
  uint32_t last_tick_ms;
  uint8_t ticked; /* a tick has run (last_tick_ms valid) */

  /* estimators */
  float vz_est;      /* vertical speed (m/s), leaky integral of world vertical f - g */
  float mass_eff_kg; /* hover-thrust estimate / g: produced thrust per unit of specific force */
  float fs_integral; /* failsafe vertical loop integral (m/s^2) */
  float fs_thrust_n; /* failsafe collective (slew-limited) */
  float td_excess;   /* filtered unexplained specific force (m/s^2) */
  uint32_t td_since_ms;
  uint8_t td_active;
  hl_yaw_oic yaw;

  /* output */
  uint16_t pwm[HL_MOTOR_COUNT];
  float collective_n; /* collective produced by the last tick (N) */
  float tau_cmd[3];   /* merged normalised torques of the last tick (diagnostic) */
  uint8_t pwm_dirty;  /* pwm changed outside a control tick (KILL): write it now */

  /* transmit scheduling */
  hl_params_ack acks[HL_SHIM_ACK_QUEUE];
  uint8_t ack_count;
  uint8_t hello_pending, telemetry_pending;
  uint32_t hello_last_ms;
  uint32_t tlm_next_us; /* next telemetry due, microseconds modulo 2^32 */
  uint32_t tx_tokens;   /* line budget, milli-bytes */
  uint32_t tx_last_ms;
  uint8_t tx_started;
  uint8_t tx_buf[HL_MAX_WIRE_FRAME + 1u];

  hl_shim_counters counters;
} hl_shim;

/* ---- the loop through the HAL -----------------------------------------------------------------
 */
/* Initialises from the HAL (key, boot id, clock) and writes the motors-off pulse. */
void hl_shim_start(hl_shim* s);
/* One pass of the main loop: drain serial into the receiver, run a control tick if the IMU
 * has a new sample (radio and battery read with it), write the PWM, send what is due and fits
 * (HELLO, PARAMS_ACK, TELEMETRY). Call it as often as possible, at least at the IMU rate. */
void hl_shim_poll(hl_shim* s);

/* ---- the pure core ------------------------------------------------------------------------------
 */
void hl_shim_init(hl_shim* s, const uint8_t key[HL_KEY_SIZE], uint32_t boot_id, uint32_t now_ms);
/* Feeds received serial bytes; frames are authenticated and acted on at once (PARAMS are
 * staged and applied here, between control ticks; KILL stops the motors here). */
void hl_shim_receive(hl_shim* s, const uint8_t* data, size_t len, uint32_t now_ms);
/* One control tick on a new IMU sample; writes the four pulses. */
void hl_shim_control(hl_shim* s, const hl_shim_inputs* in, uint32_t now_ms,
                     uint16_t pulse_us[HL_MOTOR_COUNT]);
/* Between samples: catches an IMU that has gone silent while armed. Returns 1 if the pulses
 * changed (write s->pwm). */
int hl_shim_idle(hl_shim* s, uint32_t now_ms);
/* Writes the next frame that is due, fits the line budget and fits `tx_space`, and returns
 * its length (0: nothing to send now). Call until it returns 0; write each frame whole. */
size_t hl_shim_next_frame(hl_shim* s, uint32_t now_ms, size_t tx_space, uint8_t* out, size_t cap);

/* ---- the message layer (what hl_shim_receive calls for each accepted frame) --------------------
 */
void hl_shim_on_command(hl_shim* s, const hl_command* cmd, uint16_t seq, uint32_t now_ms);
void hl_shim_on_heartbeat(hl_shim* s, const hl_heartbeat* hb, uint32_t now_ms);
/* Stages one page and queues its PARAMS_ACK; returns the ACK status (hl_ack_status). */
int hl_shim_on_params(hl_shim* s, const hl_params_page* page, uint32_t now_ms);
void hl_shim_on_session(hl_shim* s, uint32_t now_ms);

/* ---- inspection ---------------------------------------------------------------------------------
 */
hl_shim_state hl_shim_state_of(const hl_shim* s);
/* The TELEMETRY the shim would send now. */
void hl_shim_telemetry(const hl_shim* s, hl_telemetry* out);
/* Hover-thrust estimate (N): the collective that holds the vehicle level at 1 g. */
float hl_shim_hover_thrust(const hl_shim* s);
/* NOLINTEND(modernize-use-using) */

#ifdef __cplusplus
}
#endif

#endif /* HOVERLINK_SHIM_SHIM_H */
