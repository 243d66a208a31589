// hoverlink-sim: the vehicle simulator.
//
//   hoverlink-sim batch SCENARIO [--controller oic|lqr|pid] [--filter kalman|finite_difference]
//                 [--seed N] [--out DIR | --no-log] [--config-dir DIR] [--json] [--events]
//       Runs a scenario on the virtual clock, prints a summary, writes the flight log
//       DIR/<scenario>-<controller>-seed<N>.csv and its .json sidecar.
//   hoverlink-sim loopback [--config FILE] [--config-dir DIR] [--scenario FILE] [--pty PATH]
//                 [--natnet-port N] [--unicast] [--key-file F | --insecure] [--seed N]
//                 [--duration S]
//       Runs the vehicle in real time behind a NatNet server on 127.0.0.1 and a pseudo-terminal;
//       prints "ready pty=... natnet=HOST:PORT" on stdout when both are up; SIGINT/SIGTERM stop it.
//
// Configuration directory: --config-dir, else $HOVERLINK_CONFIG_DIR, else ./config when it has
// sim.json, else the source tree's config/ (compiled in).
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <random>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>

#include "common/system.hpp"
#include "hoverlink/protocol.hpp"
#include "link/ground_link.hpp"
#include "sim/batch.hpp"
#include "sim/loopback.hpp"

