#include "app/config.hpp"

#include <fmt/format.h>
#include <filesystem>
#include <vector>

#include "common/vehicle_params.hpp"
#include "control/config.hpp"
#include "estimation/config.hpp"
#include "ground/onboard_params.hpp"
#include "hoverlink/protocol.hpp"
#include "link/line_budget.hpp"

namespace hoverlink::app {
namespace {

namespace fs = std::filesystem;

constexpr int kMaxIncludeDepth = 16;
// Files read for one config, counting each time a file is included: without a bound, a few
// files that each include the next many times (a diamond, no cycle) are read exponentially often.
constexpr int kMaxIncludedFiles = 64;

// The largest share of the uplink's capacity that the COMMAND stream may take. Above it, the
// COMMANDs queue behind each other (latency grows without bound once the share passes 1) and the
// parameter upload, which only goes while the line's backlog is short (link/ground_link.hpp),
// is starved: the vehicle never gets its PARAMS and refuses to arm, and nothing would say why.
// The 10 % left is for PARAMS pages, HEARTBEATs and the jitter of the write times.
constexpr double kMaxCommandLineShare = 0.9;

// Refuses a control period whose COMMANDs would fill the serial line (see above).
void check_command_stream_fits_line(const DaemonConfig& config) {
  const link::LineBudget line(static_cast<double>(config.link.serial.baud));
  const double command_s = line.wire_seconds(protocol::wire_size(protocol::MessageType::command));
  const double period_s = config.flight.control.period_s;
  const double share = command_s / period_s;
  if (share > kMaxCommandLineShare) {
    throw ConfigError(
        "/control/period_s",
        fmt::format("a COMMAND every {:.4g} s fills {:.0f} % of the {:.0f}-baud serial line (each "
                    "takes {:.2f} ms on the wire); the parameter upload would never get through "
                    "and the vehicle would not arm. Use a period of at least {:.4g} s or a faster "
                    "line (link/serial/baud)",
                    period_s, 100.0 * share, static_cast<double>(config.link.serial.baud),
                    1e3 * command_s, command_s / kMaxCommandLineShare));
  }
}

std::string display(const fs::path& p) {
  return p.lexically_normal().string();
}

nlohmann::json load_with_includes(const fs::path& path, std::vector<fs::path>& chain, int& loaded) {
  nlohmann::json document = ConfigReader::load_file(path.string());
  if (!document.is_object()) {
    throw ConfigError("", "the top level of '" + display(path) + "' must be a JSON object");
  }
  const auto it = document.find("include");
  if (it == document.end()) {
    return document;
  }
  const nlohmann::json includes = *it;
  document.erase("include");
  if (!includes.is_array()) {
    throw ConfigError(
        "/include",
        "in '" + display(path) + "': expected an array of file names, found " + includes.dump());
  }
  nlohmann::json merged = nlohmann::json::object();
  for (std::size_t i = 0; i < includes.size(); ++i) {
    const std::string where = "/include/" + std::to_string(i);
    if (!includes[i].is_string() || includes[i].get<std::string>().empty()) {
      throw ConfigError(
          where, "in '" + display(path) + "': expected a file name, found " + includes[i].dump());
    }
    fs::path target = includes[i].get<std::string>();
    if (target.is_relative()) {
      target = path.parent_path() / target;
    }
    std::error_code ec;
    const fs::path canonical = fs::weakly_canonical(target, ec);
    for (const auto& open : chain) {
      if (open == canonical) {
        throw ConfigError(where, "in '" + display(path) + "': '" + display(target) +
                                     "' includes itself (directly or through another file)");
      }
    }
    if (chain.size() >= kMaxIncludeDepth) {
      throw ConfigError(where, "in '" + display(path) + "': includes nested deeper than " +
                                   std::to_string(kMaxIncludeDepth));
    }
    if (++loaded > kMaxIncludedFiles) {
      throw ConfigError(where, "in '" + display(path) + "': more than " +
                                   std::to_string(kMaxIncludedFiles) +
                                   " files included in all (is a file included many times?)");
    }
    if (!fs::exists(target, ec)) {
      throw ConfigError(where, "in '" + display(path) + "': included file '" + display(target) +
                                   "' does not exist (include paths are relative to the file "
                                   "that includes them)");
    }
    chain.push_back(canonical);
    merge_into(merged, load_with_includes(target, chain, loaded));
    chain.pop_back();
  }
  merge_into(merged, document);
  return merged;
}

spdlog::level::level_enum parse_level(ConfigReader& r) {
  const std::string level =
      r.choice_or("level", "info", {"trace", "debug", "info", "warn", "error", "critical", "off"});
  return spdlog::level::from_str(level);
}

}  // namespace

void merge_into(nlohmann::json& base, const nlohmann::json& overlay) {
  if (!base.is_object() || !overlay.is_object()) {
    base = overlay;
    return;
  }
  for (const auto& [key, value] : overlay.items()) {
    auto it = base.find(key);
    if (it != base.end() && it->is_object() && value.is_object()) {
      merge_into(*it, value);
    } else {
      base[key] = value;
    }
  }
}

nlohmann::json load_config_document(const std::string& path) {
  std::error_code ec;
  const fs::path p(path);
  std::vector<fs::path> chain{fs::weakly_canonical(p, ec)};
  int loaded = 0;
  return load_with_includes(p, chain, loaded);
}

DaemonConfig parse_daemon_config(const nlohmann::json& document) {
  ConfigReader root(document, "");
  DaemonConfig config;
  if (root.has("include")) {
    (void)root.raw("include");  // resolved by load_config_document
  }
  if (root.has("description")) {
    (void)root.string("description");
  }
  {
    auto section = root.child("vehicle");
    config.flight.vehicle = parse_vehicle_params(section);
  }
  {
    auto section = root.child_or_empty("control");
    config.flight.control = control::parse_control_config(section);
  }
  {
    auto section = root.child_or_empty("estimation");
    config.flight.estimation = estimation::parse_estimation_config(section);
  }
  {
    auto section = root.child_or_empty("onboard");
    config.flight.onboard = ground::parse_onboard_config(section);
  }
  {
    auto section = root.child_or_empty("safety");
    config.flight.safety = ground::parse_safety_config(section);
  }
  {
    auto section = root.child("link");
    config.link = link::parse_link_config(section);
  }
  {
    auto section = root.child("mocap");
    config.mocap = natnet::ClientConfig::parse(section);
  }
  {
    auto section = root.child_or_empty("operator");
    config.operator_socket.socket = section.string_or("socket", config.operator_socket.socket);
    if (config.operator_socket.socket.empty()) {
      throw section.error_at("socket", "must be a path, e.g. /run/hoverlink/hoverlink.sock");
    }
    // sun_path holds 108 bytes with the terminating NUL.
    if (config.operator_socket.socket.size() > 107) {
      throw section.error_at("socket", "longer than the 107 bytes a Unix socket path may have");
    }
    section.finish();
  }
  {
    auto section = root.child_or_empty("recorder");
    auto& r = config.recorder;
    r.enabled = section.boolean_or("enabled", r.enabled);
    r.directory = section.string_or("directory", r.directory);
    if (r.directory.empty()) {
      throw section.error_at("directory", "must name a directory");
    }
    r.prefix = section.string_or("prefix", r.prefix);
    if (r.prefix.empty() || r.prefix.find('/') != std::string::npos) {
      throw section.error_at("prefix", "must be a non-empty file name prefix without '/'");
    }
    r.flush_interval_s =
        section.number_or("flush_interval_s", r.flush_interval_s, {0.05, 10.0, "s"});
    section.finish();
  }
  {
    auto section = root.child_or_empty("logging");
    auto& l = config.logging;
    l.level = parse_level(section);
    const std::string status = section.choice_or("status_line", "auto", {"auto", "on", "off"});
    l.status_line = status == "on"    ? StatusLineMode::on
                    : status == "off" ? StatusLineMode::off
                                      : StatusLineMode::automatic;
    l.status_interval_s =
        section.number_or("status_interval_s", l.status_interval_s, {0.05, 10.0, "s"});
    l.repeat_interval_s =
        section.number_or("repeat_interval_s", l.repeat_interval_s, {0.1, 3600.0, "s"});
    section.finish();
  }
  root.finish();
  check_command_stream_fits_line(config);
  return config;
}

GainsInputs parse_gains_inputs(const nlohmann::json& document) {
  if (!document.is_object()) {
    throw ConfigError("", "the top level must be a JSON object");
  }
  ConfigReader root(document, "");
  GainsInputs inputs;
  auto vehicle = root.child("vehicle");
  inputs.vehicle = parse_vehicle_params(vehicle);
  auto control_section = root.child_or_empty("control");
  inputs.control = control::parse_control_config(control_section);
  return inputs;
}

}  // namespace hoverlink::app
