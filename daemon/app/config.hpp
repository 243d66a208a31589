// The daemon's configuration: one JSON file, optionally built from others with a top-level
// "include" (see config/README.md for every key, its unit, default and range).
//
//   {
//     "include": ["vehicle.json", "control.json"],   // relative to this file; merged first
//     "vehicle": {...}, "control": {...}, "estimation": {...},   // owned by their modules
//     "onboard": {...}, "safety": {...},                          // daemon/ground
//     "link": {"auth", "key_file", "serial": {...}, "timings": {...}},   // daemon/link
//     "mocap": {...},                                             // daemon/natnet
//     "operator": {"socket"}, "recorder": {...}, "logging": {...} // daemon/app (here)
//   }
//
// Includes are resolved recursively and deep-merged: the included files in their order, then
// the including file's own keys on top (objects merge key by key; any other value replaces).
// Every section is then parsed by the module that owns it; an unknown key, a wrong type or an
// out-of-range value is a ConfigError naming the key path (e.g. /link/serial/baud).
#pragma once

#include <string>

#include <spdlog/common.h>
#include <nlohmann/json.hpp>

#include "ground/flight_config.hpp"
#include "link/link_config.hpp"
#include "natnet/config.hpp"

namespace hoverlink::app {

struct OperatorConfig {
  std::string socket = "/run/hoverlink/hoverlink.sock";
};

struct RecorderConfig {
  bool enabled = true;
  std::string directory = "flights";
  std::string prefix = "flight";  // file names: <prefix>-<UTC start time>.csv / .json
  double flush_interval_s = 1.0;  // a crash loses at most this much of the log
};

enum class StatusLineMode { automatic, on, off };

struct LoggingConfig {
  spdlog::level::level_enum level = spdlog::level::info;
  StatusLineMode status_line = StatusLineMode::automatic;  // automatic: when stdout is a tty
  double status_interval_s = 0.2;
  double repeat_interval_s = 5.0;  // a repeated warning is logged at most once per this
};

struct DaemonConfig {
  ground::FlightConfig flight;
  link::LinkConfig link;
  natnet::ClientConfig mocap;
  OperatorConfig operator_socket;
  RecorderConfig recorder;
  LoggingConfig logging;
};

// Reads `path` and everything it includes, merged. Throws ConfigError (syntax errors name the
// file, line and column; include errors name the including file and /include/<i>: a missing
// file, a cycle, nesting deeper than 16, more than 64 inclusions in all).
[[nodiscard]] nlohmann::json load_config_document(const std::string& path);

// Deep merge: objects key by key, anything else replaced by `overlay`'s value.
void merge_into(nlohmann::json& base, const nlohmann::json& overlay);

// Parses and validates every section of a merged document. Throws ConfigError.
[[nodiscard]] DaemonConfig parse_daemon_config(const nlohmann::json& document);

// Only what `hoverlinkd gains` needs: "vehicle" and "control" (other sections not read, so the
// report works on a lab config whose key file is not on this machine).
struct GainsInputs {
  VehicleParams vehicle;
  control::ControlConfig control;
};
[[nodiscard]] GainsInputs parse_gains_inputs(const nlohmann::json& document);

}  // namespace hoverlink::app
