/*
 * One end of the hoverlink link (protocol/SPEC.md §4, §7): session, counters, MAC, framing,
 * and the byte-at-a-time receiver. The same code runs on the ground (daemon, through the C++
 * wrapper in protocol/cpp) and on the vehicle (firmware_shim).
 *
 * A session is (session_v, session_g): session_v is the vehicle's challenge that a SYNC
 * answered, session_g the ground's nonce in that SYNC. Every frame in a session carries the
 * low 16 bits of its sender's 32-bit counter; the MAC covers the session, the direction and
 * the full counter, so forged, altered, replayed and reflected frames are all refused.
 */
#ifndef HOVERLINK_LINK_H
#define HOVERLINK_LINK_H

#include <stddef.h>
#include <stdint.h>

#include "hoverlink/messages.h"
#include "hoverlink/wire.h"

#ifdef __cplusplus
extern "C" {
#endif
/* C declarations, also read by C++ translation units: keep C's typedef. */
/* NOLINTBEGIN(modernize-use-using) */

typedef enum { HL_ROLE_GROUND = 0, HL_ROLE_VEHICLE = 1 } hl_role;

/* Direction byte in the MAC input. */
#define HL_DIR_UPLINK 0x00u
#define HL_DIR_DOWNLINK 0x01u

/* The ground re-synchronises before its counter reaches this; a sender refuses to seal past
 * it, and a receiver refuses (auth_failures) any frame whose counter reconstructs to it or
 * beyond, so `last + delta` never wraps (SPEC §4.4). */
#define HL_COUNTER_RESYNC_AT 0x80000000u
/* hl_link_needs_resync turns true this many frames before HL_COUNTER_RESYNC_AT (on either
 * counter): 65,536 frames leave the ground 11 minutes at 100 Hz to get a HELLO and SYNC. */
#define HL_COUNTER_RESYNC_MARGIN 0x10000u
/* Counter jumps of this much or more (in the low 16 bits) are taken as the past. */
#define HL_COUNTER_WINDOW 0x8000u

/* Every rejected input is counted under exactly one of these. */
typedef struct {
  uint32_t frames_accepted;
  uint32_t framing_errors;  /* COBS block malformed, or shorter than a minimal frame */
  uint32_t oversize;        /* more than HL_MAX_WIRE_FRAME bytes without a delimiter */
  uint32_t crc_failures;    /* CRC mismatch: line noise */
  uint32_t malformed;       /* CRC good but version, type, direction or length wrong */
  uint32_t auth_failures;   /* MAC mismatch */
  uint32_t replays;         /* authentic but not newer than the last accepted frame */
  uint32_t no_session;      /* a session frame arrived before any session exists */
  uint32_t invalid_payload; /* authentic and fresh, but the payload is outside its domain */
  uint32_t gaps;            /* frames missing between accepted ones (sum of counter jumps - 1) */
} hl_link_counters;

/* Byte-at-a-time COBS frame collector with a fixed buffer. */
typedef struct {
  uint8_t buf[HL_MAX_WIRE_FRAME];
  size_t len;
  int discarding; /* overflowed: dropping bytes until the next delimiter */
} hl_frame_collector;

typedef struct {
  uint8_t key[HL_KEY_SIZE];
  hl_role role;
  int in_session;
  uint32_t session_v;
  uint32_t session_g;
  uint32_t tx_counter; /* counter of the next frame sent in the session */
  uint32_t rx_last;    /* counter of the last frame accepted in the session */
  int rx_any;          /* rx_last is valid */
  /* vehicle only */
  uint32_t boot_id;    /* unique per boot (HAL) */
  uint32_t sync_index; /* challenges issued this boot */
  uint32_t challenge;  /* what the next SYNC must echo */
  /* vehicle: HELLO frames use their own counter outside any session; the wire and the MAC
   * carry it mod 2^16 (SPEC §4.3) */
  uint32_t hello_counter;
  hl_frame_collector collector;
  uint8_t inner[HL_MAX_INNER_FRAME]; /* last decoded frame (hl_rx_frame.payload points here) */
  hl_link_counters counters;
} hl_link;

typedef enum {
  HL_RX_NONE = 0, /* no frame completed by this byte */
  HL_RX_OK = 1,   /* a frame was accepted: see hl_rx_frame */
  HL_RX_FRAMING = -1,
  HL_RX_OVERSIZE = -2,
  HL_RX_CRC = -3,
  HL_RX_MALFORMED = -4,
  HL_RX_AUTH = -5,
  HL_RX_REPLAY = -6,
  HL_RX_NO_SESSION = -7,
  HL_RX_INVALID_PAYLOAD = -8
} hl_rx_status;

typedef struct {
  uint8_t type;           /* hl_msg_type */
  uint16_t seq;           /* low 16 bits of the sender's counter, as on the wire */
  uint32_t counter;       /* reconstructed full counter */
  const uint8_t* payload; /* points into the link's buffer, valid until the next byte */
  size_t payload_len;
  int session_started; /* vehicle: this SYNC started a new session */
} hl_rx_frame;
/* hl_rx_frame is filled for HL_RX_OK, and also for HL_RX_INVALID_PAYLOAD (diagnostics only:
 * such a payload must not be acted on). For every other verdict it is left untouched. A null
 * `frame` pointer is allowed. */

/* Builds one complete wire frame (COBS, delimiter included) of `type` with the given MAC
 * context: the direction follows from the type, seq = counter mod 2^16, and the MAC covers
 * (session_v, session_g, direction, counter). The building block of hl_link_seal, hl_link_sync
 * and hl_link_hello, public for test vectors and tools. HELLO uses session (0, 0) and its
 * counter mod 2^16; SYNC uses session (challenge, nonce_g) and counter 0. Returns the wire
 * length, or 0 for an unknown type, a payload length wrong for the type, or `cap` too small. */
size_t hl_frame_encode(const uint8_t key[HL_KEY_SIZE], uint32_t session_v, uint32_t session_g,
                       uint32_t counter, uint8_t type, const uint8_t* payload, size_t payload_len,
                       uint8_t* out, size_t cap);

/* Initialises an endpoint. `boot_id` must be unique per vehicle boot (a persisted boot
 * counter, or a hardware random value); the ground passes 0. */
void hl_link_init(hl_link* link, hl_role role, const uint8_t key[HL_KEY_SIZE], uint32_t boot_id);

/* Vehicle: writes a HELLO wire frame (challenge, session_g, state). Returns its length, or 0
 * if `cap` is too small, `shim_state` is not an hl_shim_state, or this is not a vehicle. */
size_t hl_link_hello(hl_link* link, uint8_t shim_state, uint8_t* out, size_t cap);

/* Ground: starts a new session answering `challenge` from a HELLO, with a fresh random,
 * non-zero `nonce_g`, and writes the SYNC wire frame. Returns its length, or 0 on error
 * (challenge or nonce_g 0, `cap` too small, not a ground; the session is then unchanged).
 * To retry a SYNC the vehicle has not taken (its HELLO still shows the same challenge), resend
 * the same bytes rather than calling this again: see SPEC §4.3. */
size_t hl_link_sync(hl_link* link, uint32_t challenge, uint32_t nonce_g, uint8_t* out, size_t cap);

/* Seals a message of `type` in the current session into a wire frame (COBS + delimiter).
 * Returns the wire length, or 0 if there is no session, the type is not of this end's
 * direction, the length is wrong for the type, the counter is exhausted, or `cap` is too
 * small. */
size_t hl_link_seal(hl_link* link, uint8_t type, const uint8_t* payload, size_t payload_len,
                    uint8_t* out, size_t cap);

/* Feeds one received byte. Returns HL_RX_NONE until a frame completes; then the verdict on
 * it (counted in link->counters), with *frame filled when HL_RX_OK. */
hl_rx_status hl_link_receive_byte(hl_link* link, uint8_t byte, hl_rx_frame* frame);

/* Opens one already-collected COBS block (delimiter stripped). The same checks and counters
 * as hl_link_receive_byte. */
hl_rx_status hl_link_open(hl_link* link, const uint8_t* block, size_t len, hl_rx_frame* frame);

/* Ground: whether the session should be renewed: either counter (sent, or last received) is
 * within HL_COUNTER_RESYNC_MARGIN of HL_COUNTER_RESYNC_AT. 0 when there is no session. */
int hl_link_needs_resync(const hl_link* link);

/* NOLINTEND(modernize-use-using) */
#ifdef __cplusplus
}
#endif

#endif /* HOVERLINK_LINK_H */
