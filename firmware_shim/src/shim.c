/* The onboard shim's pure core (see hoverlink/shim/shim.h and firmware_shim/README.md). */
#include "hoverlink/shim/shim.h"

#include <math.h>
#include <string.h>

#include "hoverlink/conventions.h"

#define HL_G HL_STANDARD_GRAVITY
#define HL_PAGES_ALL ((uint16_t)((1u << HL_PARAM_PAGES) - 1u))

/* Defaults before any parameter set is in force (arming is refused then anyway). */
#define HL_DEFAULT_LINK_TIMEOUT_MS 500u
#define HL_DEFAULT_RECOVERY_MS 100u

static int finitef(float x) {
  return !isnan(x) && !isinf(x);
}

static float clamp_range(float x, float lo, float hi) {
  if (x < lo) {
    return lo;
  }
  if (x > hi) {
    return hi;
  }
  return x;
}

static uint32_t seconds_to_ms(float seconds) {
  const float ms = seconds * 1000.0f + 0.5f;
  if (!(ms >= 1.0f)) {
    return 1u;
  }
  if (ms > 4.0e9f) {
    return 4000000000u;
  }
  return (uint32_t)ms;
}

static int is_armed_state(uint8_t st) {
  return st == HL_SHIM_ARMED || st == HL_SHIM_FLYING || st == HL_SHIM_FAILSAFE;
}

/* ---- configuration ------------------------------------------------------------------------- */

unsigned hl_shim_config_derive(const float p[HL_PARAM_COUNT], uint8_t generation,
                               hl_shim_config* cfg) {
  hl_mixer mixer;
  unsigned bad = hl_mixer_init(&mixer, p);
  if (bad != HL_PARAM_COUNT) {
    return bad;
  }
  /* a failsafe that cannot descend is not a failsafe */
  if (!(p[HL_P_DESCENT_VEL_GAIN] > 0.0f) || !finitef(p[HL_P_DESCENT_VEL_GAIN])) {
    return HL_P_DESCENT_VEL_GAIN;
  }
  if (!(p[HL_P_MASS_KG] > 0.0f) || !finitef(p[HL_P_MASS_KG])) {
    return HL_P_MASS_KG;
  }
  /* the vehicle must be able to hover with a margin for the attitude differential */
  if (!(mixer.collective_max_n > p[HL_P_MASS_KG] * HL_G) ||
      !(4.0f * mixer.t_max_n > p[HL_P_MASS_KG] * HL_G)) {
    return HL_P_THRUST_MAX_N;
  }
  memcpy(cfg->p, p, sizeof cfg->p);
  cfg->generation = generation;
  cfg->mixer = mixer;
  cfg->inertia[0] = p[HL_P_INERTIA_XX];
  cfg->inertia[1] = p[HL_P_INERTIA_YY];
  cfg->inertia[2] = p[HL_P_INERTIA_ZZ];
  cfg->cos_tilt_limit = cosf(p[HL_P_TILT_LIMIT]);
  cfg->link_timeout_ms = seconds_to_ms(p[HL_P_LINK_TIMEOUT_S]);
  cfg->cutoff_ms = seconds_to_ms(p[HL_P_FAILSAFE_CUTOFF_S]);
  cfg->touchdown_ms = seconds_to_ms(p[HL_P_TOUCHDOWN_TIME_S]);
  cfg->recovery_ms = seconds_to_ms(p[HL_P_RECOVERY_TIME_S]);
  cfg->psi_period_ms = seconds_to_ms(p[HL_P_PSI_PERIOD_S]);
  cfg->radio_enable = (uint8_t)(p[HL_P_RADIO_ENABLE] == 1.0f);
  return HL_PARAM_COUNT;
}

static uint32_t link_timeout_ms(const hl_shim* s) {
  return s->cfg.generation ? s->cfg.link_timeout_ms : HL_DEFAULT_LINK_TIMEOUT_MS;
}

static uint32_t recovery_ms(const hl_shim* s) {
  return s->cfg.generation ? s->cfg.recovery_ms : HL_DEFAULT_RECOVERY_MS;
}

/* ---- outputs and state changes ------------------------------------------------------------- */

static void motors_off(hl_shim* s) {
  const uint16_t off =
      s->cfg.generation ? s->cfg.mixer.pwm_off : (uint16_t)HL_SHIM_DEFAULT_PWM_OFF_US;
  int i = 0;
  for (i = 0; i < HL_MOTOR_COUNT; ++i) {
    s->pwm[i] = off;
  }
  s->collective_n = 0.0f;
  s->pwm_dirty = 1u;
}

static void reset_touchdown(hl_shim* s) {
  s->td_excess = 0.0f;
  s->td_active = 0u;
  s->td_since_ms = 0u;
}

float hl_shim_hover_thrust(const hl_shim* s) {
  return s->mass_eff_kg * HL_G;
}

