/*
 * Host HAL: a virtual vehicle on a virtual millisecond clock that runs the real shim
 * (hl_shim_poll) for the tests and the simulator (daemon/sim). Not built for the vehicle.
 *
 * One hl_host_vehicle holds the virtual hardware and the shim. Nothing happens on its own:
 * the caller moves the clock, feeds serial bytes, sets sensor values and calls
 * hl_host_poll (or hl_host_step, which does all of it for one tick). Several vehicles may
 * exist; the HAL functions act on the one being polled, so poll them from one thread at a
 * time (the HAL has no thread-local storage in C99).
 *
 * Units and conventions: SI, hoverlink/conventions.h (paper angles, body FLU), motor
 * numbering of hoverlink/shim/airframe.h.
 */
#ifndef HOVERLINK_SHIM_HOST_HAL_H
#define HOVERLINK_SHIM_HOST_HAL_H

#include <stddef.h>
#include <stdint.h>

#include "hoverlink/shim/hal.h"
#include "hoverlink/shim/shim.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HL_HOST_RX_CAPACITY 512u /* the Rabbit's serial receive buffer (bytes) */
#define HL_HOST_TX_CAPACITY 255u /* the Rabbit's serial transmit buffer (bytes) */

/* C declarations, also read by C++ translation units: keep C's typedef. */
/* NOLINTBEGIN(modernize-use-using) */
typedef struct {
  hl_shim shim;
  uint32_t now_ms;
  uint8_t key[HL_KEY_SIZE];
  uint32_t boot_id;
  /* serial, ground -> vehicle: ring buffer the shim reads */
  uint8_t rx[HL_HOST_RX_CAPACITY];
  size_t rx_head, rx_count;
  uint32_t rx_overflow_bytes; /* bytes fed while the receive buffer was full (lost, as on a UART) */
  /* serial, vehicle -> ground: what the shim wrote and the caller has not taken yet */
  uint8_t tx[HL_HOST_TX_CAPACITY];
  size_t tx_count;
  size_t tx_capacity; /* <= HL_HOST_TX_CAPACITY */
  /* sensors */
  hl_imu_sample imu;
  int imu_fresh;
  float radio[HL_RADIO_CHANNELS];
  float battery_v;
  /* actuators */
  uint16_t pwm[HL_MOTOR_COUNT];
  uint32_t pwm_writes;
} hl_host_vehicle;

/* Boots the vehicle at virtual time `start_ms`: key (16 bytes; all zero = insecure opt-out)
 * and boot id as the firmware's flash would give them. Radio centred, battery 0 V, level IMU
 * at rest (specific force (0, 0, g)) but not yet "fresh". */
void hl_host_init(hl_host_vehicle* v, const uint8_t key[HL_KEY_SIZE], uint32_t boot_id,
                  uint32_t start_ms);

/* Virtual clock. */
void hl_host_advance(hl_host_vehicle* v, uint32_t dt_ms);
uint32_t hl_host_now(const hl_host_vehicle* v);

/* Serial line. feed: bytes arriving from the ground (returns how many fitted in the receive
 * buffer; the rest are lost and counted). take: bytes the shim has sent, oldest first, up to
 * `cap` (returns how many). pending: how many are waiting to be taken. A simulator that paces
 * the line at 38,400 baud takes at most 3.84 bytes per ms; the shim never writes more than
 * the free space, so a slow reader shows up as frames the shim drops and counts. */
size_t hl_host_serial_feed(hl_host_vehicle* v, const uint8_t* data, size_t len);
size_t hl_host_serial_take(hl_host_vehicle* v, uint8_t* out, size_t cap);
size_t hl_host_serial_pending(const hl_host_vehicle* v);
void hl_host_set_tx_capacity(hl_host_vehicle* v, size_t capacity);

/* Sensors. set_imu marks a new sample: the next poll runs one control tick on it. */
void hl_host_set_imu(hl_host_vehicle* v, const hl_imu_sample* sample);
void hl_host_set_radio(hl_host_vehicle* v, const float normalised[HL_RADIO_CHANNELS]);
void hl_host_set_battery(hl_host_vehicle* v, float volts);

/* One pass of the firmware main loop at the current virtual time. */
void hl_host_poll(hl_host_vehicle* v);

/* One IMU tick: advance the clock by dt_ms, set the sample (if not null), poll. */
void hl_host_step(hl_host_vehicle* v, uint32_t dt_ms, const hl_imu_sample* sample);

/* The four pulses last written by the shim (us), motor order of airframe.h. */
void hl_host_pwm(const hl_host_vehicle* v, uint16_t out[HL_MOTOR_COUNT]);

/* The shim inside (state, counters, telemetry: see shim.h). */
const hl_shim* hl_host_shim(const hl_host_vehicle* v);
/* NOLINTEND(modernize-use-using) */

#ifdef __cplusplus
}
#endif

#endif /* HOVERLINK_SHIM_HOST_HAL_H */
