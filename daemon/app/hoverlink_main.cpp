// hoverlink: the operator's client for hoverlinkd's control socket.
//
//   hoverlink arm | takeoff | land | disarm | kill
//   hoverlink goto X Y Z                       hover reference, m (world frame, z up)
//   hoverlink status [--json] [--watch [--interval S]]
//   options: --socket PATH (default $HOVERLINK_SOCKET, /run/hoverlink/hoverlink.sock, or the
//            loopback daemon's), --config FILE (read operator.socket from it)
//
// Exit status: 0 when the daemon accepted, 1 when it refused (the reason is printed), 2 when it
// cannot be reached.
#include <unistd.h>

#include <chrono>
#include <iostream>
#include <thread>

#include <CLI/CLI.hpp>

#include "app/config.hpp"
#include "app/operator_client.hpp"
#include "app/operator_server.hpp"

namespace {

using namespace hoverlink::app;

std::string socket_from_config(const std::string& path) {
  const auto document = load_config_document(path);
  if (document.contains("operator") && document["operator"].contains("socket") &&
      document["operator"]["socket"].is_string()) {
    return document["operator"]["socket"].get<std::string>();
  }
  return OperatorConfig{}.socket;
}

int print_reply(const std::string& command, const nlohmann::json& reply) {
  const ReplySummary summary = summarize_reply(command, reply);
  (summary.accepted ? std::cout : std::cerr) << summary.text << "\n";
  return summary.accepted ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hoverlink: operator commands for the hoverlinkd ground station"};
  app.require_subcommand(1);
  std::string socket_path;
  std::string config_path;
  app.add_option("--socket", socket_path, "the daemon's control socket");
  app.add_option("--config", config_path, "take the socket path from this config file");

  for (const char* name : {"arm", "takeoff", "land", "disarm", "kill"}) {
    app.add_subcommand(name, std::string(name) == "arm"       ? "arm (needs fresh mocap, the link "
                                                                "and acknowledged parameters)"
                             : std::string(name) == "takeoff" ? "take off to the hover height"
                             : std::string(name) == "land"    ? "land at the current position"
                             : std::string(name) == "disarm"  ? "disarm (on the ground)"
                                                              : "motors off at once (in the air: "
                                                                "the vehicle falls)");
  }
  double x = 0, y = 0, z = 0;
  auto* go = app.add_subcommand("goto", "set the hover reference (m, world frame, z up)");
  go->add_option("x", x, "x, m")->required();
  go->add_option("y", y, "y, m")->required();
  go->add_option("z", z, "z, m")->required();
  bool json = false, watch = false;
  double interval = 0.5;
  auto* status = app.add_subcommand("status", "the daemon's state");
  status->add_flag("--json", json, "the full status as JSON");
  status->add_flag("--watch", watch, "repeat until interrupted");
  status->add_option("--interval", interval, "seconds between --watch updates")
      ->check(CLI::Range(0.05, 60.0));

  CLI11_PARSE(app, argc, argv);

  try {
    if (socket_path.empty()) {
      socket_path = config_path.empty() ? default_socket_path() : socket_from_config(config_path);
    }
  } catch (const std::exception& e) {
    std::cerr << "hoverlink: " << e.what() << "\n";
    return 2;
  }
  const std::string command = app.get_subcommands().front()->get_name();
  try {
    if (command == "status") {
      const bool tty = ::isatty(STDOUT_FILENO) == 1;
      for (;;) {
        const auto reply = operator_request(socket_path, {{"cmd", "status"}});
        if (!summarize_reply(command, reply).accepted) {
          return print_reply(command, reply);
        }
        if (watch && tty && !json) {
          std::cout << "\033[H\033[2J";  // clear the screen between updates
        }
        std::cout << (json ? reply.dump(watch ? -1 : 2) + "\n" : format_status(reply));
        std::cout.flush();
        if (!watch) {
          return 0;
        }
        std::this_thread::sleep_for(std::chrono::duration<double>(interval));
      }
    }
    nlohmann::json request = {{"cmd", command}};
    if (command == "goto") {
      request["x"] = x;
      request["y"] = y;
      request["z"] = z;
    }
    return print_reply(command, operator_request(socket_path, request));
  } catch (const std::exception& e) {
    std::cerr << "hoverlink: " << e.what() << "\n";
    return 2;
  }
}
