/* Host HAL (see hoverlink/shim/host_hal.h). The hl_hal_* functions and the hl_host_* API live
 * in this one object file on purpose: whoever links the host API also gets the HAL that
 * hoverlink_shim's main loop calls. */
#include "hoverlink/shim/host_hal.h"

#include <string.h>

#include "hoverlink/conventions.h"

/* The vehicle being polled: the HAL has no context argument (as on the Rabbit). */
static hl_host_vehicle* g_vehicle = NULL;

void hl_host_init(hl_host_vehicle* v, const uint8_t key[HL_KEY_SIZE], uint32_t boot_id,
                  uint32_t start_ms) {
  hl_host_vehicle* saved = g_vehicle;
  memset(v, 0, sizeof *v);
  v->now_ms = start_ms;
  memcpy(v->key, key, HL_KEY_SIZE);
  v->boot_id = boot_id;
  v->tx_capacity = HL_HOST_TX_CAPACITY;
  v->imu.fz = HL_STANDARD_GRAVITY;
  g_vehicle = v;
  hl_shim_start(&v->shim);
  g_vehicle = saved;
}

void hl_host_advance(hl_host_vehicle* v, uint32_t dt_ms) {
  v->now_ms += dt_ms;
}

uint32_t hl_host_now(const hl_host_vehicle* v) {
  return v->now_ms;
}

size_t hl_host_serial_feed(hl_host_vehicle* v, const uint8_t* data, size_t len) {
  size_t i = 0u;
  for (i = 0; i < len; ++i) {
    if (v->rx_count >= HL_HOST_RX_CAPACITY) {
      v->rx_overflow_bytes += (uint32_t)(len - i);
      break;
    }
    v->rx[(v->rx_head + v->rx_count) % HL_HOST_RX_CAPACITY] = data[i];
    v->rx_count++;
  }
  return i;
}

size_t hl_host_serial_take(hl_host_vehicle* v, uint8_t* out, size_t cap) {
  const size_t n = cap < v->tx_count ? cap : v->tx_count;
  if (n > 0) {
    memcpy(out, v->tx, n);
    memmove(v->tx, v->tx + n, v->tx_count - n);
    v->tx_count -= n;
  }
  return n;
}

size_t hl_host_serial_pending(const hl_host_vehicle* v) {
  return v->tx_count;
}

void hl_host_set_tx_capacity(hl_host_vehicle* v, size_t capacity) {
  v->tx_capacity = capacity > HL_HOST_TX_CAPACITY ? HL_HOST_TX_CAPACITY : capacity;
}

void hl_host_set_imu(hl_host_vehicle* v, const hl_imu_sample* sample) {
  v->imu = *sample;
  v->imu_fresh = 1;
}

void hl_host_set_radio(hl_host_vehicle* v, const float normalised[HL_RADIO_CHANNELS]) {
  memcpy(v->radio, normalised, sizeof v->radio);
}

void hl_host_set_battery(hl_host_vehicle* v, float volts) {
  v->battery_v = volts;
}

void hl_host_poll(hl_host_vehicle* v) {
  hl_host_vehicle* saved = g_vehicle;
  g_vehicle = v;
  hl_shim_poll(&v->shim);
  g_vehicle = saved;
}

void hl_host_step(hl_host_vehicle* v, uint32_t dt_ms, const hl_imu_sample* sample) {
  hl_host_advance(v, dt_ms);
  if (sample != NULL) {
    hl_host_set_imu(v, sample);
  }
  hl_host_poll(v);
}

void hl_host_pwm(const hl_host_vehicle* v, uint16_t out[HL_MOTOR_COUNT]) {
  memcpy(out, v->pwm, sizeof v->pwm);
}

const hl_shim* hl_host_shim(const hl_host_vehicle* v) {
  return &v->shim;
}

/* ---- the HAL (hoverlink/shim/hal.h) on the vehicle being polled ----------------------------- */

uint32_t hl_hal_millis(void) {
  return g_vehicle ? g_vehicle->now_ms : 0u;
}

size_t hl_hal_serial_read(uint8_t* buf, size_t cap) {
  size_t n = 0;
  hl_host_vehicle* v = g_vehicle;
  if (v == NULL) {
    return 0;
  }
  while (n < cap && v->rx_count > 0) {
    buf[n++] = v->rx[v->rx_head];
    v->rx_head = (v->rx_head + 1u) % HL_HOST_RX_CAPACITY;
    v->rx_count--;
  }
  return n;
}

size_t hl_hal_serial_tx_space(void) {
  const hl_host_vehicle* v = g_vehicle;
  return v ? v->tx_capacity - v->tx_count : 0u;
}

size_t hl_hal_serial_write(const uint8_t* data, size_t len) {
  hl_host_vehicle* v = g_vehicle;
  size_t n = 0u;
  if (v == NULL) {
    return 0;
  }
  n = v->tx_capacity - v->tx_count;
  if (n > len) {
    n = len;
  }
  memcpy(v->tx + v->tx_count, data, n);
  v->tx_count += n;
  return n;
}

int hl_hal_imu_read(hl_imu_sample* out) {
  hl_host_vehicle* v = g_vehicle;
  if (v == NULL || !v->imu_fresh) {
    return 0;
  }
  *out = v->imu;
  v->imu_fresh = 0;
  return 1;
}

void hl_hal_radio_read(float out[HL_RADIO_CHANNELS]) {
  if (g_vehicle) {
    memcpy(out, g_vehicle->radio, sizeof g_vehicle->radio);
  } else {
    memset(out, 0, sizeof(float) * HL_RADIO_CHANNELS);
  }
}

float hl_hal_battery_v(void) {
  return g_vehicle ? g_vehicle->battery_v : 0.0f;
}

void hl_hal_pwm_write(const uint16_t pulse_us[HL_MOTOR_COUNT]) {
  if (g_vehicle) {
    memcpy(g_vehicle->pwm, pulse_us, sizeof g_vehicle->pwm);
    g_vehicle->pwm_writes++;
  }
}

const uint8_t* hl_hal_link_key(void) {
  static const uint8_t zero[HL_KEY_SIZE] = {0};
  return g_vehicle ? g_vehicle->key : zero;
}

uint32_t hl_hal_boot_id(void) {
  return g_vehicle ? g_vehicle->boot_id : 0u;
}
