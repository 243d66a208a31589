/* The firmware's main loop body: the only code that calls the HAL (hoverlink/shim/hal.h). */
#include "hoverlink/shim/hal.h"
#include "hoverlink/shim/shim.h"

void hl_shim_start(hl_shim* s) {
  hl_shim_init(s, hl_hal_link_key(), hl_hal_boot_id(), hl_hal_millis());
  hl_hal_pwm_write(s->pwm);
  s->pwm_dirty = 0u;
}

void hl_shim_poll(hl_shim* s) {
  uint8_t chunk[32];
  size_t taken = 0;
  hl_shim_inputs in;
  uint32_t now = hl_hal_millis();

  /* 1. serial in: bounded per pass so a flood cannot starve the control tick */
  while (taken < HL_SHIM_RX_MAX_PER_POLL) {
    const size_t n = hl_hal_serial_read(chunk, sizeof chunk);
    if (n == 0) {
      break;
    }
    hl_shim_receive(s, chunk, n, now);
    taken += n;
  }

  /* 2. control tick on a new IMU sample, else the between-samples checks */
  if (hl_hal_imu_read(&in.imu)) {
    uint16_t pulse[HL_MOTOR_COUNT];
    hl_hal_radio_read(in.radio);
    in.battery_v = hl_hal_battery_v();
    hl_shim_control(s, &in, now, pulse);
    hl_hal_pwm_write(pulse);
  } else if (hl_shim_idle(s, now)) {
    hl_hal_pwm_write(s->pwm); /* KILL or a silent IMU: motors off now, not at the next tick */
  }

  /* 3. serial out: whole frames, only what is due, fits the line budget and the HAL buffer */
  for (;;) {
    const size_t len =
        hl_shim_next_frame(s, now, hl_hal_serial_tx_space(), s->tx_buf, sizeof s->tx_buf);
    if (len == 0) {
      break;
    }
    if (hl_hal_serial_write(s->tx_buf, len) != len) {
      s->counters.tx_short_writes++;
    }
  }
}
