// libFuzzer target: arbitrary bytes into a ground and a vehicle endpoint, both in the session a
// clean handshake sets up (key 00..0f, boot_id 42, nonce_g 0x5EED0001: the session of
// tests/vectors, so the vectors' frames are valid seeds). Invariants, checked on every input:
//  - nothing crashes, reads or writes out of bounds (ASan, UBSan);
//  - every accepted frame re-encodes to exactly the bytes received: its payload decodes and
//    encodes back to itself, and sealing it with the same MAC context gives the same block;
//  - accepted session counters strictly increase, stay below HL_COUNTER_RESYNC_AT, and the
//    gaps never exceed what the counters allow;
//  - the per-block counters sum to the number of verdicts (completed blocks): every rejected
//    input is counted exactly once.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "helpers.hpp"
#include "hoverlink/protocol.h"

namespace {

const std::uint8_t kKey[HL_KEY_SIZE] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
constexpr std::uint32_t kBootId = 42;
constexpr std::uint32_t kNonce = 0x5EED0001u;

void require(bool ok) {
  if (!ok) {
    std::abort();
  }
}

struct Base {
  hl_link ground{};
  hl_link vehicle{};
  Base() {
    hl_link_init(&ground, HL_ROLE_GROUND, kKey, 0);
    hl_link_init(&vehicle, HL_ROLE_VEHICLE, kKey, kBootId);
    std::uint8_t buf[HL_MAX_WIRE_FRAME + 1];
    hl_rx_frame f{};
    std::size_t n = hl_link_hello(&vehicle, HL_SHIM_DISARMED, buf, sizeof buf);
    hl_rx_status s = HL_RX_NONE;
    for (std::size_t i = 0; i < n; ++i) {
      s = hl_link_receive_byte(&ground, buf[i], &f);
    }
    require(s == HL_RX_OK);
    hl_hello hello{};
    require(hl_hello_unpack(f.payload, &hello) == HL_OK);
    n = hl_link_sync(&ground, hello.challenge, kNonce, buf, sizeof buf);
    for (std::size_t i = 0; i < n; ++i) {
      s = hl_link_receive_byte(&vehicle, buf[i], &f);
    }
    require(s == HL_RX_OK && vehicle.in_session);
    ground.counters = hl_link_counters{};
    vehicle.counters = hl_link_counters{};
  }
};

// Decodes and re-encodes a payload; returns false if the bytes differ.
bool payload_round_trips(std::uint8_t type, const std::uint8_t* p, std::uint8_t* out) {
  switch (type) {
    case HL_MSG_COMMAND: {
      hl_command m;
      return hl_command_unpack(p, &m) == HL_OK && hl_command_pack(&m, out) == HL_OK;
    }
    case HL_MSG_HEARTBEAT: {
      hl_heartbeat m;
      return hl_heartbeat_unpack(p, &m) == HL_OK && hl_heartbeat_pack(&m, out) == HL_OK;
    }
    case HL_MSG_PARAMS: {
      hl_params_page m;
      return hl_params_page_unpack(p, &m) == HL_OK && hl_params_page_pack(&m, out) == HL_OK;
    }
    case HL_MSG_SYNC: {
      hl_sync m;
      return hl_sync_unpack(p, &m) == HL_OK && hl_sync_pack(&m, out) == HL_OK;
    }
    case HL_MSG_TELEMETRY: {
      hl_telemetry m;
      return hl_telemetry_unpack(p, &m) == HL_OK && hl_telemetry_pack(&m, out) == HL_OK;
    }
    case HL_MSG_PARAMS_ACK: {
      hl_params_ack m;
      return hl_params_ack_unpack(p, &m) == HL_OK && hl_params_ack_pack(&m, out) == HL_OK;
    }
    case HL_MSG_HELLO: {
      hl_hello m;
      return hl_hello_unpack(p, &m) == HL_OK && hl_hello_pack(&m, out) == HL_OK;
    }
    default:
      return false;
  }
}

using hltest::judged;

void run(hl_link link, const std::uint8_t* data, std::size_t size) {
  std::uint8_t block[HL_MAX_WIRE_FRAME + 1];  // the bytes of the current block, as received
  std::size_t block_len = 0;
  std::uint64_t verdicts = 0;
  bool any = link.rx_any != 0;
  std::uint32_t last = link.rx_last;
  std::uint32_t gaps_at_session_start = link.counters.gaps;
  for (std::size_t i = 0; i < size; ++i) {
    const std::uint8_t b = data[i];
    hl_rx_frame f{};
    const hl_rx_status s = hl_link_receive_byte(&link, b, &f);
    if (s != HL_RX_NONE) {
      ++verdicts;
    }
    if (s == HL_RX_OK) {
      require(b == 0 && block_len > 0 && block_len <= HL_MAX_WIRE_FRAME);
      const int size_of_type = hl_payload_size(f.type);
      require(size_of_type >= 0 && f.payload_len == static_cast<std::size_t>(size_of_type));
      std::uint8_t payload[64];
      require(payload_round_trips(f.type, f.payload, payload));
      require(std::memcmp(payload, f.payload, f.payload_len) == 0);
      std::uint32_t sv = link.session_v, sg = link.session_g, counter = f.counter;
      if (f.type == HL_MSG_HELLO) {
        sv = sg = 0;
        require(counter == f.seq);
      } else if (f.type == HL_MSG_SYNC) {
        sv = hl_get_u32(payload);
        sg = hl_get_u32(payload + 4);
        require(counter == 0 && f.session_started && link.session_v == sv && link.session_g == sg);
        require(link.rx_any && link.rx_last == 0);
        any = true;
        last = 0;
        gaps_at_session_start = link.counters.gaps;
      } else {
        require(counter < HL_COUNTER_RESYNC_AT && (counter & 0xFFFFu) == f.seq);
        require(!any || counter > last);
        require(link.rx_last == counter);
        any = true;
        last = counter;
      }
      std::uint8_t wire[HL_MAX_WIRE_FRAME + 2];
      const std::size_t n =
          hl_frame_encode(kKey, sv, sg, counter, f.type, payload, f.payload_len, wire, sizeof wire);
      require(n == block_len + 1 && std::memcmp(wire, block, block_len) == 0 &&
              wire[block_len] == 0);
    }
    if (b == 0) {
      block_len = 0;
    } else if (block_len < sizeof block) {
      block[block_len++] = b;
    }
    require(link.collector.len <= HL_MAX_WIRE_FRAME);
  }
  require(judged(link.counters) == verdicts);
  // gaps of this session: at most the counters skipped (counter 0 may be lost on the downlink)
  require(!link.rx_any || link.counters.gaps - gaps_at_session_start <= link.rx_last + 1u);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const Base base;
  run(base.ground, data, size);
  run(base.vehicle, data, size);
  return 0;
}