static void set_state(hl_shim* s, hl_shim_state st, hl_shim_reason why, uint32_t now_ms) {
  s->state = (uint8_t)st;
  s->reason = (uint8_t)why;
  s->state_since_ms = now_ms;
  switch (st) {
    case HL_SHIM_DISARMED:
    case HL_SHIM_LANDED:
      motors_off(s);
      s->arm_request = 0u;
      /* only the drop of ARM itself counts as the release a re-arm needs */
      if (why != HL_REASON_DISARM_COMMAND) {
        s->arm_released = 0u;
      }
      reset_touchdown(s);
      break;
    case HL_SHIM_ARMED:
      hl_yaw_oic_reset(&s->yaw);
      s->vz_est = 0.0f;
      s->mass_eff_kg = s->cfg.p[HL_P_MASS_KG];
      s->fs_integral = 0.0f;
      s->fs_thrust_n = 0.0f;
      reset_touchdown(s);
      break;
    case HL_SHIM_FLYING:
      reset_touchdown(s);
      break;
    case HL_SHIM_FAILSAFE: {
      float c = s->imu_valid ? hl_cos_tilt(s->imu.phi, s->imu.theta) : 1.0f;
      if (!(c > 0.5f)) {
        c = 0.5f;
      }
      s->fs_integral = 0.0f;
      s->fs_thrust_n = hl_shim_hover_thrust(s) / c; /* start from the last hover thrust */
      reset_touchdown(s);
      break;
    }
  }
}

static void do_kill(hl_shim* s, uint32_t now_ms) {
  s->counters.kills++;
  s->kill_latched = 1u;
  s->arm_request = 0u;
  s->arm_released = 0u;
  if (is_armed_state(s->state)) {
    set_state(s, HL_SHIM_LANDED, HL_REASON_KILL, now_ms);
  } else {
    s->reason = (uint8_t)HL_REASON_KILL;
    motors_off(s);
  }
}

static void refuse_arm(hl_shim* s, hl_shim_reason why) {
  if (s->reason != (uint8_t)why || s->counters.last_fault != (uint8_t)why) {
    s->counters.arm_refusals++;
  }
  s->reason = (uint8_t)why;
  s->counters.last_fault = (uint8_t)why;
}

/* ---- init ------------------------------------------------------------------------------------ */

void hl_shim_init(hl_shim* s, const uint8_t key[HL_KEY_SIZE], uint32_t boot_id, uint32_t now_ms) {
  memset(s, 0, sizeof *s);
  hl_link_init(&s->link, HL_ROLE_VEHICLE, key, boot_id);
  s->state = (uint8_t)HL_SHIM_DISARMED;
  s->reason = (uint8_t)HL_REASON_BOOT;
  s->state_since_ms = now_ms;
  s->last_imu_ms = now_ms;
  s->hello_pending = 1u; /* announce at once */
  s->hello_last_ms = now_ms;
  hl_yaw_oic_reset(&s->yaw);
  motors_off(s);
}

/* ---- the message layer ---------------------------------------------------------------------- */

void hl_shim_on_session(hl_shim* s, uint32_t now_ms) {
  s->counters.sessions++;
  s->ack_count = 0u; /* ACKs of the old session cannot be sealed any more */
  s->telemetry_pending = 0u;
  s->hello_pending = 1u; /* show the new session_g at once */
  s->hello_last_ms = now_ms;
}

void hl_shim_on_heartbeat(hl_shim* s, const hl_heartbeat* hb, uint32_t now_ms) {
  s->counters.heartbeats++;
  if (hb->flags & HL_CMD_FLAG_KILL) {
    do_kill(s, now_ms);
  }
}

void hl_shim_on_command(hl_shim* s, const hl_command* c, uint16_t seq, uint32_t now_ms) {
  int valid = 0;
  if (c->flags & HL_CMD_FLAG_KILL) {
    do_kill(s, now_ms); /* honoured even if the rest of the command is refused */
  }
  valid = finitef(c->thrust_n) && finitef(c->tau_phi) && finitef(c->tau_theta) &&
          c->thrust_n >= 0.0f && (c->flags & (uint8_t)~HL_CMD_FLAGS_DEFINED) == 0u;
  if (valid && s->cfg.generation && c->thrust_n > s->cfg.p[HL_P_THRUST_MAX_N]) {
    valid = 0;
  }
  if (!valid) {
    s->counters.bad_command++;
    s->counters.last_fault = (uint8_t)HL_REASON_BAD_INPUT;
    s->stream_ok = 0u; /* a refused command breaks the stream; it does not refresh the link */
    return;
  }
  s->counters.commands++;
  if (!s->stream_ok || !s->have_cmd || now_ms - s->cmd_ms > link_timeout_ms(s)) {
    s->stream_start_ms = now_ms;
    s->stream_ok = 1u;
  }
  s->cmd = *c;
  s->cmd_seq = seq;
  s->cmd_ms = now_ms;
  s->have_cmd = 1u;

  if (c->flags & HL_CMD_FLAG_KILL) {
    return; /* killed above; ARM is not looked at while KILL is set */
  }
  if (!(c->flags & HL_CMD_FLAG_ARM)) {
    /* ARM dropped (and no KILL): releases the kill latch and allows the next arm */
    s->arm_request = 0u;
    s->arm_released = 1u;
    s->kill_latched = 0u;
    /* disarm: motors off. In FAILSAFE the operator's ARM is not listened to (the link may
     * be a restarted daemon that has not armed): only KILL stops a failsafe descent. */
    if (s->state == HL_SHIM_ARMED || s->state == HL_SHIM_FLYING || s->state == HL_SHIM_LANDED) {
      set_state(s, HL_SHIM_DISARMED, HL_REASON_DISARM_COMMAND, now_ms);
    }
  } else if (s->arm_released && !s->kill_latched) {
    s->arm_request = 1u; /* ARM raised after being dropped */
    s->arm_released = 0u;
  }
}

