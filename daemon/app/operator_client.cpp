#include "app/operator_client.hpp"

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <limits>

#include <fmt/format.h>

#include "common/system.hpp"

namespace hoverlink::app {
namespace {

double number_at(const nlohmann::json& j, const nlohmann::json::json_pointer& p,
                 double fallback = 0.0) {
  return j.contains(p) && j.at(p).is_number() ? j.at(p).get<double>() : fallback;
}

std::string string_at(const nlohmann::json& j, const nlohmann::json::json_pointer& p,
                      const std::string& fallback = "?") {
  return j.contains(p) && j.at(p).is_string() ? j.at(p).get<std::string>() : fallback;
}

bool bool_at(const nlohmann::json& j, const nlohmann::json::json_pointer& p) {
  return j.contains(p) && j.at(p).is_boolean() && j.at(p).get<bool>();
}

// A count or bit field for display: the number rounded toward zero and clamped into the type's
// range (a float-to-integer conversion out of range is undefined behaviour).
template <typename T>
T integer_at(const nlohmann::json& j, const nlohmann::json::json_pointer& p) {
  const double v = number_at(j, p);
  if (!(v > static_cast<double>(std::numeric_limits<T>::min()))) {  // also NaN
    return std::numeric_limits<T>::min();
  }
  if (!(v < static_cast<double>(std::numeric_limits<T>::max()))) {
    return std::numeric_limits<T>::max();
  }
  return static_cast<T>(v);
}

std::string vec(const nlohmann::json& j, const nlohmann::json::json_pointer& p, double scale = 1.0,
                int precision = 3) {
  if (!j.contains(p) || !j.at(p).is_array() || j.at(p).size() != 3) {
    return "?";
  }
  const auto& v = j.at(p);
  if (!v[0].is_number() || !v[1].is_number() || !v[2].is_number()) {
    return "?";
  }
  return fmt::format("({:.{}f}, {:.{}f}, {:.{}f})", v[0].get<double>() * scale, precision,
                     v[1].get<double>() * scale, precision, v[2].get<double>() * scale, precision);
}

}  // namespace

std::string default_socket_path() {
  if (auto env = environment_variable("HOVERLINK_SOCKET")) {
    return *env;
  }
  std::error_code ec;
  if (std::filesystem::exists(kSystemSocketPath, ec)) {
    return kSystemSocketPath;
  }
  if (std::filesystem::exists(kLoopbackSocketPath, ec)) {
    return kLoopbackSocketPath;
  }
  return kSystemSocketPath;
}

std::string format_status(const nlohmann::json& s) {
  using P = nlohmann::json::json_pointer;
  std::string out;
  out += fmt::format("mode        {} (phase {}, controller {}){}\n", string_at(s, P("/mode")),
                     string_at(s, P("/phase")), string_at(s, P("/controller")),
                     bool_at(s, P("/daemon/shutting_down")) ? "  SHUTTING DOWN" : "");
  out += fmt::format("position    {} m   reference {} m\n", vec(s, P("/state/position_m")),
                     vec(s, P("/reference/position_m")));
  out += fmt::format("velocity    {} m/s   angles {} deg\n", vec(s, P("/state/velocity_mps")),
                     vec(s, P("/state/angles_rad"), 180.0 / 3.14159265358979323846, 1));
  out += fmt::format("command     thrust {:.2f} N, tau ({:.2f}, {:.2f}) rad/s^2, flags 0x{:02x}\n",
                     number_at(s, P("/command/thrust_n")), number_at(s, P("/command/tau_phi_rps2")),
                     number_at(s, P("/command/tau_theta_rps2")),
                     integer_at<std::uint8_t>(s, P("/command/flags")));
  out += fmt::format("mocap       {} ({}), {:.0f} Hz, sample age {:.1f} ms, rejected {}\n",
                     bool_at(s, P("/mocap/valid")) ? "valid" : "NOT VALID",
                     string_at(s, P("/mocap/client/state")), number_at(s, P("/mocap/rate_hz")),
                     number_at(s, P("/mocap/sample_age_s"), -1) * 1e3,
                     integer_at<long long>(s, P("/mocap/rejected")));
  const bool alive = bool_at(s, P("/link/alive"));
  out += fmt::format(
      "link        {}, auth {}, rtt {:.1f} ms (mean {:.1f}), loss up {:.1f}% down {:.1f}%, use up "
      "{:.0f}% down {:.0f}%, params {}\n",
      alive                               ? "up"
      : bool_at(s, P("/link/in_session")) ? "DOWN"
      : bool_at(s, P("/link/port_open"))  ? "no session"
                                          : "port closed",
      string_at(s, P("/link/auth")), number_at(s, P("/link/rtt_ms"), -1),
      number_at(s, P("/link/rtt_mean_ms")), number_at(s, P("/link/uplink_loss")) * 100,
      number_at(s, P("/link/downlink_loss")) * 100, number_at(s, P("/link/uplink_use")) * 100,
      number_at(s, P("/link/downlink_use")) * 100,
      bool_at(s, P("/link/params_applied")) ? "applied" : "NOT APPLIED");
  if (s.contains(P("/vehicle/state"))) {
    out += fmt::format("vehicle     {} (reason {}), battery {:.2f} V\n",
                       string_at(s, P("/vehicle/state")), string_at(s, P("/vehicle/reason"), "-"),
                       number_at(s, P("/vehicle/battery_v")));
  } else {
    out += "vehicle     not heard from\n";
  }
  out += fmt::format(
      "daemon      up {:.0f} s, state age at step p50 {:.1f} ms p95 {:.1f} ms, "
      "log {} ({} rows)\n",
      number_at(s, P("/daemon/uptime_s")), number_at(s, P("/daemon/state_age_ms/p50_ms")),
      number_at(s, P("/daemon/state_age_ms/p95_ms")), string_at(s, P("/daemon/log"), "-"),
      integer_at<long long>(s, P("/daemon/log_rows")));
  return out;
}

ReplySummary summarize_reply(const std::string& command, const nlohmann::json& reply) {
  using P = nlohmann::json::json_pointer;
  ReplySummary summary;
  summary.accepted = bool_at(reply, P("/ok"));
  summary.text = summary.accepted
                     ? command + ": " + string_at(reply, P("/message"), "ok")
                     : command + " refused: " + string_at(reply, P("/error"), "no reason given");
  return summary;
}

}  // namespace hoverlink::app
