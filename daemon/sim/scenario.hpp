// Scenario files (config/scenarios/*.json) and the setup of a batch run: which configuration
// files, which overrides, which operator actions at which times, which faults.
//
// A scenario file has one owned section, "scenario", and optional patches of the other
// sections: "sim", "control", "estimation" are JSON merge patches (RFC 7396) applied to the
// sections read from the configuration directory (sim.json, control.json) before those are
// parsed by their own modules; "onboard" and "safety" are whole sections (defaults when absent).
// Every key is validated; unknown keys are errors (hoverlink::ConfigReader). The format is in
// daemon/sim/README.md, "Scenarios".
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "common/vehicle_params.hpp"
#include "control/config.hpp"
#include "estimation/config.hpp"
#include "ground/flight_config.hpp"
#include "natnet/version.hpp"
#include "sim/config.hpp"
#include "sim/vehicle_sim.hpp"

namespace hoverlink::sim {

enum class ActionKind { arm, takeoff, go_to, land, kill, disarm, shutdown };
[[nodiscard]] const char* to_string(ActionKind kind);

// What the operator waits for before acting (as the ground station reports it).
enum class Condition {
  none,
  ready,     // link alive, onboard parameters applied, mocap fresh: arming possible
  armed,     // ground mode armed (the vehicle reported ARMED)
  flying,    // ground mode flying
  hovering,  // flying, reference phase hover (takeoff ramp or move done)
  landed,    // ground mode landed, or the vehicle reports LANDED
  disarmed,  // ground mode disarmed
};
[[nodiscard]] const char* to_string(Condition condition);

// One operator action. The actions run in order: each waits until t >= at_s (if given) and its
// condition has held for after_s (if given), then acts; a refusal is recorded and the script
// goes on.
struct Action {
  ActionKind kind = ActionKind::arm;
  std::optional<double> at_s;
  Condition when = Condition::none;
  double after_s = 0.0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // goto target (world, m)
};

// A named time window over which the summary reports mean, RMS and maximum errors.
struct AnalysisWindow {
  std::string name;
  TimeWindow window;
};

struct Scenario {
  std::string name;  // default: the file name without .json
  std::string description;
  double duration_s = 30.0;
  std::optional<std::uint64_t> seed;                       // overrides sim.seed
  std::optional<control::ControllerKind> controller;       // overrides control.controller
  std::optional<estimation::FilterKind> estimator_filter;  // overrides estimation.filter
  natnet::Version natnet_version{4, 1, 0, 0};
  std::vector<Action> actions;
  FaultWindows faults;
  std::optional<double> byte_error_rate;  // per delivered byte, both directions (a bit flip)
  std::vector<AnalysisWindow> windows;
  // Section patches and sections, as given (validated when the setup is made).
  nlohmann::json sim_patch = nlohmann::json::object();
  nlohmann::json control_patch = nlohmann::json::object();
  nlohmann::json estimation_patch = nlohmann::json::object();
  nlohmann::json onboard = nlohmann::json::object();
  nlohmann::json safety = nlohmann::json::object();
  nlohmann::json source;  // the whole file
};

// Parses a scenario document. `default_name` is used when "scenario.name" is absent.
[[nodiscard]] Scenario parse_scenario(const nlohmann::json& document,
                                      const std::string& default_name);
[[nodiscard]] Scenario load_scenario(const std::string& file_path);
// A path as given, or a bare name looked up as <config_dir>/scenarios/<name>.json.
[[nodiscard]] std::string resolve_scenario_path(const std::string& name_or_path,
                                                const std::string& config_dir);

// Command-line overrides (win over the scenario).
struct RunOverrides {
  std::optional<control::ControllerKind> controller;
  std::optional<std::uint64_t> seed;
  std::optional<estimation::FilterKind> estimator_filter;
};

// Everything a batch run needs, parsed and validated.
struct BatchSetup {
  VehicleParams vehicle;
  SimConfig sim;
  ground::FlightConfig flight;
  Scenario scenario;
  std::string config_dir;
  std::string scenario_path;
  nlohmann::json effective_config;  // the sections after the patches (for the log's sidecar)
};

// Reads <config_dir>/vehicle.json, sim.json and control.json ("control" and "estimation"),
// applies the scenario's patches and the overrides, and parses every section. Throws
// ConfigError (naming the key path) or std::runtime_error.
[[nodiscard]] BatchSetup make_batch_setup(const std::string& config_dir, Scenario scenario,
                                          const RunOverrides& overrides = {});

[[nodiscard]] std::optional<control::ControllerKind> parse_controller_kind(const std::string& s);
[[nodiscard]] std::optional<estimation::FilterKind> parse_filter_kind(const std::string& s);

}  // namespace hoverlink::sim
