// The daemon's view of the hoverlink link protocol: a thin C++20 wrapper over the C99 library
// (protocol/include/hoverlink/*.h), so that both ends run the same code. See protocol/SPEC.md.
//
// Pure: no sockets, threads or clocks. Bytes in (std::span), verdicts and typed messages out;
// errors are enum values, never exceptions.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <variant>

#include "hoverlink/protocol.h"

namespace hoverlink::protocol {

inline constexpr std::size_t key_size = HL_KEY_SIZE;
using Key = std::array<std::uint8_t, key_size>;

// Parses a key file's text (SPEC §4.1): exactly 32 hexadecimal digits; whitespace anywhere is
// ignored, anything else is refused. File ownership and mode are the caller's to check.
std::optional<Key> parse_key(std::string_view text) noexcept;
// The all-zero key of the explicit `insecure-no-key` opt-out (SPEC §4.1).
constexpr Key insecure_key() noexcept {
  return Key{};
}

// Largest wire frame including its delimiter: a buffer of this size fits any frame.
inline constexpr std::size_t max_frame_size = HL_MAX_WIRE_FRAME + 1;
using FrameBuffer = std::array<std::uint8_t, max_frame_size>;

enum class Role : std::uint8_t { ground = HL_ROLE_GROUND, vehicle = HL_ROLE_VEHICLE };

enum class MessageType : std::uint8_t {
  command = HL_MSG_COMMAND,
  heartbeat = HL_MSG_HEARTBEAT,
  params = HL_MSG_PARAMS,
  sync = HL_MSG_SYNC,
  telemetry = HL_MSG_TELEMETRY,
  params_ack = HL_MSG_PARAMS_ACK,
  hello = HL_MSG_HELLO,
};

// Wire size of each message type, delimiter included (SPEC §5).
constexpr std::size_t wire_size(MessageType type) noexcept {
  switch (type) {
    case MessageType::command:
      return HL_WIRE_SIZE(HL_COMMAND_PAYLOAD);
    case MessageType::heartbeat:
      return HL_WIRE_SIZE(HL_HEARTBEAT_PAYLOAD);
    case MessageType::params:
      return HL_WIRE_SIZE(HL_PARAMS_PAYLOAD);
    case MessageType::sync:
      return HL_WIRE_SIZE(HL_SYNC_PAYLOAD);
    case MessageType::telemetry:
      return HL_WIRE_SIZE(HL_TELEMETRY_PAYLOAD);
    case MessageType::params_ack:
      return HL_WIRE_SIZE(HL_PARAMS_ACK_PAYLOAD);
    case MessageType::hello:
      return HL_WIRE_SIZE(HL_HELLO_PAYLOAD);
  }
  return 0;
}

// The verdict on one received block (SPEC §7); each is counted under one Counters field.
enum class RxStatus : std::int8_t {
  ok = HL_RX_OK,
  framing = HL_RX_FRAMING,
  oversize = HL_RX_OVERSIZE,
  crc = HL_RX_CRC,
  malformed = HL_RX_MALFORMED,
  auth = HL_RX_AUTH,
  replay = HL_RX_REPLAY,
  no_session = HL_RX_NO_SESSION,
  invalid_payload = HL_RX_INVALID_PAYLOAD,
};

enum class SendStatus : std::uint8_t {
  ok,
  saturated,          // sent, but a value was clipped to its wire range
  not_finite,         // NaN or infinity: nothing sent
  invalid_argument,   // a field outside what the message can carry (flags, state, ...)
  no_session,         // no session yet (ground: answer a HELLO first)
  wrong_role,         // this message is not sent by this end
  counter_exhausted,  // HL_COUNTER_RESYNC_AT reached: renew the session
  buffer_too_small,
};

std::string_view to_string(RxStatus status) noexcept;
std::string_view to_string(SendStatus status) noexcept;
std::string_view to_string(MessageType type) noexcept;

// Names of the vehicle's shim states (HL_SHIM_*) and transition reasons (HL_REASON_*) as
// TELEMETRY carries them, for logs, status and events: "UNKNOWN" / "unknown" for other codes.
const char* vehicle_state_name(std::uint8_t state) noexcept;
const char* vehicle_reason_name(std::uint8_t reason) noexcept;

// Messages are the C structs (one definition of each layout).
using Command = hl_command;
using Heartbeat = hl_heartbeat;
using ParamsPage = hl_params_page;
using Sync = hl_sync;
using Telemetry = hl_telemetry;
using ParamsAck = hl_params_ack;
using Hello = hl_hello;
using Message = std::variant<Command, Heartbeat, ParamsPage, Sync, Telemetry, ParamsAck, Hello>;
using Counters = hl_link_counters;

// Sum of every per-block counter (everything but gaps): the number of blocks judged.
constexpr std::uint64_t blocks_judged(const Counters& c) noexcept {
  return std::uint64_t{c.frames_accepted} + c.framing_errors + c.oversize + c.crc_failures +
         c.malformed + c.auth_failures + c.replays + c.no_session + c.invalid_payload;
}

struct Received {
  RxStatus status{};
  // For ok and invalid_payload (diagnostics only for the latter): what the frame claimed.
  std::optional<MessageType> type;
  std::uint16_t seq = 0;
  std::uint32_t counter = 0;
  bool session_started = false;    // vehicle: this SYNC started a new session
  std::optional<Message> message;  // set exactly when status == ok
};

struct Sent {
  SendStatus status{};
  std::span<const std::uint8_t> frame;  // the wire bytes in the caller's buffer (empty on error)
  [[nodiscard]] bool ok() const noexcept {
    return status == SendStatus::ok || status == SendStatus::saturated;
  }
};

// What the ground should do about a HELLO (SPEC §4.3).
enum class HelloAction : std::uint8_t {
  none,         // the vehicle is in our session
  sync,         // start a new session: send_sync(hello.challenge, fresh nonce)
  resend_sync,  // the vehicle has not taken our SYNC yet: write last_sync_frame() again
};

class Endpoint {
 public:
  // `boot_id` matters on the vehicle only: unique per boot (SPEC §4.3).
  Endpoint(Role role, const Key& key, std::uint32_t boot_id = 0) noexcept;