static void queue_ack(hl_shim* s, const hl_params_ack* ack) {
  if (s->ack_count >= HL_SHIM_ACK_QUEUE) {
    /* keep the newest: drop the oldest (the ground resends unacknowledged pages) */
    memmove(&s->acks[0], &s->acks[1], sizeof s->acks[0] * (HL_SHIM_ACK_QUEUE - 1u));
    s->ack_count = (uint8_t)(HL_SHIM_ACK_QUEUE - 1u);
    s->counters.tx_dropped_ack++;
  }
  s->acks[s->ack_count++] = *ack;
}

static void on_params_applied(hl_shim* s) {
  int i = 0;
  s->counters.params_applied++;
  if (!is_armed_state(s->state)) {
    s->mass_eff_kg = s->cfg.p[HL_P_MASS_KG];
    motors_off(s); /* the off pulse may have changed */
    return;
  }
  /* armed: the next tick mixes with the new set; until then keep the pulses in its range */
  for (i = 0; i < HL_MOTOR_COUNT; ++i) {
    if (s->pwm[i] < s->cfg.mixer.pwm_lo) {
      s->pwm[i] = s->cfg.mixer.pwm_lo;
      s->pwm_dirty = 1u;
    } else if (s->pwm[i] > s->cfg.mixer.pwm_hi) {
      s->pwm[i] = s->cfg.mixer.pwm_hi;
      s->pwm_dirty = 1u;
    }
  }
}

int hl_shim_on_params(hl_shim* s, const hl_params_page* page, uint32_t now_ms) {
  hl_params_ack ack;
  unsigned i = 0u, base = 0u;
  (void)now_ms;
  s->counters.params_pages++;
  ack.generation = page->generation;
  ack.page = page->page;
  ack.status = (uint8_t)HL_ACK_STAGED;
  ack.bad_slot = (uint8_t)HL_ACK_NO_SLOT;
  ack.received_mask = 0u;

  if (page->generation == 0u || page->page_count != HL_PARAM_PAGES ||
      page->page >= HL_PARAM_PAGES) {
    ack.status = (uint8_t)HL_ACK_BAD_PAGE;
    ack.received_mask = page->generation == s->staged_generation ? s->staged_mask : 0u;
    goto refused;
  }
  base = (unsigned)page->page * HL_PARAMS_PER_PAGE;
  for (i = 0; i < HL_PARAMS_PER_PAGE; ++i) {
    if (!hl_param_value_ok(base + i, page->values[i])) {
      ack.status = (uint8_t)HL_ACK_OUT_OF_RANGE;
      ack.bad_slot = (uint8_t)(base + i);
      ack.received_mask = page->generation == s->staged_generation ? s->staged_mask : 0u;
      goto refused;
    }
  }
  if (s->cfg.generation != 0u && page->generation == s->cfg.generation) {
    /* a resend of the generation in force (its APPLIED was lost): it must be that set */
    for (i = 0; i < HL_PARAMS_PER_PAGE; ++i) {
      /* bit for bit, as the wire carries them (the values are finite: checked above) */
      /* NOLINTNEXTLINE(bugprone-suspicious-memory-comparison) */
      if (memcmp(&page->values[i], &s->cfg.p[base + i], sizeof(float)) != 0) {
        ack.status = (uint8_t)HL_ACK_INCONSISTENT;
        ack.bad_slot = (uint8_t)(base + i);
        ack.received_mask = HL_PAGES_ALL;
        goto refused;
      }
    }
    ack.status = (uint8_t)HL_ACK_APPLIED;
    ack.received_mask = HL_PAGES_ALL;
    queue_ack(s, &ack);
    return (int)ack.status;
  }
  if (page->generation != s->staged_generation) {
    /* a page of a new generation discards the staged pages of the old one */
    s->staged_generation = page->generation;
    s->staged_mask = 0u;
  }
  memcpy(&s->staged[base], page->values, sizeof page->values);
  s->staged_mask = (uint16_t)(s->staged_mask | (1u << page->page));
  ack.received_mask = s->staged_mask;
  if (s->staged_mask == HL_PAGES_ALL) {
    unsigned bad = hl_params_check_set(s->staged);
    if (bad == HL_PARAM_COUNT) {
      bad = hl_shim_config_derive(s->staged, page->generation, &s->cfg); /* the atomic switch */
    }
    if (bad != HL_PARAM_COUNT) {
      ack.status = (uint8_t)HL_ACK_INCONSISTENT;
      ack.bad_slot = (uint8_t)(bad < HL_PARAM_COUNT ? bad : HL_ACK_NO_SLOT);
      goto refused;
    }
    ack.status = (uint8_t)HL_ACK_APPLIED;
    on_params_applied(s);
  }
  queue_ack(s, &ack);
  return (int)ack.status;

refused:
  s->counters.params_refused++;
  queue_ack(s, &ack);
  return (int)ack.status;
}

