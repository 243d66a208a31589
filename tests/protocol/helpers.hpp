// Shared helpers of the protocol tests: a connected ground/vehicle pair, byte feeding, hex, and
// an independent reference COBS (straight from Cheshire & Baker's description).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "hoverlink/protocol.h"

namespace hltest {

using Bytes = std::vector<std::uint8_t>;

inline const std::array<std::uint8_t, 16> kKey = {0x00, 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07,
                                                  0x08, 0x09, 0x0a, 0x0b, 0x0c, 0x0d, 0x0e, 0x0f};
inline constexpr std::uint32_t kBootId = 0x0000002Au;
inline constexpr std::uint32_t kNonce = 0x5EED0001u;

// Feeds bytes; returns every verdict (HL_RX_NONE skipped). `last` gets the last frame seen.
inline std::vector<hl_rx_status> feed(hl_link& link, const Bytes& bytes,
                                      hl_rx_frame* last = nullptr) {
  std::vector<hl_rx_status> out;
  for (const std::uint8_t b : bytes) {
    hl_rx_frame f{};
    const hl_rx_status s = hl_link_receive_byte(&link, b, &f);
    if (s != HL_RX_NONE) {
      out.push_back(s);
      if (last != nullptr && (s == HL_RX_OK || s == HL_RX_INVALID_PAYLOAD)) {
        *last = f;
      }
    }
  }
  return out;
}

// A ground and a vehicle in one session after a clean HELLO/SYNC exchange.
struct Pair {
  hl_link ground{};
  hl_link vehicle{};
  Bytes sync_frame;
  explicit Pair(std::uint32_t boot_id = kBootId, std::uint32_t nonce = kNonce,
                const std::array<std::uint8_t, 16>& key = kKey) {
    hl_link_init(&ground, HL_ROLE_GROUND, key.data(), 0);
    hl_link_init(&vehicle, HL_ROLE_VEHICLE, key.data(), boot_id);
    sync_frame = handshake(nonce);
  }
  // Runs HELLO -> SYNC; returns the SYNC wire frame.
  Bytes handshake(std::uint32_t nonce) {
    Bytes buf(80);
    std::size_t n = hl_link_hello(&vehicle, HL_SHIM_DISARMED, buf.data(), buf.size());
    buf.resize(n);
    hl_rx_frame f{};
    const auto verdicts = feed(ground, buf, &f);
    if (verdicts.size() != 1 || verdicts[0] != HL_RX_OK) {
      return {};
    }
    hl_hello hello{};
    if (hl_hello_unpack(f.payload, &hello) != HL_OK) {
      return {};
    }
    Bytes sync(80);
    n = hl_link_sync(&ground, hello.challenge, nonce, sync.data(), sync.size());
    sync.resize(n);
    const auto v2 = feed(vehicle, sync);
    if (v2.size() != 1 || v2[0] != HL_RX_OK) {
      return {};
    }
    return sync;
  }
};

inline Bytes seal(hl_link& link, std::uint8_t type, const Bytes& payload) {
  Bytes out(HL_MAX_WIRE_FRAME + 1);
  const std::size_t n =
      hl_link_seal(&link, type, payload.data(), payload.size(), out.data(), out.size());
  out.resize(n);
  return out;
}

inline Bytes command_payload(float thrust, float tau_phi, float tau_theta, std::uint8_t flags) {
  const hl_command c{thrust, tau_phi, tau_theta, flags};
  Bytes p(HL_COMMAND_PAYLOAD);
  hl_command_pack(&c, p.data());
  return p;
}

inline Bytes telemetry_payload(float roll) {
  hl_telemetry t{};
  t.roll = roll;
  t.battery_v = 11.1f;
  t.state = HL_SHIM_ARMED;
  Bytes p(HL_TELEMETRY_PAYLOAD);
  hl_telemetry_pack(&t, p.data());
  return p;
}

inline std::string hex(const std::uint8_t* p, std::size_t n) {
  static const char* digits = "0123456789abcdef";
  std::string s;
  for (std::size_t i = 0; i < n; ++i) {
    s += digits[p[i] >> 4];
    s += digits[p[i] & 15];
  }
  return s;
}
inline std::string hex(const Bytes& b) {
  return hex(b.data(), b.size());
}

inline std::optional<Bytes> unhex(const std::string& s) {
  Bytes out;
  int hi = -1;
  for (const char c : s) {
    int v = 0;
    if (c >= '0' && c <= '9') {
      v = c - '0';
    } else if (c >= 'a' && c <= 'f') {
      v = c - 'a' + 10;
    } else if (c >= 'A' && c <= 'F') {
      v = c - 'A' + 10;
    } else if (c == ' ') {
      continue;
    } else {
      return std::nullopt;
    }
    if (hi < 0) {
      hi = v;
    } else {
      out.push_back(static_cast<std::uint8_t>(hi * 16 + v));
      hi = -1;
    }
  }
  if (hi >= 0) {
    return std::nullopt;
  }
  return out;
}

// ---- reference COBS: the textbook algorithm, written independently of protocol/src/cobs.c.
inline Bytes ref_cobs_encode(const Bytes& in) {
  Bytes out;
  std::size_t start = 0;  // start of the current zero-free run
  for (;;) {
    std::size_t end = start;
    while (end < in.size() && in[end] != 0 && end - start < 254) {
      ++end;
    }
    out.push_back(static_cast<std::uint8_t>(end - start + 1));
    out.insert(out.end(), in.begin() + static_cast<std::ptrdiff_t>(start),
               in.begin() + static_cast<std::ptrdiff_t>(end));
    if (end == in.size()) {
      break;
    }
    if (end - start == 254) {
      start = end;  // a full run: no zero consumed
      if (start == in.size()) {
        break;
      }
    } else {
      start = end + 1;  // skip the zero this run stands for
    }
  }
  return out;
}

inline std::optional<Bytes> ref_cobs_decode(const Bytes& in) {
  Bytes out;
  std::size_t i = 0;
  if (in.empty()) {
    return std::nullopt;
  }
  while (i < in.size()) {
    const std::size_t code = in[i];
    if (code == 0 || i + code > in.size()) {
      return std::nullopt;
    }
    for (std::size_t k = 1; k < code; ++k) {
      if (in[i + k] == 0) {
        return std::nullopt;
      }
      out.push_back(in[i + k]);
    }
    i += code;
    if (code < 255 && i < in.size()) {
      out.push_back(0);
    }
  }
  return out;
}

// Every block a receiver judged: the sum of the counters that each count one verdict.
inline std::uint64_t judged(const hl_link_counters& c) {
  return std::uint64_t{c.frames_accepted} + c.framing_errors + c.oversize + c.crc_failures +
         c.malformed + c.auth_failures + c.replays + c.no_session + c.invalid_payload;
}

// Splits a stream the way SPEC §2 does, to count the blocks a receiver must judge: runs between
// delimiters, empty runs ignored, a run longer than HL_MAX_WIRE_FRAME counted once.
struct BlockCounter {
  std::size_t run = 0;
  bool over = false;
  std::uint64_t blocks = 0;
  void add(const Bytes& bytes) {
    for (const std::uint8_t b : bytes) {
      if (b == 0) {
        if (run > 0 && !over) {
          ++blocks;
        }
        run = 0;
        over = false;
      } else if (!over && ++run > HL_MAX_WIRE_FRAME) {
        ++blocks;
        over = true;
      }
    }
  }
};

}  // namespace hltest
