#include "hoverlink/protocol.hpp"

#include <algorithm>

namespace hoverlink::protocol {

namespace {

int hex_value(char c) noexcept {
  if (c >= '0' && c <= '9') {
    return c - '0';
  }
  if (c >= 'a' && c <= 'f') {
    return c - 'a' + 10;
  }
  if (c >= 'A' && c <= 'F') {
    return c - 'A' + 10;
  }
  return -1;
}

bool is_space(char c) noexcept {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
}

SendStatus from_pack(int status) noexcept {
  switch (status) {
    case HL_OK:
      return SendStatus::ok;
    case HL_SATURATED:
      return SendStatus::saturated;
    case HL_ERR_NOT_FINITE:
      return SendStatus::not_finite;
    default:
      return SendStatus::invalid_argument;
  }
}

template <typename T, auto Unpack>
std::optional<Message> unpack_as(std::span<const std::uint8_t> payload) noexcept {
  T msg{};
  if (Unpack(payload.data(), &msg) != HL_OK) {
    return std::nullopt;
  }
  return Message{msg};
}

}  // namespace

std::optional<Key> parse_key(std::string_view text) noexcept {
  Key key{};
  std::size_t digits = 0;
  for (const char c : text) {
    if (is_space(c)) {
      continue;
    }
    const int v = hex_value(c);
    if (v < 0 || digits >= 2 * key_size) {
      return std::nullopt;
    }
    key[digits / 2] = static_cast<std::uint8_t>(key[digits / 2] | (digits % 2 == 0 ? v << 4 : v));
    ++digits;
  }
  if (digits != 2 * key_size) {
    return std::nullopt;
  }
  return key;
}

std::string_view to_string(RxStatus status) noexcept {
  switch (status) {
    case RxStatus::ok:
      return "ok";
    case RxStatus::framing:
      return "framing";
    case RxStatus::oversize:
      return "oversize";
    case RxStatus::crc:
      return "crc";
    case RxStatus::malformed:
      return "malformed";
    case RxStatus::auth:
      return "auth";
    case RxStatus::replay:
      return "replay";
    case RxStatus::no_session:
      return "no_session";
    case RxStatus::invalid_payload:
      return "invalid_payload";
  }
  return "?";
}

std::string_view to_string(SendStatus status) noexcept {
  switch (status) {
    case SendStatus::ok:
      return "ok";
    case SendStatus::saturated:
      return "saturated";
    case SendStatus::not_finite:
      return "not_finite";
    case SendStatus::invalid_argument:
      return "invalid_argument";
    case SendStatus::no_session:
      return "no_session";
    case SendStatus::wrong_role:
      return "wrong_role";
    case SendStatus::counter_exhausted:
      return "counter_exhausted";
    case SendStatus::buffer_too_small:
      return "buffer_too_small";
  }
  return "?";
}

std::string_view to_string(MessageType type) noexcept {
  switch (type) {
    case MessageType::command:
      return "COMMAND";
    case MessageType::heartbeat:
      return "HEARTBEAT";
    case MessageType::params:
      return "PARAMS";
    case MessageType::sync:
      return "SYNC";
    case MessageType::telemetry:
      return "TELEMETRY";
    case MessageType::params_ack:
      return "PARAMS_ACK";
    case MessageType::hello:
      return "HELLO";
  }
  return "?";
}

const char* vehicle_state_name(std::uint8_t state) noexcept {
  switch (state) {
    case HL_SHIM_DISARMED:
      return "DISARMED";
    case HL_SHIM_ARMED:
      return "ARMED";
    case HL_SHIM_FLYING:
      return "FLYING";
    case HL_SHIM_FAILSAFE:
      return "FAILSAFE";
    case HL_SHIM_LANDED:
      return "LANDED";
    default:
      return "UNKNOWN";
  }
}

const char* vehicle_reason_name(std::uint8_t reason) noexcept {
  switch (reason) {
    case HL_REASON_NONE:
      return "none";
    case HL_REASON_BOOT:
      return "boot";
    case HL_REASON_ARM_COMMAND:
      return "arm command";
    case HL_REASON_DISARM_COMMAND:
      return "disarm command";
    case HL_REASON_THRUST:
      return "thrust above idle";
    case HL_REASON_LINK_LOST:
      return "link lost";
    case HL_REASON_CUTOFF_TIMEOUT:
      return "failsafe cut-off timeout";
    case HL_REASON_TOUCHDOWN:
      return "touchdown";
    case HL_REASON_KILL:
      return "kill";
    case HL_REASON_BAD_INPUT:
      return "bad sensor or command input";
    case HL_REASON_TILT_LIMIT:
      return "tilt limit";
    case HL_REASON_NO_PARAMS:
      return "no parameter set applied";
    case HL_REASON_THRUST_NOT_ZERO:
      return "command thrust not zero";
    default:
      return "unknown";
  }
}

std::optional<Message> decode_payload(MessageType type,
                                      std::span<const std::uint8_t> payload) noexcept {
  const int size = hl_payload_size(static_cast<std::uint8_t>(type));
  if (size < 0 || payload.size() != static_cast<std::size_t>(size)) {
    return std::nullopt;
  }
  switch (type) {
    case MessageType::command:
      return unpack_as<Command, hl_command_unpack>(payload);
    case MessageType::heartbeat:
      return unpack_as<Heartbeat, hl_heartbeat_unpack>(payload);
    case MessageType::params:
      return unpack_as<ParamsPage, hl_params_page_unpack>(payload);
    case MessageType::sync:
      return unpack_as<Sync, hl_sync_unpack>(payload);
    case MessageType::telemetry:
      return unpack_as<Telemetry, hl_telemetry_unpack>(payload);
    case MessageType::params_ack:
      return unpack_as<ParamsAck, hl_params_ack_unpack>(payload);
    case MessageType::hello:
      return unpack_as<Hello, hl_hello_unpack>(payload);
  }
  return std::nullopt;
}

Endpoint::Endpoint(Role role, const Key& key, std::uint32_t boot_id) noexcept {
  hl_link_init(&link_, static_cast<hl_role>(role), key.data(), boot_id);
}

Sent Endpoint::seal(MessageType type, std::span<const std::uint8_t> payload, int pack_status,
                    std::span<std::uint8_t> out) noexcept {
  const SendStatus packed = from_pack(pack_status);
  if (packed != SendStatus::ok && packed != SendStatus::saturated) {
    return {packed, {}};
  }
  const auto t = static_cast<std::uint8_t>(type);
  const bool mine = role() == Role::ground ? HL_MSG_IS_UPLINK(t) : HL_MSG_IS_DOWNLINK(t);
  if (!mine) {
    return {SendStatus::wrong_role, {}};
  }
  if (!in_session()) {
    return {SendStatus::no_session, {}};
  }
  if (link_.tx_counter >= HL_COUNTER_RESYNC_AT) {
    return {SendStatus::counter_exhausted, {}};
  }
  if (out.size() < wire_size(type)) {
    return {SendStatus::buffer_too_small, {}};
  }
  const std::size_t n =
      hl_link_seal(&link_, t, payload.data(), payload.size(), out.data(), out.size());
  if (n == 0) {
    return {SendStatus::invalid_argument, {}};
  }
  return {packed, out.first(n)};
}

Sent Endpoint::send(const Command& msg, std::span<std::uint8_t> out) noexcept {
  std::array<std::uint8_t, HL_COMMAND_PAYLOAD> p{};
  return seal(MessageType::command, p, hl_command_pack(&msg, p.data()), out);
}
Sent Endpoint::send(const Heartbeat& msg, std::span<std::uint8_t> out) noexcept {
  std::array<std::uint8_t, HL_HEARTBEAT_PAYLOAD> p{};
  return seal(MessageType::heartbeat, p, hl_heartbeat_pack(&msg, p.data()), out);
}
Sent Endpoint::send(const ParamsPage& msg, std::span<std::uint8_t> out) noexcept {
  std::array<std::uint8_t, HL_PARAMS_PAYLOAD> p{};
  return seal(MessageType::params, p, hl_params_page_pack(&msg, p.data()), out);
}
Sent Endpoint::send(const Telemetry& msg, std::span<std::uint8_t> out) noexcept {
  std::array<std::uint8_t, HL_TELEMETRY_PAYLOAD> p{};
  return seal(MessageType::telemetry, p, hl_telemetry_pack(&msg, p.data()), out);
}
Sent Endpoint::send(const ParamsAck& msg, std::span<std::uint8_t> out) noexcept {
  std::array<std::uint8_t, HL_PARAMS_ACK_PAYLOAD> p{};
  return seal(MessageType::params_ack, p, hl_params_ack_pack(&msg, p.data()), out);
}

Sent Endpoint::send_hello(hl_shim_state state, std::span<std::uint8_t> out) noexcept {
  if (role() != Role::vehicle) {
    return {SendStatus::wrong_role, {}};
  }
  if (static_cast<unsigned>(state) > HL_SHIM_LANDED) {
    return {SendStatus::invalid_argument, {}};
  }
  if (out.size() < wire_size(MessageType::hello)) {
    return {SendStatus::buffer_too_small, {}};
  }
  const std::size_t n =
      hl_link_hello(&link_, static_cast<std::uint8_t>(state), out.data(), out.size());
  if (n == 0) {
    return {SendStatus::invalid_argument, {}};
  }
  return {SendStatus::ok, out.first(n)};
}

Sent Endpoint::send_sync(std::uint32_t challenge, std::uint32_t nonce_g,
                         std::span<std::uint8_t> out) noexcept {
  if (role() != Role::ground) {
    return {SendStatus::wrong_role, {}};
  }
  if (challenge == 0 || nonce_g == 0) {
    return {SendStatus::invalid_argument, {}};
  }
  if (out.size() < wire_size(MessageType::sync)) {
    return {SendStatus::buffer_too_small, {}};
  }
  const std::size_t n = hl_link_sync(&link_, challenge, nonce_g, out.data(), out.size());
  if (n == 0) {
    return {SendStatus::invalid_argument, {}};
  }
  std::copy_n(out.begin(), n, sync_frame_.begin());
  sync_len_ = n;
  return {SendStatus::ok, out.first(n)};
}

HelloAction Endpoint::on_hello(const Hello& hello) const noexcept {
  if (!in_session()) {
    return HelloAction::sync;
  }
  if (hello.session_g == link_.session_g) {
    return needs_resync() ? HelloAction::sync : HelloAction::none;
  }
  // The vehicle still offers the challenge our session answered: our SYNC was lost or is in
  // flight. Resending the same bytes cannot fork the session (a duplicate is a replay).
  if (hello.challenge == link_.session_v) {
    return HelloAction::resend_sync;
  }
  return HelloAction::sync;
}

Received Endpoint::judge(hl_rx_status status, const hl_rx_frame& frame) const noexcept {
  Received r;
  r.status = static_cast<RxStatus>(status);
  if (status == HL_RX_OK || status == HL_RX_INVALID_PAYLOAD) {
    r.type = static_cast<MessageType>(frame.type);
    r.seq = frame.seq;
    r.counter = frame.counter;
    r.session_started = frame.session_started != 0;
  }
  if (status == HL_RX_OK) {
    r.message = decode_payload(*r.type, {frame.payload, frame.payload_len});
  }
  return r;
}

std::optional<Received> Endpoint::receive(std::uint8_t byte) noexcept {
  hl_rx_frame frame{};
  const hl_rx_status status = hl_link_receive_byte(&link_, byte, &frame);
  if (status == HL_RX_NONE) {
    return std::nullopt;
  }
  return judge(status, frame);
}

std::optional<Received> Endpoint::open(std::span<const std::uint8_t> block) noexcept {
  hl_rx_frame frame{};
  if (block.empty()) {
    return std::nullopt;
  }
  return judge(hl_link_open(&link_, block.data(), block.size(), &frame), frame);
}

}  // namespace hoverlink::protocol