namespace {

namespace asio = boost::asio;
namespace fs = std::filesystem;
using namespace hoverlink;
using namespace hoverlink::sim;

#ifndef HOVERLINK_DEFAULT_CONFIG_DIR
#define HOVERLINK_DEFAULT_CONFIG_DIR "config"
#endif

std::string config_dir_or_default(const std::string& given) {
  if (!given.empty()) {
    return given;
  }
  if (auto env = environment_variable("HOVERLINK_CONFIG_DIR")) {
    return *env;
  }
  std::error_code ec;
  if (fs::exists("config/sim.json", ec)) {
    return "config";
  }
  return HOVERLINK_DEFAULT_CONFIG_DIR;
}

void setup_logging() {
  auto logger = spdlog::stderr_color_mt("hoverlink-sim");
  logger->set_level(spdlog::level::info);
  spdlog::set_default_logger(logger);
}

struct BatchOptions {
  std::string scenario;
  std::string controller;
  std::string filter;
  std::optional<std::uint64_t> seed;
  std::string out = "sim-out";
  bool no_log = false;
  std::string config_dir;
  bool json = false;
  bool events = false;
};

int command_batch(const BatchOptions& o) {
  const std::string config_dir = config_dir_or_default(o.config_dir);
  const std::string path = resolve_scenario_path(o.scenario, config_dir);
  RunOverrides overrides;
  overrides.seed = o.seed;
  if (!o.controller.empty()) {
    overrides.controller = parse_controller_kind(o.controller);
  }
  if (!o.filter.empty()) {
    overrides.estimator_filter = parse_filter_kind(o.filter);
  }
  Scenario scenario = load_scenario(path);
  BatchSetup setup = make_batch_setup(config_dir, std::move(scenario), overrides);
  setup.scenario_path = path;
  std::string csv;
  if (!o.no_log) {
    fs::create_directories(o.out);
    csv = (fs::path(o.out) / (batch_log_stem(setup) + ".csv")).string();
  }
  const auto t0 = std::chrono::steady_clock::now();
  BatchRunner runner(std::move(setup));
  const auto t1 = std::chrono::steady_clock::now();
  const std::clock_t c1 = std::clock();
  BatchResult result = runner.run(csv);
  const std::clock_t c2 = std::clock();
  const auto t2 = std::chrono::steady_clock::now();
  const double setup_s = std::chrono::duration<double>(t1 - t0).count();
  const double run_s = std::chrono::duration<double>(t2 - t1).count();
  const double cpu_s = static_cast<double>(c2 - c1) / CLOCKS_PER_SEC;
  const double simulated = result.summary["simulated_s"].get<double>();
  result.summary["speed"] = {{"setup_s", setup_s},
                             {"wall_s", run_s},
                             {"cpu_s", cpu_s},
                             {"real_time_factor", run_s > 0 ? simulated / run_s : 0.0},
                             {"real_time_factor_cpu", cpu_s > 0 ? simulated / cpu_s : 0.0}};
  if (o.json) {
    std::cout << result.summary.dump(2) << '\n';
  } else {
    std::cout << format_summary(result.summary);
    if (!csv.empty()) {
      std::cout << "log: " << csv << " (+ " << FlightLog::sidecar_path_for(csv) << ")\n";
    }
  }
  if (o.events) {
    for (const auto& e : result.events) {
      std::cout << fmt::format("{:9.3f}  {}\n", e.t_s, e.what);
    }
  }
  return 0;
}

struct LoopbackOptions {
  std::string config;
  std::string config_dir;
  std::string scenario;
  std::string pty;
  std::string natnet_address;
  int natnet_port = -1;
  bool unicast = false;
  std::string key_file;
  bool insecure = false;
  std::optional<std::uint64_t> seed;
  double duration_s = 0.0;
};

int command_loopback(const LoopbackOptions& o) {
  const std::string config_dir = config_dir_or_default(o.config_dir);
  std::string config_path = o.config;
  if (config_path.empty()) {
    const fs::path candidate = fs::path(config_dir) / "loopback-sim.json";
    std::error_code ec;
    if (fs::exists(candidate, ec)) {
      config_path = candidate.string();
    }
  }
  LoopbackConfig config;
  if (!config_path.empty()) {
    config = load_loopback_config(config_path);
  } else {
    nlohmann::json section = {{"auth", "insecure-no-key"}};
    ConfigReader r(section, "/loopback");
    config = parse_loopback_config(r);
  }
  if (!o.key_file.empty()) {
    config.key = link::load_key_file(o.key_file);
    config.insecure = false;
  } else if (o.insecure) {
    config.key = protocol::insecure_key();
    config.insecure = true;
  }
  if (!o.pty.empty()) config.pty_link = o.pty;
  if (!o.natnet_address.empty()) config.natnet.address = o.natnet_address;
  if (o.natnet_port >= 0) config.natnet.command_port = static_cast<std::uint16_t>(o.natnet_port);
  if (o.unicast) config.natnet.multicast = false;

  // The vehicle and the world: vehicle.json and sim.json, patched by the scenario if given.
  Scenario scenario;
  scenario.name = "loopback";
  if (!o.scenario.empty()) {
    scenario = load_scenario(resolve_scenario_path(o.scenario, config_dir));
    if (!scenario.actions.empty()) {
      spdlog::info(
          "scenario {}: its {} operator actions are ignored in loopback (the daemon's "
          "operator flies)",
          scenario.name, scenario.actions.size());
    }
  }
  RunOverrides overrides;
  overrides.seed = o.seed;
  BatchSetup setup = make_batch_setup(config_dir, scenario, overrides);
  if (!o.seed && !scenario.seed) {
    setup.sim.seed = std::random_device{}();
  }
  std::uint32_t boot_id = std::random_device{}();
  boot_id = boot_id == 0 ? 1 : boot_id;

  asio::io_context io;
  LoopbackSim sim(io, setup.vehicle, setup.sim, setup.scenario.faults, config, boot_id);
  sim.start();
  spdlog::info("loopback: vehicle {} (seed {}), pty {} -> {}, NatNet {} {}:{} (data {}), link {}",
               setup.vehicle.name, setup.sim.seed, config.pty_link, sim.pty_slave_path(),
               config.natnet.version.to_string(), config.natnet.address, sim.natnet_command_port(),
               config.natnet.multicast
                   ? config.natnet.multicast_group + ":" + std::to_string(config.natnet.data_port)
                   : std::string("unicast"),
               config.insecure ? "INSECURE (no key)" : "authenticated");
  std::cout << sim.ready_line() << std::endl;

  asio::signal_set signals(io, SIGINT, SIGTERM);
  signals.async_wait([&](const boost::system::error_code& ec, int signo) {
    if (!ec) {
      spdlog::info("loopback: signal {}: stopping", signo);
      sim.stop();
      io.stop();
    }
  });
  asio::steady_timer duration_timer(io);
  if (o.duration_s > 0) {
    duration_timer.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(o.duration_s)));
    duration_timer.async_wait([&](const boost::system::error_code& ec) {
      if (!ec) {
        sim.stop();
        io.stop();
      }
    });
  }
  io.run();
  sim.stop();
  const auto& st = sim.stats();
  const auto& shim = sim.vehicle().shim();
  spdlog::info(
      "loopback: stopped at {:.3f} s virtual; {} ticks ({} late, at most {} steps at once, "
      "max lag {:.1f} ms); {} mocap frames; {} bytes up, {} down ({} dropped); vehicle {}",
      sim.virtual_time(), st.ticks, st.late_ticks, st.max_catch_up_steps, st.max_lag_s * 1e3,
      st.mocap_frames_published, st.uplink_bytes, st.downlink_bytes, st.downlink_bytes_dropped,
      protocol::vehicle_state_name(shim.state));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  setup_logging();
  CLI::App app{
      "hoverlink-sim: the vehicle simulator (batch on a virtual clock, or loopback in "
      "real time)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(HOVERLINK_VERSION));

  BatchOptions b;
  auto* batch =
      app.add_subcommand("batch", "run a scenario on the virtual clock and write its log");
  batch->add_option("scenario", b.scenario, "scenario file, or a name in <config-dir>/scenarios")
      ->required();
  batch->add_option("--controller", b.controller, "override the scenario's controller")
      ->check(CLI::IsMember({"oic", "lqr", "pid"}));
  batch->add_option("--filter", b.filter, "override the estimator's filter")
      ->check(CLI::IsMember({"kalman", "finite_difference"}));
  batch->add_option("--seed", b.seed, "override the scenario's seed");
  batch->add_option("--out", b.out, "directory for the log (default sim-out)");
  batch->add_flag("--no-log", b.no_log, "write no log");
  batch->add_option("--config-dir", b.config_dir,
                    "directory with vehicle.json, sim.json, control.json");
  batch->add_flag("--json", b.json, "print the summary as JSON");
  batch->add_flag("--events", b.events, "print the events (mode changes, operator actions, ...)");

  LoopbackOptions l;
  auto* loop =
      app.add_subcommand("loopback", "run the vehicle in real time behind NatNet and a pty");
  loop->add_option("--config", l.config,
                   "loopback config (default <config-dir>/loopback-sim.json)");
  loop->add_option("--config-dir", l.config_dir,
                   "directory with vehicle.json, sim.json, scenarios/");
  loop->add_option("--scenario", l.scenario, "scenario whose sim patch and faults apply");
  loop->add_option("--pty", l.pty, "symlink to publish the pty slave at");
  loop->add_option("--natnet-address", l.natnet_address, "emulator address (default 127.0.0.1)");
  loop->add_option("--natnet-port", l.natnet_port, "emulator command port (0: any free port)");
  loop->add_flag("--unicast", l.unicast, "stream unicast instead of multicast");
  auto* key = loop->add_option("--key-file", l.key_file, "the link key file (the daemon's)");
  loop->add_flag("--insecure", l.insecure, "the all-zero key (no authentication)")->excludes(key);
  loop->add_option("--seed", l.seed, "seed of the noise and turbulence (default: random)");
  loop->add_option("--duration", l.duration_s, "stop after this many seconds (0: at a signal)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    if (*batch) {
      return command_batch(b);
    }
    return command_loopback(l);
  } catch (const std::exception& e) {
    std::cerr << "hoverlink-sim: " << e.what() << "\n";
    return 2;
  }
}
