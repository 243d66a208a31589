// hoverlinkd: the ground-station daemon.
//
//   hoverlinkd run --config FILE                 fly: Motive + serial port (config/lab.json)
//   hoverlinkd loopback [--config FILE] [--scenario FILE] [-- SIM-ARGS...]
//                                               the simulator as a child + the daemon on it
//   hoverlinkd gains --config FILE [--json]      the controller design report
//   hoverlinkd check-config FILE [--print]       validate (exit 1 naming the key path)
//   hoverlinkd keygen FILE                       a new 128-bit link key, mode 0600
#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <boost/asio/io_context.hpp>

#include "app/config.hpp"
#include "app/console.hpp"
#include "app/daemon.hpp"
#include "app/keygen.hpp"
#include "app/scenario_player.hpp"
#include "app/sim_process.hpp"
#include "app/version.hpp"
#include "control/design.hpp"
#include "control/gains_report.hpp"
#include "control/thrust.hpp"
#include "estimation/config.hpp"
#include "ground/ground_core.hpp"
#include "sim/scenario.hpp"

namespace {

using namespace hoverlink;
using namespace hoverlink::app;

struct CommonOptions {
  std::string log_level;    // overrides logging.level
  std::string status_line;  // overrides logging.status_line
};

std::shared_ptr<StatusLine> make_status_line(const DaemonConfig& config,
                                             const CommonOptions& common) {
  StatusLineMode mode = config.logging.status_line;
  if (common.status_line == "on") mode = StatusLineMode::on;
  if (common.status_line == "off") mode = StatusLineMode::off;
  const bool enabled =
      mode == StatusLineMode::on || (mode == StatusLineMode::automatic && stdout_is_terminal());
  return std::make_shared<StatusLine>(enabled);
}

spdlog::level::level_enum level_of(const DaemonConfig& config, const CommonOptions& common) {
  return common.log_level.empty() ? config.logging.level
                                  : spdlog::level::from_str(common.log_level);
}

// Runs the daemon on `io` until it finishes; returns its exit code.
int run_daemon(boost::asio::io_context& io, Daemon& daemon) {
  daemon.start();
  io.run();
  return daemon.exit_code();
}

int command_run(const std::string& config_path, const CommonOptions& common) {
  const nlohmann::json document = load_config_document(config_path);
  DaemonConfig config = parse_daemon_config(document);
  auto status = make_status_line(config, common);
  setup_logging(level_of(config, common), status);
  boost::asio::io_context io;
  DaemonOptions options;
  options.config_path = std::filesystem::absolute(config_path).string();
  options.config_document = document;
  options.status_line = status;
  Daemon daemon(io, std::move(config), std::move(options));
  return run_daemon(io, daemon);
}

std::string default_loopback_config() {
  for (const std::string dir : {kSourceConfigDir, kInstallConfigDir}) {
    std::string path = dir + "/loopback.json";
    std::error_code ec;
    if (std::filesystem::exists(path, ec)) {
      return path;
    }
  }
  throw std::runtime_error(std::string("no loopback config found in ") + kSourceConfigDir + " or " +
                           kInstallConfigDir + "; give one with --config");
}

// The scenario's ground-side sections apply to the daemon (the simulator applies its "sim"
// patch and its faults): "control" and "estimation" are merge patches, "onboard" and "safety"
// whole sections, "controller" and "estimator_filter" overrides.
void apply_scenario(nlohmann::json& document, const sim::Scenario& scenario) {
  if (!scenario.control_patch.empty()) {
    document["control"].merge_patch(scenario.control_patch);
  }
  if (!scenario.estimation_patch.empty()) {
    document["estimation"].merge_patch(scenario.estimation_patch);
  }
  if (scenario.source.contains("onboard")) {
    document["onboard"] = scenario.onboard;
  }
  if (scenario.source.contains("safety")) {
    document["safety"] = scenario.safety;
  }
  if (scenario.controller) {
    document["control"]["controller"] = control::to_string(*scenario.controller);
  }
  if (scenario.estimator_filter) {
    document["estimation"]["filter"] = estimation::to_string(*scenario.estimator_filter);
  }
}

// Loopback only: the key the daemon and the simulator share, made for the occasion when the
// config's key file does not exist yet.
void ensure_loopback_key(const nlohmann::json& document) {
  const auto link = document.value("link", nlohmann::json::object());
  if (link.value("auth", "required") != "required" || !link.contains("key_file") ||
      !link["key_file"].is_string()) {
    return;
  }
  const std::filesystem::path key = link["key_file"].get<std::string>();
  std::error_code ec;
  if (std::filesystem::exists(key, ec)) {
    return;
  }
  if (key.has_parent_path() && !std::filesystem::exists(key.parent_path(), ec)) {
    std::filesystem::create_directories(key.parent_path(), ec);
    std::filesystem::permissions(key.parent_path(), std::filesystem::perms::owner_all, ec);
  }
  write_new_key_file(key.string());
  std::cerr << "hoverlinkd: loopback: made a new link key " << key.string()
            << " for the daemon and the simulator\n";
}

int command_loopback(std::string config_path, const std::string& scenario_arg,
                     const std::string& sim_program, const std::vector<std::string>& sim_args,
                     double ready_timeout_s, const CommonOptions& common) {
  namespace fs = std::filesystem;
  if (config_path.empty()) {
    config_path = default_loopback_config();
  }
  const fs::path config_dir = fs::absolute(config_path).parent_path();
  std::error_code ec;
  const bool config_dir_has_sim = fs::exists(config_dir / "sim.json", ec);
  nlohmann::json document = load_config_document(config_path);
  std::optional<sim::Scenario> scenario;
  std::string scenario_path;
  if (!scenario_arg.empty()) {
    scenario_path = sim::resolve_scenario_path(
        scenario_arg, config_dir_has_sim ? config_dir.string() : std::string(kSourceConfigDir));
    scenario = sim::load_scenario(scenario_path);
    apply_scenario(document, *scenario);
  }
  ensure_loopback_key(document);
  // Validate before starting anything: a config error is reported without a simulator.
  DaemonConfig config = parse_daemon_config(document);
  auto status = make_status_line(config, common);
  setup_logging(level_of(config, common), status);

  // The simulator is told what the daemon's config says (transport, key), so that one file
  // describes the run; but its pty and NatNet port are private to this run (a directory of our
  // own, any free port), so that loopback runs on one machine never meet. The ready line says
  // where they are.
  std::string private_dir = (fs::temp_directory_path() / "hoverlink-loopback-XXXXXX").string();
  if (::mkdtemp(private_dir.data()) == nullptr) {
    throw std::runtime_error("cannot create a directory for the simulator's pty in " +
                             fs::temp_directory_path().string());
  }
  struct RemoveDir {
    std::string path;
    ~RemoveDir() {
      std::error_code ignored;
      std::filesystem::remove_all(path, ignored);
    }
  } remove_private_dir{private_dir};
  std::vector<std::string> args{"loopback", "--pty", private_dir + "/pty", "--natnet-port", "0"};
  if (!config.mocap.multicast) {
    args.emplace_back("--unicast");
  }
  if (config.link.ground.insecure) {
    args.emplace_back("--insecure");
  } else {
    args.insert(args.end(), {"--key-file", document["link"]["key_file"].get<std::string>()});
  }
  if (config_dir_has_sim) {
    args.insert(args.end(), {"--config-dir", config_dir.string()});
  }
  if (!scenario_path.empty()) {
    args.insert(args.end(), {"--scenario", scenario_path});
  }
  args.insert(args.end(), sim_args.begin(), sim_args.end());

  boost::asio::io_context io;
  SimProcess sim(io, sim_program.empty() ? find_sim_program() : sim_program, args);
  const SimReady ready =
      sim.start(std::chrono::milliseconds(static_cast<long>(ready_timeout_s * 1000.0)));

  // The daemon runs unchanged on the simulator's pty and NatNet server.
  document["link"]["serial"]["device"] = ready.pty;
  document["mocap"]["server"] = ready.natnet_host;
  document["mocap"]["command_port"] = ready.natnet_port;
  config = parse_daemon_config(document);

  DaemonOptions options;
  options.config_path = fs::absolute(config_path).string();
  options.config_document = document;
  options.status_line = status;
  if (scenario) {
    // As hoverlink-sim batch records it; t = 0 of the scenario is the daemon's start (the
    // simulator's clock started a few ms before, when it printed its ready line).
    options.extra_sidecar = {{"scenario", scenario->name},
                             {"scenario_file", scenario_path},
                             {"scenario_source", scenario->source},
                             {"scenario_t0_s", 0.0}};
  }
  Daemon daemon(io, std::move(config), std::move(options));
  std::unique_ptr<ScenarioPlayer> player;
  if (scenario) {
    player = std::make_unique<ScenarioPlayer>(daemon, *scenario, 0.0);
    daemon.on_tick_hook = [&player](double now) { player->tick(now); };
  }
  sim.forward_output([&daemon](int) {
    if (!daemon.finished()) {
      daemon.abort("the simulator exited", 1);
    }
  });
  // The daemon has finished: stop reading the simulator so that io.run() returns.
  daemon.on_finished = [&sim] { sim.stop_forwarding(); };
  const int code = run_daemon(io, daemon);
  sim.stop();
  return code;
}

int command_gains(const std::string& config_path, bool json) {
  const nlohmann::json document = load_config_document(config_path);
  const GainsInputs inputs = parse_gains_inputs(document);
  const ThrustCurve curve = thrust_curve(inputs.vehicle);
  control::VehicleLimits limits;
  limits.mass_kg = inputs.vehicle.mass_kg;
  limits.gravity = inputs.vehicle.gravity_m_s2;
  limits.min_thrust_n = 4.0 * curve.min_thrust_N();
  limits.max_thrust_n = 4.0 * curve.max_thrust_N();
  const auto design = control::design_controllers(inputs.control, limits.gravity);
  if (json) {
    std::cout << control::gains_json(inputs.control, design, limits).dump(2) << "\n";
  } else {
    std::cout << control::gains_text(inputs.control, design, limits);
  }
  return 0;
}

int command_check_config(const std::string& config_path, bool print) {
  const nlohmann::json document = load_config_document(config_path);
  const DaemonConfig config = parse_daemon_config(document);
  // Everything `run` does before it opens a socket: design the controllers, build and check the
  // onboard parameter set.
  const ground::GroundCore core(config.flight);
  if (print) {
    std::cout << document.dump(2) << "\n";
    return 0;
  }
  std::cout << "config OK: " << config_path << "\n"
            << "  controller " << control::to_string(config.flight.control.controller)
            << ", period " << config.flight.control.period_s << " s, hover "
            << config.flight.control.reference.hover_height_m << " m\n"
            << "  serial " << config.link.serial.device << " at " << config.link.serial.baud
            << " baud, auth "
            << (config.link.ground.insecure ? "INSECURE (no key)" : "SipHash-2-4 (key file)")
            << "\n"
            << "  mocap " << config.mocap.server_address << " ("
            << (config.mocap.multicast ? "multicast" : "unicast") << "), rigid body "
            << (config.mocap.rigid_body_id ? std::to_string(*config.mocap.rigid_body_id)
                                           : "\"" + config.mocap.rigid_body_name + "\"")
            << "\n"
            << "  operator socket " << config.operator_socket.socket << "\n"
            << "  recorder " << (config.recorder.enabled ? config.recorder.directory : "off")
            << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "hoverlinkd: the hoverlink ground-station daemon (OptiTrack NatNet in, OIC "
      "control, authenticated serial link to the quadrotor)"};
  app.set_version_flag("--version", std::string(kVersion));
  app.require_subcommand(1);
  CommonOptions common;
  auto add_common = [&](CLI::App* sub) {
    sub->add_option("--log-level", common.log_level, "override logging.level")
        ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));
    sub->add_option("--status-line", common.status_line,
                    "override logging.status_line (auto: when stdout is a terminal)")
        ->check(CLI::IsMember({"auto", "on", "off"}));
  };

  std::string run_config;
  auto* run = app.add_subcommand("run", "run the daemon (the lab: Motive and the serial port)");
  run->add_option("--config", run_config, "config file, e.g. /etc/hoverlink/lab.json")->required();
  add_common(run);

  std::string loop_config, scenario, sim_program;
  std::vector<std::string> sim_args;
  double ready_timeout_s = 10.0;
  auto* loop = app.add_subcommand(
      "loopback", "start `hoverlink-sim loopback` and run the daemon on it (config/loopback.json)");
  loop->add_option("--config", loop_config, "config file (default: config/loopback.json)");
  loop->add_option("--scenario", scenario, "scenario file for the simulator");
  loop->add_option(
      "--sim", sim_program,
      "simulator program (default: $HOVERLINK_SIM, or hoverlink-sim beside hoverlinkd)");
  loop->add_option("--ready-timeout", ready_timeout_s, "seconds to wait for the ready line")
      ->check(CLI::Range(0.1, 600.0));
  loop->add_option("sim-args", sim_args, "more arguments for the simulator (after --)");
  add_common(loop);

  std::string gains_config;
  bool gains_json_output = false;
  auto* gains =
      app.add_subcommand("gains", "print the controller design (A, B, Q, R, K, P, poles)");
  gains->add_option("--config", gains_config, "config file (its vehicle and control sections)")
      ->required();
  gains->add_flag("--json", gains_json_output, "JSON instead of text");

  std::string check_file;
  bool check_print = false;
  auto* check = app.add_subcommand("check-config", "validate a config file (exit 1 on an error)");
  check->add_option("file", check_file, "config file")->required();
  check->add_flag("--print", check_print, "print the merged config (includes resolved)");

  std::string key_file;
  auto* keygen = app.add_subcommand("keygen", "write a new 128-bit link key (mode 0600)");
  keygen->add_option("file", key_file, "key file to create (never overwritten)")->required();

  CLI11_PARSE(app, argc, argv);

  try {
    if (*run) return command_run(run_config, common);
    if (*loop) {
      return command_loopback(loop_config, scenario, sim_program, sim_args, ready_timeout_s,
                              common);
    }
    if (*gains) return command_gains(gains_config, gains_json_output);
    if (*check) return command_check_config(check_file, check_print);
    if (*keygen) {
      write_new_key_file(key_file);
      std::cout << "wrote a new link key to " << key_file
                << " (mode 0600). Load the same key into the vehicle (firmware_shim/README.md) "
                   "and set link.key_file to this file.\n";
      return 0;
    }
  } catch (const hoverlink::ConfigError& e) {
    std::cerr << "hoverlinkd: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "hoverlinkd: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