/* ---- receive ----------------------------------------------------------------------------------
 */

static void dispatch(hl_shim* s, const hl_rx_frame* f, uint32_t now_ms) {
  switch (f->type) {
    case HL_MSG_SYNC:
      if (f->session_started) {
        hl_shim_on_session(s, now_ms);
      }
      break;
    case HL_MSG_COMMAND: {
      hl_command c;
      if (f->payload_len == HL_COMMAND_PAYLOAD && hl_command_unpack(f->payload, &c) >= 0) {
        hl_shim_on_command(s, &c, f->seq, now_ms);
      } else {
        s->counters.bad_command++;
        s->counters.last_fault = (uint8_t)HL_REASON_BAD_INPUT;
      }
      break;
    }
    case HL_MSG_HEARTBEAT: {
      hl_heartbeat hb;
      if (f->payload_len == HL_HEARTBEAT_PAYLOAD && hl_heartbeat_unpack(f->payload, &hb) >= 0) {
        hl_shim_on_heartbeat(s, &hb, now_ms);
      }
      break;
    }
    case HL_MSG_PARAMS: {
      hl_params_page pg;
      if (f->payload_len == HL_PARAMS_PAYLOAD && hl_params_page_unpack(f->payload, &pg) >= 0) {
        (void)hl_shim_on_params(s, &pg, now_ms);
      } else {
        s->counters.params_refused++;
      }
      break;
    }
    default:
      break; /* the receiver refuses every other type */
  }
}

void hl_shim_receive(hl_shim* s, const uint8_t* data, size_t len, uint32_t now_ms) {
  size_t i = 0u;
  for (i = 0; i < len; ++i) {
    hl_rx_frame f;
    if (hl_link_receive_byte(&s->link, data[i], &f) == HL_RX_OK) {
      dispatch(s, &f, now_ms);
    }
  }
}

/* ---- the control tick --------------------------------------------------------------------- */

static int imu_plausible(const hl_imu_sample* m) {
  const float a = 3.2f; /* angles within +-pi, with rounding margin */
  const float w = HL_SHIM_MAX_BODY_RATE, f = HL_SHIM_MAX_SPECIFIC_FORCE;
  /* each comparison is false for NaN; fabsf(inf) fails the bound */
  return fabsf(m->phi) <= a && fabsf(m->theta) <= a && fabsf(m->psi) <= 2.0f * a &&
         fabsf(m->p) <= w && fabsf(m->q) <= w && fabsf(m->r) <= w && fabsf(m->fx) <= f &&
         fabsf(m->fy) <= f && fabsf(m->fz) <= f;
}

static void paper_rates_of(const hl_imu_sample* m, float out[3]) {
  const float body[3] = {m->p, m->q, m->r};
  if (fabsf(cosf(m->phi)) < 0.05f) {
    /* at |phi| ~ 90 deg the kinematics are singular (the tilt limit is far below): small-angle
     * form, only so that nothing divides by zero */
    out[0] = HL_PAPER_TO_BODY_SIGN_ROLL * body[0];
    out[1] = HL_PAPER_TO_BODY_SIGN_PITCH * body[1];
    out[2] = HL_PAPER_TO_BODY_SIGN_YAW * body[2];
    return;
  }
  hl_body_rates_to_paper_rates(m->phi, m->theta, body, out);
}

static float failsafe_thrust(hl_shim* s, float dt, float cos_tilt) {
  const float k = s->cfg.p[HL_P_DESCENT_VEL_GAIN];
  const float ki = 0.5f * k * k; /* PI on v' = a: s^2 + k s + k^2/2, zeta = 0.71 */
  const float amax = HL_SHIM_FAILSAFE_ACCEL_MAX;
  const float e = -s->cfg.p[HL_P_DESCENT_RATE] - s->vz_est;
  const float hover = hl_shim_hover_thrust(s);
  float a = 0.0f, target = 0.0f, step = 0.0f;
  float c = cos_tilt > 0.5f ? cos_tilt : 0.5f;
  s->fs_integral = hl_clampf(s->fs_integral + ki * e * dt, amax);
  a = k * e + s->fs_integral;
  if (a > amax || a < -amax) {
    a = hl_clampf(a, amax);
    s->fs_integral = hl_clampf(a - k * e, amax); /* anti-windup: integral only fills the gap */
  }
  target = s->mass_eff_kg * (HL_G + a) / c;
  step = HL_SHIM_FAILSAFE_SLEW_PER_S * hover * dt;
  s->fs_thrust_n += hl_clampf(target - s->fs_thrust_n, step);
  return s->fs_thrust_n;
}