  [[nodiscard]] Role role() const noexcept { return static_cast<Role>(link_.role); }
  [[nodiscard]] bool in_session() const noexcept { return link_.in_session != 0; }
  [[nodiscard]] std::uint32_t session_v() const noexcept { return link_.session_v; }
  [[nodiscard]] std::uint32_t session_g() const noexcept { return link_.session_g; }
  [[nodiscard]] std::uint32_t tx_counter() const noexcept { return link_.tx_counter; }
  [[nodiscard]] std::uint32_t rx_last() const noexcept { return link_.rx_last; }
  [[nodiscard]] std::uint32_t challenge() const noexcept { return link_.challenge; }  // vehicle
  [[nodiscard]] const Counters& counters() const noexcept { return link_.counters; }
  [[nodiscard]] bool needs_resync() const noexcept { return hl_link_needs_resync(&link_) != 0; }

  // ---- sending: each writes one complete wire frame (delimiter included) into `out`.
  Sent send(const Command& msg, std::span<std::uint8_t> out) noexcept;         // ground
  Sent send(const Heartbeat& msg, std::span<std::uint8_t> out) noexcept;       // ground
  Sent send(const ParamsPage& msg, std::span<std::uint8_t> out) noexcept;      // ground
  Sent send(const Telemetry& msg, std::span<std::uint8_t> out) noexcept;       // vehicle
  Sent send(const ParamsAck& msg, std::span<std::uint8_t> out) noexcept;       // vehicle
  Sent send_hello(hl_shim_state state, std::span<std::uint8_t> out) noexcept;  // vehicle
  // Ground: starts a new session answering `challenge` with the caller's random `nonce_g`
  // (non-zero). The frame is also kept for resending (last_sync_frame).
  Sent send_sync(std::uint32_t challenge, std::uint32_t nonce_g,
                 std::span<std::uint8_t> out) noexcept;
  [[nodiscard]] std::span<const std::uint8_t> last_sync_frame() const noexcept {
    return {sync_frame_.data(), sync_len_};
  }
  // Ground: the handshake decision for an accepted HELLO.
  [[nodiscard]] HelloAction on_hello(const Hello& hello) const noexcept;

  // ---- receiving
  // One byte: a verdict when it completes a block, else nothing.
  std::optional<Received> receive(std::uint8_t byte) noexcept;
  // Many bytes: calls on_frame(const Received&) for each completed block, in order.
  template <typename F>
  void feed(std::span<const std::uint8_t> bytes, F&& on_frame) {
    for (const std::uint8_t b : bytes) {
      if (auto r = receive(b)) {
        on_frame(*r);
      }
    }
  }
  // One block already split at the delimiters (delimiter stripped). An empty block is
  // ignored (nullopt), as consecutive delimiters are on the wire.
  std::optional<Received> open(std::span<const std::uint8_t> block) noexcept;

  // The C endpoint, for what the wrapper does not cover (tests, diagnostics).
  [[nodiscard]] hl_link& raw() noexcept { return link_; }
  [[nodiscard]] const hl_link& raw() const noexcept { return link_; }

 private:
  Sent seal(MessageType type, std::span<const std::uint8_t> payload, int pack_status,
            std::span<std::uint8_t> out) noexcept;
  Received judge(hl_rx_status status, const hl_rx_frame& frame) const noexcept;

  hl_link link_{};
  FrameBuffer sync_frame_{};
  std::size_t sync_len_ = 0;
};

// Decodes a payload of `type` (as delivered in hl_rx_frame); nullopt outside its domain.
std::optional<Message> decode_payload(MessageType type,
                                      std::span<const std::uint8_t> payload) noexcept;

}  // namespace hoverlink::protocol
