/*
 * hoverlink link protocol messages (protocol/SPEC.md §5-§6): types, payload layouts, scaled
 * integer encodings. Payload pack/unpack only; framing, MAC and counters are in link.h.
 *
 * Encoding rules: every multi-byte field little-endian; physical values as scaled integers
 * (resolution and range below); values outside the range saturate to its end, never wrap;
 * NaN and infinities are refused at encode (HL_ERR_NOT_FINITE) and nothing is written.
 * Decoders refuse payloads outside their domain (reserved bits set, reserved integer codes,
 * non-finite floats): HL_ERR_PAYLOAD.
 */
#ifndef HOVERLINK_MESSAGES_H
#define HOVERLINK_MESSAGES_H

#include <stddef.h>
#include <stdint.h>

#include "hoverlink/params.h"

#ifdef __cplusplus
extern "C" {
#endif
/* C declarations, also read by C++ translation units: keep C's typedef. */
/* NOLINTBEGIN(modernize-use-using) */

#define HL_PROTOCOL_VERSION 1u

/* Status of pack/unpack. Success values are >= 0. */
typedef enum {
  HL_OK = 0,
  HL_SATURATED = 1,       /* packed, but at least one value was clipped to its range */
  HL_ERR_NOT_FINITE = -1, /* NaN or infinity given to an encoder: nothing written */
  HL_ERR_PAYLOAD = -2,    /* payload outside its domain (reserved bits/codes, bad float) */
  HL_ERR_ARGUMENT = -3    /* null pointer, bad page index, or similar caller error */
} hl_status;

/* Message types: bits 4..0 of the header byte. 0x01-0x0F uplink (ground -> vehicle),
 * 0x11-0x1F downlink (vehicle -> ground). */
typedef enum {
  HL_MSG_COMMAND = 0x01,
  HL_MSG_HEARTBEAT = 0x02,
  HL_MSG_PARAMS = 0x03,
  HL_MSG_SYNC = 0x04,
  HL_MSG_TELEMETRY = 0x11,
  HL_MSG_PARAMS_ACK = 0x12,
  HL_MSG_HELLO = 0x13
} hl_msg_type;

#define HL_MSG_IS_UPLINK(t) ((t) >= 0x01u && (t) <= 0x0Fu)
#define HL_MSG_IS_DOWNLINK(t) ((t) >= 0x11u && (t) <= 0x1Fu)

/* Payload sizes (bytes), fixed per type. */
#define HL_COMMAND_PAYLOAD 7u
#define HL_HEARTBEAT_PAYLOAD 1u
#define HL_PARAMS_PAYLOAD 34u
#define HL_SYNC_PAYLOAD 8u
#define HL_TELEMETRY_PAYLOAD 37u
#define HL_PARAMS_ACK_PAYLOAD 6u
#define HL_HELLO_PAYLOAD 9u

/* Frame layout sizes (SPEC §2): header (version|type, seq16), tag, CRC. */
#define HL_HEADER_SIZE 3u
#define HL_TAG_SIZE 4u
#define HL_CRC_SIZE 2u
#define HL_FRAME_OVERHEAD (HL_HEADER_SIZE + HL_TAG_SIZE + HL_CRC_SIZE)
/* Bytes on the wire for a payload size: inner frame + one COBS code byte (inner frames are
 * all shorter than 254 bytes) + the 0x00 delimiter. */
#define HL_WIRE_SIZE(payload) ((payload) + HL_FRAME_OVERHEAD + 2u)

/* Returns the payload size of a known type, or -1 for an unknown type. */
int hl_payload_size(uint8_t type);

/* ---- scaled integer encodings (SPEC §5) --------------------------------------------------- */
#define HL_THRUST_LSB_N 0.001f   /* uint16: 0 .. 65.535 N */
#define HL_TORQUE_LSB 0.002f     /* int16: +-65.534 rad/s^2 (paper's normalised torque) */
#define HL_ANGLE_LSB_RAD 0.0001f /* int16: +-3.2767 rad */
#define HL_RATE_LSB_RAD_S 0.001f /* int16: +-32.767 rad/s */
#define HL_PWM_LSB_US 1.0f       /* uint16: 0 .. 65535 us */
#define HL_BATTERY_LSB_V 0.001f  /* uint16: 0 .. 65.535 V */
/* int16 fields never carry -32768: encoders saturate to +-32767 and decoders refuse it. */
#define HL_INT16_RESERVED (-32768)

/* ---- COMMAND (uplink, every control period) ---------------------------------------------- */
#define HL_CMD_FLAG_ARM 0x01u  /* the operator wants the motors armed */
#define HL_CMD_FLAG_LAND 0x02u /* a landing is in progress: enable touchdown cut-off */
#define HL_CMD_FLAG_KILL 0x04u /* motors off now; latched until disarm and a new arm */
#define HL_CMD_FLAGS_DEFINED (HL_CMD_FLAG_ARM | HL_CMD_FLAG_LAND | HL_CMD_FLAG_KILL)

typedef struct {
  float thrust_n;  /* collective thrust u, N (PC part: u_PC) */
  float tau_phi;   /* paper's normalised roll torque tau_phi = phi'', rad/s^2 */
  float tau_theta; /* paper's normalised pitch torque tau_theta = theta'', rad/s^2 */
  uint8_t flags;   /* HL_CMD_FLAG_* */
} hl_command;

hl_status hl_command_pack(const hl_command* msg, uint8_t out[HL_COMMAND_PAYLOAD]);
hl_status hl_command_unpack(const uint8_t in[HL_COMMAND_PAYLOAD], hl_command* msg);

/* ---- HEARTBEAT (uplink, when no command is due) ------------------------------------------- */
typedef struct {
  uint8_t flags; /* HL_CMD_FLAG_KILL honoured; ARM and LAND carry no meaning here */
} hl_heartbeat;

hl_status hl_heartbeat_pack(const hl_heartbeat* msg, uint8_t out[HL_HEARTBEAT_PAYLOAD]);
hl_status hl_heartbeat_unpack(const uint8_t in[HL_HEARTBEAT_PAYLOAD], hl_heartbeat* msg);

/* ---- SYNC (uplink, starts a session; SPEC §4.3) ------------------------------------------- */
typedef struct {
  uint32_t challenge; /* echo of the vehicle's current HELLO challenge */
  uint32_t nonce_g;   /* ground's random session nonce, never 0 */
} hl_sync;

hl_status hl_sync_pack(const hl_sync* msg, uint8_t out[HL_SYNC_PAYLOAD]);
hl_status hl_sync_unpack(const uint8_t in[HL_SYNC_PAYLOAD], hl_sync* msg);

/* ---- PARAMS (uplink, one page of the onboard parameter set; SPEC §6) ----------------------- */
typedef struct {
  uint8_t generation; /* parameter-set generation, 1..255 (0 = none) */
  uint8_t page;       /* 0 .. page_count-1 */
  uint8_t page_count; /* HL_PARAM_PAGES */
  float values[HL_PARAMS_PER_PAGE];
} hl_params_page;

hl_status hl_params_page_pack(const hl_params_page* msg, uint8_t out[HL_PARAMS_PAYLOAD]);
hl_status hl_params_page_unpack(const uint8_t in[HL_PARAMS_PAYLOAD], hl_params_page* msg);

/* ---- PARAMS_ACK (downlink) ---------------------------------------------------------------- */
typedef enum {
  HL_ACK_STAGED = 0,       /* page valid and stored; the set is not complete yet */
  HL_ACK_APPLIED = 1,      /* this page completed the set; the whole set is now in force */
  HL_ACK_OUT_OF_RANGE = 2, /* a value outside its range (bad_slot says which) */
  HL_ACK_BAD_PAGE = 3,     /* page index or page count wrong for this protocol version */
  HL_ACK_INCONSISTENT = 4  /* the complete set fails a cross-check (bad_slot points at it) */
} hl_ack_status;

#define HL_ACK_NO_SLOT 0xFFu

typedef struct {
  uint8_t generation;     /* generation of the page acknowledged */
  uint8_t page;           /* page acknowledged */
  uint8_t status;         /* hl_ack_status */
  uint8_t bad_slot;       /* global parameter index, or HL_ACK_NO_SLOT */
  uint16_t received_mask; /* bit i: page i of this generation is staged */
} hl_params_ack;

hl_status hl_params_ack_pack(const hl_params_ack* msg, uint8_t out[HL_PARAMS_ACK_PAYLOAD]);
hl_status hl_params_ack_unpack(const uint8_t in[HL_PARAMS_ACK_PAYLOAD], hl_params_ack* msg);

/* ---- TELEMETRY (downlink, at the configured rate) ----------------------------------------- */
typedef enum {
  HL_SHIM_DISARMED = 0,
  HL_SHIM_ARMED = 1, /* motors at idle, waiting for thrust */
  HL_SHIM_FLYING = 2,
  HL_SHIM_FAILSAFE = 3, /* link lost: level and descend */
  HL_SHIM_LANDED = 4    /* touched down or cut off; motors off until disarm + re-arm */
} hl_shim_state;

/* Why the shim last changed state (4 bits). */
typedef enum {
  HL_REASON_NONE = 0,
  HL_REASON_BOOT = 1,
  HL_REASON_ARM_COMMAND = 2,
  HL_REASON_DISARM_COMMAND = 3,
  HL_REASON_THRUST = 4, /* thrust above idle: ARMED -> FLYING */
  HL_REASON_LINK_LOST = 5,
  HL_REASON_CUTOFF_TIMEOUT = 6,
  HL_REASON_TOUCHDOWN = 7,
  HL_REASON_KILL = 8,
  HL_REASON_BAD_INPUT = 9, /* NaN/inf/out-of-range sensor or command value */
  HL_REASON_TILT_LIMIT = 10,
  HL_REASON_NO_PARAMS = 11,      /* arming refused: no parameter set applied */
  HL_REASON_THRUST_NOT_ZERO = 12 /* arming refused: command thrust was not zero */
} hl_shim_reason;

typedef struct {
  float roll, pitch, yaw;       /* IMU attitude, paper angles phi, theta, psi (rad) */
  float rate_p, rate_q, rate_r; /* IMU body rates p, q, r (rad/s), FLU body axes */
  uint16_t pwm_us[4];           /* the four PWM outputs (us) */
  float battery_v;              /* V */
  uint8_t state;                /* hl_shim_state (4 bits) */
  uint8_t reason;               /* hl_shim_reason (4 bits) */
  uint16_t last_command_seq;    /* seq of the last accepted COMMAND (round-trip time) */
  /* link counters of the vehicle's receiver, modulo 2^16 (modulo 2^8 for malformed): the
   * ground unwraps them by difference */
  uint16_t frames_accepted, crc_failures, auth_failures, replays, gaps;
  uint8_t malformed;         /* framing errors + oversize + malformed + invalid payload */
  uint8_t params_generation; /* generation of the parameter set in force, 0 = none */
} hl_telemetry;

hl_status hl_telemetry_pack(const hl_telemetry* msg, uint8_t out[HL_TELEMETRY_PAYLOAD]);
hl_status hl_telemetry_unpack(const uint8_t in[HL_TELEMETRY_PAYLOAD], hl_telemetry* msg);

/* ---- HELLO (downlink, session announcement and challenge; SPEC §4.3) ---------------------- */
typedef struct {
  uint32_t challenge; /* what the next SYNC must echo; changes after every accepted SYNC */
  uint32_t session_g; /* nonce_g of the session in force, 0 if none */
  uint8_t state;      /* hl_shim_state */
} hl_hello;

hl_status hl_hello_pack(const hl_hello* msg, uint8_t out[HL_HELLO_PAYLOAD]);
hl_status hl_hello_unpack(const uint8_t in[HL_HELLO_PAYLOAD], hl_hello* msg);

/* NOLINTEND(modernize-use-using) */
#ifdef __cplusplus
}
#endif

#endif /* HOVERLINK_MESSAGES_H */