/* Ground contact: the accelerometer sees more specific force along body z than the thrust
 * being produced can explain, i.e. the ground carries part of the weight. */
static int touchdown_check(hl_shim* s, float dt, uint32_t now_ms) {
  const float explained = s->mass_eff_kg > 0.0f ? s->collective_n / s->mass_eff_kg : 0.0f;
  const float excess = s->imu.fz - explained;
  const float alpha = dt / (HL_SHIM_TOUCHDOWN_FILTER_S + dt);
  s->td_excess += alpha * (excess - s->td_excess);
  if (s->td_excess > (s->td_active ? HL_SHIM_TOUCHDOWN_HOLD : HL_SHIM_TOUCHDOWN_EXCESS)) {
    if (!s->td_active) {
      s->td_active = 1u;
      s->td_since_ms = now_ms;
    }
    return now_ms - s->td_since_ms >= s->cfg.touchdown_ms;
  }
  s->td_active = 0u;
  return 0;
}

static void learn_hover(hl_shim* s, float dt) {
  const float fz = s->imu.fz;
  const float tau = s->cfg.p[HL_P_HOVER_THRUST_TAU_S];
  if (s->collective_n >= HL_SHIM_HOVER_LEARN_MIN * s->cfg.p[HL_P_MASS_KG] * HL_G &&
      fz >= 0.5f * HL_G && fz <= 2.0f * HL_G && dt > 0.0f) {
    const float sample = s->collective_n / fz;
    s->mass_eff_kg += (dt / (tau + dt)) * (sample - s->mass_eff_kg);
  }
}

