/*
 * The onboard hardware abstraction: everything the shim needs from the vehicle, and nothing
 * more. The shim's main loop (hl_shim_poll, shim.h) is the only caller. On the vehicle these
 * are written in Dynamic C for the Rabbit RCM4300 (firmware_shim/README.md, "Porting the
 * HAL"); on the host the simulator and the tests use hoverlink/shim/host_hal.h.
 *
 * Every function returns at once (no busy waiting): the loop must keep its IMU rate.
 * Units are SI, angles and axes are those of hoverlink/conventions.h.
 */
#ifndef HOVERLINK_SHIM_HAL_H
#define HOVERLINK_SHIM_HAL_H

#include <stddef.h>
#include <stdint.h>

#include "hoverlink/shim/airframe.h"
#include "hoverlink/wire.h"

#ifdef __cplusplus
extern "C" {
#endif

/* C declarations, also read by C++ translation units: keep C's typedef. */
/* NOLINTBEGIN(modernize-use-using) */
/* One IMU sample (MicroStrain 3DM-GX3 on the lab vehicle), converted by the HAL into the
 * project's conventions (hoverlink/conventions.h). */
typedef struct {
  float phi, theta, psi; /* paper angles (rad): R_WB = Rz(psi) Rx(-phi) Ry(-theta) */
  float p, q, r;         /* body rates (rad/s), body FLU (x forward, y left, z up) */
  float fx, fy, fz;      /* specific force (m/s^2), body FLU: (0, 0, +g) at rest and level */
} hl_imu_sample;

/* The radio's four calibration inputs, normalised to [-1, 1] (centre 0). */
#define HL_RADIO_CHANNELS 4
enum { HL_RADIO_THRUST = 0, HL_RADIO_ROLL = 1, HL_RADIO_PITCH = 2, HL_RADIO_YAW = 3 };

/* Monotonic milliseconds since an arbitrary origin; wraps modulo 2^32 (the shim only uses
 * differences). */
uint32_t hl_hal_millis(void);

/* Serial line to the XBee (38,400 baud 8N1). Non-blocking.
 * hl_hal_serial_read: copies up to `cap` received bytes into `buf`, returns how many (0 if
 * none). hl_hal_serial_tx_space: how many bytes hl_hal_serial_write would take right now.
 * hl_hal_serial_write: queues `len` bytes for transmission (all of them when len <=
 * tx_space), returns how many it took. The shim writes each frame in one call, and only
 * when it fits, so the XBee sends it as one RF packet. */
size_t hl_hal_serial_read(uint8_t* buf, size_t cap);
size_t hl_hal_serial_tx_space(void);
size_t hl_hal_serial_write(const uint8_t* data, size_t len);

/* Returns 1 and fills *out when a new IMU sample has arrived since the last call, else 0
 * (and leaves *out alone). The shim runs one control tick per new sample. */
int hl_hal_imu_read(hl_imu_sample* out);

/* The radio's calibration inputs, latest values, normalised to [-1, 1]. */
void hl_hal_radio_read(float out[HL_RADIO_CHANNELS]);

/* Battery voltage (V), latest value. */
float hl_hal_battery_v(void);

/* Sets the four motor pulses (us), motor numbering of hoverlink/shim/airframe.h. Takes
 * effect at the next PWM period; never blocks. */
void hl_hal_pwm_write(const uint16_t pulse_us[HL_MOTOR_COUNT]);

/* The 128-bit link key stored with the firmware (SPEC §4.1). All zero = insecure opt-out. */
const uint8_t* hl_hal_link_key(void);

/* Unique per boot (SPEC §4.3): a boot counter kept in flash, or a hardware random value. */
uint32_t hl_hal_boot_id(void);
/* NOLINTEND(modernize-use-using) */

#ifdef __cplusplus
}
#endif

#endif /* HOVERLINK_SHIM_HAL_H */
