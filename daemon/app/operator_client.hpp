// The operator's side of the control socket (`hoverlink`): where the socket is, and the
// readable form of the daemon's status.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace hoverlink::app {

inline constexpr const char* kSystemSocketPath = "/run/hoverlink/hoverlink.sock";
inline constexpr const char* kLoopbackSocketPath = "/tmp/hoverlink-loopback/hoverlink.sock";

// $HOVERLINK_SOCKET; else the system daemon's socket if it exists; else the loopback daemon's
// (config/loopback.json) if it exists; else the system path (the error then names it).
[[nodiscard]] std::string default_socket_path();

// A few lines for people: mode and phase, position and reference, mocap, link, vehicle. Reads
// whatever it is given without throwing: a missing or mistyped field shows as "?" (or 0).
[[nodiscard]] std::string format_status(const nlohmann::json& status);

// A reply other than status, for people: "<command>: <message>" when "ok" is true, else
// "<command> refused: <error>". Reads any JSON value without throwing (not an object, or "ok",
// "message" or "error" of another type: refused, with "no reason given").
struct ReplySummary {
  bool accepted = false;
  std::string text;
};
[[nodiscard]] ReplySummary summarize_reply(const std::string& command, const nlohmann::json& reply);

}  // namespace hoverlink::app