void hl_shim_control(hl_shim* s, const hl_shim_inputs* in, uint32_t now_ms,
                     uint16_t pulse_us[HL_MOTOR_COUNT]) {
  float dt = 0.0f;
  float radio[HL_RADIO_CHANNELS] = {0.0f, 0.0f, 0.0f, 0.0f};
  float cos_tilt = 0.0f;
  int link_alive = 0, tilt_bad = 0, i = 0;
  const float* p = s->cfg.p;

  s->counters.ticks++;
  if (s->ticked) {
    uint32_t el = now_ms - s->last_tick_ms;
    if (el > HL_SHIM_MAX_TICK_DT_MS) {
      el = HL_SHIM_MAX_TICK_DT_MS;
    }
    dt = (float)el * 0.001f;
  }
  s->ticked = 1u;
  s->last_tick_ms = now_ms;
  s->last_imu_ms = now_ms;

  /* battery: telemetry only */
  if (in->battery_v >= 0.0f && in->battery_v <= HL_SHIM_MAX_BATTERY_V) {
    s->battery_v = in->battery_v;
  } else {
    s->counters.bad_battery++;
    s->counters.last_fault = (uint8_t)HL_REASON_BAD_INPUT;
  }
  /* radio: an implausible reading counts as centred (no offsets) */
  {
    int ok = 1;
    for (i = 0; i < HL_RADIO_CHANNELS; ++i) {
      if (!(in->radio[i] >= -1.0f && in->radio[i] <= 1.0f)) {
        ok = 0;
      }
    }
    if (ok) {
      for (i = 0; i < HL_RADIO_CHANNELS; ++i) {
        radio[i] = in->radio[i];
      }
    } else {
      s->counters.bad_radio++;
      s->counters.last_fault = (uint8_t)HL_REASON_BAD_INPUT;
    }
  }

  /* IMU: an invalid sample is not used; the last output is held, and if only invalid samples
   * arrive for HL_SHIM_BAD_IMU_MS the motors stop */
  if (!imu_plausible(&in->imu)) {
    s->counters.bad_imu++;
    s->counters.last_fault = (uint8_t)HL_REASON_BAD_INPUT;
    if (!s->bad_imu_run) {
      s->bad_imu_run = 1u;
      s->bad_imu_since_ms = now_ms;
    }
    if (is_armed_state(s->state) && now_ms - s->bad_imu_since_ms >= HL_SHIM_BAD_IMU_MS) {
      set_state(s, s->state == HL_SHIM_ARMED ? HL_SHIM_DISARMED : HL_SHIM_LANDED,
                HL_REASON_BAD_INPUT, now_ms);
    }
    memcpy(pulse_us, s->pwm, sizeof s->pwm);
    s->pwm_dirty = 0u;
    return;
  }
  s->bad_imu_run = 0u;
  s->imu = in->imu;
  s->imu_valid = 1u;
  s->imu.psi = hl_wrap_pi(in->imu.psi);
  paper_rates_of(&s->imu, s->paper_rates);

  /* vertical speed: leaky integral of (world vertical specific force - g) */
  {
    const float f[3] = {s->imu.fx, s->imu.fy, s->imu.fz};
    const float az = hl_world_vertical(s->imu.phi, s->imu.theta, f) - HL_G;
    const float leak =
        s->state == HL_SHIM_FAILSAFE ? HL_SHIM_VZ_LEAK_FAILSAFE_TAU_S : HL_SHIM_VZ_LEAK_TAU_S;
    s->vz_est += dt * (az - s->vz_est / leak);
  }

  cos_tilt = hl_cos_tilt(s->imu.phi, s->imu.theta);
  link_alive = s->have_cmd && now_ms - s->cmd_ms <= link_timeout_ms(s);
  tilt_bad = s->cfg.generation != 0u && cos_tilt < s->cfg.cos_tilt_limit;

  /* ---- state machine ---- */
  switch ((hl_shim_state)s->state) {
    case HL_SHIM_DISARMED:
    case HL_SHIM_LANDED:
      if (!link_alive && s->arm_request) {
        s->arm_request = 0u; /* a request does not outlive the link */
        s->arm_released = 0u;
      }
      if (s->state == HL_SHIM_DISARMED && s->arm_request) {
        const float u_c =
            s->cfg.radio_enable ? p[HL_P_RADIO_SCALE_THRUST] * radio[HL_RADIO_THRUST] : 0.0f;
        if (s->cfg.generation == 0u) {
          refuse_arm(s, HL_REASON_NO_PARAMS);
        } else if (!link_alive || now_ms - s->stream_start_ms < recovery_ms(s) || !s->stream_ok) {
          /* wait for a fresh stream */
        } else if (s->cmd.thrust_n > p[HL_P_ARM_THRUST_MAX_N] ||
                   s->cmd.thrust_n + u_c > p[HL_P_ARM_THRUST_MAX_N]) {
          refuse_arm(s, HL_REASON_THRUST_NOT_ZERO);
        } else if (tilt_bad) {
          refuse_arm(s, HL_REASON_TILT_LIMIT);
        } else {
          s->arm_request = 0u;
          set_state(s, HL_SHIM_ARMED, HL_REASON_ARM_COMMAND, now_ms);
        }
      }
      break;
    case HL_SHIM_ARMED: {
      const float u_c =
          s->cfg.radio_enable ? p[HL_P_RADIO_SCALE_THRUST] * radio[HL_RADIO_THRUST] : 0.0f;
      if (!link_alive) {
        set_state(s, HL_SHIM_DISARMED, HL_REASON_LINK_LOST, now_ms);
      } else if (tilt_bad) {
        set_state(s, HL_SHIM_DISARMED, HL_REASON_TILT_LIMIT, now_ms);
      } else if (s->cmd.thrust_n + u_c > p[HL_P_ARM_THRUST_MAX_N]) {
        set_state(s, HL_SHIM_FLYING, HL_REASON_THRUST, now_ms);
      }
      break;
    }
    case HL_SHIM_FLYING:
      if (!link_alive) {
        set_state(s, HL_SHIM_FAILSAFE, HL_REASON_LINK_LOST, now_ms);
      } else if (tilt_bad) {
        set_state(s, HL_SHIM_FAILSAFE, HL_REASON_TILT_LIMIT, now_ms);
      } else if (s->cmd.flags & HL_CMD_FLAG_LAND) {
        if (touchdown_check(s, dt, now_ms)) {
          set_state(s, HL_SHIM_LANDED, HL_REASON_TOUCHDOWN, now_ms);
        }
      } else {
        reset_touchdown(s);
        learn_hover(s, dt);
      }
      break;
    case HL_SHIM_FAILSAFE:
      if (now_ms - s->state_since_ms >= s->cfg.cutoff_ms) {
        set_state(s, HL_SHIM_LANDED, HL_REASON_CUTOFF_TIMEOUT, now_ms);
      } else if (touchdown_check(s, dt, now_ms)) {
        set_state(s, HL_SHIM_LANDED, HL_REASON_TOUCHDOWN, now_ms);
      }
      break;
  }

  /* ---- output ---- */
  if (s->state == HL_SHIM_ARMED) {
    for (i = 0; i < HL_MOTOR_COUNT; ++i) {
      s->pwm[i] = s->cfg.mixer.pwm_lo;
    }
    s->collective_n = 4.0f * s->cfg.mixer.t_idle_n;
  } else if (s->state == HL_SHIM_FLYING || s->state == HL_SHIM_FAILSAFE) {
    const int fs = s->state == HL_SHIM_FAILSAFE;
    const float lim = p[HL_P_TORQUE_LIMIT];
    float tau_imu[2], tau[3], moment[3], u = 0.0f;
    float u_c = 0.0f, tau_c[3] = {0.0f, 0.0f, 0.0f};
    const float* rates = s->paper_rates;
    const float body[3] = {s->imu.p, s->imu.q, s->imu.r};
    hl_mix_result mix;
    if (s->cfg.radio_enable) {
      u_c = p[HL_P_RADIO_SCALE_THRUST] * radio[HL_RADIO_THRUST];
      tau_c[0] = p[HL_P_RADIO_SCALE_ROLL] * radio[HL_RADIO_ROLL];
      tau_c[1] = p[HL_P_RADIO_SCALE_PITCH] * radio[HL_RADIO_PITCH];
      tau_c[2] = p[HL_P_RADIO_SCALE_YAW] * radio[HL_RADIO_YAW];
    }
    hl_imu_attitude_loop(p, s->imu.phi, s->imu.theta, rates[0], rates[1], tau_imu);
    tau[2] = hl_clampf(
        hl_yaw_oic_step(&s->yaw, p, s->cfg.psi_period_ms, s->imu.psi, rates[2], now_ms) + tau_c[2],
        lim);
    if (!fs) {
      /* the paper's merge: PC + radio calibration + onboard IMU loop */
      u = s->cmd.thrust_n + u_c;
      tau[0] = hl_clampf(s->cmd.tau_phi + tau_c[0] + tau_imu[0], lim);
      tau[1] = hl_clampf(s->cmd.tau_theta + tau_c[1] + tau_imu[1], lim);
    } else {
      /* failsafe: no PC torques; the IMU loop plus a leveling term; descend */
      const float lvl_phi = -(HL_SHIM_LEVEL_KP * s->imu.phi + HL_SHIM_LEVEL_KD * rates[0]);
      const float lvl_theta = -(HL_SHIM_LEVEL_KP * s->imu.theta + HL_SHIM_LEVEL_KD * rates[1]);
      u = failsafe_thrust(s, dt, cos_tilt);
      tau[0] = hl_clampf(tau_c[0] + tau_imu[0] + lvl_phi, lim);
      tau[1] = hl_clampf(tau_c[1] + tau_imu[1] + lvl_theta, lim);
    }
    u = clamp_range(u, 0.0f, s->cfg.mixer.collective_max_n);
    s->tau_cmd[0] = tau[0];
    s->tau_cmd[1] = tau[1];
    s->tau_cmd[2] = tau[2];
    hl_body_moment(s->cfg.inertia, s->imu.phi, s->imu.theta, rates, body, tau, moment);
    hl_mixer_mix(&s->cfg.mixer, u, moment, &mix);
    if (mix.non_finite) {
      s->counters.nonfinite_outputs++;
      s->counters.last_fault = (uint8_t)HL_REASON_BAD_INPUT;
    }
    if (mix.collective_reduced) {
      s->counters.mixer_saturations++;
    }
    if (mix.clamped) {
      s->counters.mixer_clamps++;
    }
    hl_mixer_pulses(&s->cfg.mixer, &mix, s->pwm);
    s->collective_n = mix.collective_n;
  } else {
    motors_off(s);
  }
  s->pwm_dirty = 0u;
  memcpy(pulse_us, s->pwm, sizeof s->pwm);
}

int hl_shim_idle(hl_shim* s, uint32_t now_ms) {
  if (is_armed_state(s->state) && now_ms - s->last_imu_ms > HL_SHIM_IMU_TIMEOUT_MS) {
    s->counters.imu_timeouts++;
    s->counters.last_fault = (uint8_t)HL_REASON_BAD_INPUT;
    set_state(s, s->state == HL_SHIM_ARMED ? HL_SHIM_DISARMED : HL_SHIM_LANDED, HL_REASON_BAD_INPUT,
              now_ms);
  }
  if (s->pwm_dirty) {
    s->pwm_dirty = 0u;
    return 1;
  }
  return 0;
}

/* ---- transmit ---------------------------------------------------------------------------------
 */

hl_shim_state hl_shim_state_of(const hl_shim* s) {
  return (hl_shim_state)s->state;
}

void hl_shim_telemetry(const hl_shim* s, hl_telemetry* t) {
  const hl_link_counters* c = &s->link.counters;
  int i = 0;
  memset(t, 0, sizeof *t);
  if (s->imu_valid) {
    t->roll = s->imu.phi;
    t->pitch = s->imu.theta;
    t->yaw = s->imu.psi;
    t->rate_p = s->imu.p;
    t->rate_q = s->imu.q;
    t->rate_r = s->imu.r;
  }
  for (i = 0; i < HL_MOTOR_COUNT; ++i) {
    t->pwm_us[i] = s->pwm[i];
  }
  t->battery_v = s->battery_v;
  t->state = s->state;
  t->reason = s->reason;
  t->last_command_seq = s->cmd_seq;
  t->frames_accepted = (uint16_t)(c->frames_accepted & 0xFFFFu);
  t->crc_failures = (uint16_t)(c->crc_failures & 0xFFFFu);
  t->auth_failures = (uint16_t)(c->auth_failures & 0xFFFFu);
  t->replays = (uint16_t)(c->replays & 0xFFFFu);
  t->gaps = (uint16_t)(c->gaps & 0xFFFFu);
  t->malformed =
      (uint8_t)((c->framing_errors + c->oversize + c->malformed + c->invalid_payload) & 0xFFu);
  t->params_generation = s->cfg.generation;
}

static uint32_t telemetry_period_us(const hl_shim* s) {
  const float hz =
      s->cfg.generation ? s->cfg.p[HL_P_TELEMETRY_RATE_HZ] : HL_SHIM_DEFAULT_TELEMETRY_HZ;
  return (uint32_t)(1.0e6f / hz + 0.5f);
}

static void schedule(hl_shim* s, uint32_t now_ms) {
  const uint32_t hello_period =
      s->link.in_session ? HL_SHIM_HELLO_PERIOD_SESSION_MS : HL_SHIM_HELLO_PERIOD_NO_SESSION_MS;
  const uint32_t now_us = now_ms * 1000u; /* modulo 2^32: only differences are used */
  const uint32_t since = now_ms - s->hello_last_ms;
  if (since >= hello_period) {
    if (s->hello_pending) {
      s->counters.tx_dropped_hello++;
    }
    s->hello_pending = 1u;
    s->hello_last_ms = since < 2u * hello_period ? s->hello_last_ms + hello_period : now_ms;
  }
  if (!s->link.in_session) {
    s->telemetry_pending = 0u;
    s->tlm_next_us = now_us;
    return;
  }
  if ((int32_t)(now_us - s->tlm_next_us) >= 0) {
    const uint32_t period = telemetry_period_us(s);
    if (s->telemetry_pending) {
      s->counters.tx_dropped_telemetry++; /* the line could not carry the last one in time */
    }
    s->telemetry_pending = 1u;
    s->tlm_next_us += period;
    if ((int32_t)(now_us - s->tlm_next_us) >= 0) {
      s->tlm_next_us = now_us + period; /* fell behind: restart the grid */
    }
  }
}

static void refill(hl_shim* s, uint32_t now_ms) {
  const uint32_t burst = HL_SHIM_TX_BURST_BYTES * 1000u;
  if (!s->tx_started) {
    s->tx_started = 1u;
    s->tx_tokens = burst;
  } else {
    uint32_t el = now_ms - s->tx_last_ms;
    if (el > 1000u) {
      el = 1000u;
    }
    s->tx_tokens += el * HL_SHIM_LINE_BYTES_PER_S; /* milli-bytes per ms = bytes per s */
    if (s->tx_tokens > burst) {
      s->tx_tokens = burst;
    }
  }
  s->tx_last_ms = now_ms;
}

size_t hl_shim_next_frame(hl_shim* s, uint32_t now_ms, size_t tx_space, uint8_t* out, size_t cap) {
  refill(s, now_ms);
  schedule(s, now_ms);
  if (s->ack_count > 0u && !s->link.in_session) {
    s->ack_count = 0u;
  }
  for (;;) {
    size_t need = 0u, len = 0u;
    int kind = 0; /* 1 ack, 2 hello, 3 telemetry */
    if (s->ack_count > 0u) {
      kind = 1;
      need = HL_WIRE_SIZE(HL_PARAMS_ACK_PAYLOAD);
    } else if (s->hello_pending) {
      kind = 2;
      need = HL_WIRE_SIZE(HL_HELLO_PAYLOAD);
    } else if (s->telemetry_pending) {
      kind = 3;
      need = HL_WIRE_SIZE(HL_TELEMETRY_PAYLOAD);
    } else {
      return 0;
    }
    /* strict priority: a frame that does not fit now waits (or is superseded and counted) */
    if (need > tx_space || need > cap || (uint32_t)need * 1000u > s->tx_tokens) {
      return 0;
    }
    if (kind == 1) {
      uint8_t payload[HL_PARAMS_ACK_PAYLOAD];
      if (hl_params_ack_pack(&s->acks[0], payload) >= 0) {
        len = hl_link_seal(&s->link, HL_MSG_PARAMS_ACK, payload, sizeof payload, out, cap);
      }
      memmove(&s->acks[0], &s->acks[1], sizeof s->acks[0] * (HL_SHIM_ACK_QUEUE - 1u));
      s->ack_count--;
      if (len == 0) {
        s->counters.tx_dropped_ack++;
      }
    } else if (kind == 2) {
      len = hl_link_hello(&s->link, s->state, out, cap);
      s->hello_pending = 0u;
      if (len == 0) {
        s->counters.tx_dropped_hello++;
      }
    } else {
      hl_telemetry t;
      uint8_t payload[HL_TELEMETRY_PAYLOAD];
      hl_shim_telemetry(s, &t);
      if (hl_telemetry_pack(&t, payload) >= 0) {
        len = hl_link_seal(&s->link, HL_MSG_TELEMETRY, payload, sizeof payload, out, cap);
      }
      s->telemetry_pending = 0u;
      if (len == 0) {
        s->counters.tx_dropped_telemetry++;
      }
    }
    if (len > 0) {
      s->tx_tokens -= (uint32_t)len * 1000u;
      s->counters.tx_frames++;
      s->counters.tx_bytes += (uint32_t)len;
      return len;
    }
    /* nothing could be written (counted above): try the next item */
  }
}
