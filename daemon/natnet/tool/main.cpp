// hoverlink-natnet: decode NatNet datagrams and captures, run the Motive emulator, listen to
// a server. Output is JSON lines on stdout; errors are JSON lines too (never a crash).
//
//   hoverlink-natnet dump [--version X.Y] [--lenient] FILE...
//   hoverlink-natnet dump --pcap CAPTURE [--version X.Y] [--port N]...
//   hoverlink-natnet serve [--version 4.1] [--rate 120] [--unicast] [--address A] ...
//   hoverlink-natnet listen [--server A] [--interface I] [--unicast] [--rigid-body NAME] ...
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>

#include "natnet/client.hpp"
#include "natnet/emulator.hpp"
#include "natnet/tool/json_output.hpp"
#include "natnet/tool/pcap_reader.hpp"

namespace {

using namespace hoverlink::natnet;
using nlohmann::json;
namespace asio = boost::asio;

// One JSON line on stdout, flushed: a reader sees each event as it happens.
void emit(const json& j) {
  std::cout << tool::line(j) << '\n' << std::flush;
}

void emit_error(const std::string& kind, const std::string& message, json extra = json::object()) {
  extra["error"] = {{"kind", kind}, {"message", message}};
  emit(extra);
}

std::optional<Version> parse_version_option(const std::string& text) {
  if (text.empty()) {
    return std::nullopt;
  }
  auto v = Version::parse(text);
  if (!v || !v->supported()) {
    throw CLI::ValidationError("--version",
                               "\"" + text + "\" is not a supported NatNet version (2.5 to 4.x)");
  }
  return v;
}

// Logs go to stderr so that stdout stays JSON lines.
void setup_logging(bool verbose) {
  auto logger = spdlog::stderr_color_mt("hoverlink-natnet");
  logger->set_level(verbose ? spdlog::level::debug : spdlog::level::info);
  spdlog::set_default_logger(logger);
}

int dump_files(const std::vector<std::string>& files, std::optional<Version> version,
               bool lenient) {
  tool::PacketDumper dumper(version, DecodeOptions{!lenient});
  int failures = 0;
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    if (!in) {
      emit_error("file", "cannot open " + f, {{"source", f}});
      ++failures;
      continue;
    }
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                          std::istreambuf_iterator<char>());
    emit(dumper.dump(bytes, f));
  }
  return failures + static_cast<int>(dumper.errors()) == 0 ? 0 : 1;
}

int dump_pcap(const std::string& path, std::optional<Version> version, bool lenient,
              const std::vector<std::uint16_t>& ports) {
  tool::PacketDumper dumper(version, DecodeOptions{!lenient});
  std::size_t problems = 0;
  std::string error;
  tool::CaptureOptions options;
  options.ports = ports;
  const bool ok = tool::read_capture(
      path, options,
      [&](const tool::Datagram& d) {
        json j = dumper.dump(d.payload, d.source);
        j["destination"] = d.destination;
        j["capture_frame"] = d.frame_index;
        j["time"] = d.time_s;
        emit(j);
      },
      [&](const tool::CaptureProblem& p) {
        ++problems;
        emit_error(p.kind, p.message,
                   {{"source", path}, {"capture_frame", p.frame_index}, {"time", p.time_s}});
      },
      error);
  if (!ok) {
    emit_error("capture", error, {{"source", path}});
    return 1;
  }
  return problems + dumper.errors() == 0 ? 0 : 1;
}

struct BodyArg {
  std::int32_t id;
  std::string name;
};

// Runs io until SIGINT or SIGTERM, or for duration_s when it is positive.
void run_until_signal_or(asio::io_context& io, double duration_s) {
  asio::signal_set signals(io, SIGINT, SIGTERM);
  signals.async_wait([&](const boost::system::error_code&, int) { io.stop(); });
  asio::steady_timer end(io);
  if (duration_s > 0) {
    end.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(duration_s)));
    end.async_wait([&](const boost::system::error_code& ec) {
      if (!ec) {
        io.stop();
      }
    });
  }
  io.run();
}

int serve(EmulatorConfig config, const std::vector<std::string>& bodies, double duration_s,
          std::string motion) {
  asio::io_context io;
  Emulator emulator(io, std::move(config));
  std::vector<BodyArg> parsed;
  for (const auto& b : bodies) {
    const auto colon = b.find(':');
    try {
      parsed.push_back({std::stoi(b.substr(0, colon)),
                        colon == std::string::npos ? "body" + b : b.substr(colon + 1)});
    } catch (const std::exception&) {
      emit_error("usage", "--body takes ID:NAME, e.g. 1:quad; got \"" + b + "\"");
      return 2;
    }
  }
  if (parsed.empty()) {
    parsed.push_back({1, "quad"});
  }
  for (const auto& b : parsed) {
    emulator.add_rigid_body(b.id, b.name);
  }
  emulator.start();
  // A slow horizontal circle 1 m above the floor (Motive Y-up) with a yaw that follows it, so
  // that a listener sees changing poses.
  const auto t0 = std::chrono::steady_clock::now();
  asio::steady_timer pose_timer(io);
  std::function<void()> update = [&] {
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    for (std::size_t i = 0; i < parsed.size(); ++i) {
      const double phase = 0.5 * t + static_cast<double>(i);
      const bool moving = motion == "circle";
      const Vec3f p{moving ? static_cast<float>(0.5 * std::cos(phase)) : 0.0F, 1.0F,
                    moving ? static_cast<float>(0.5 * std::sin(phase)) : 0.0F};
      const double yaw = moving ? -phase : 0.0;
      const Quatf q{0, static_cast<float>(std::sin(yaw / 2)), 0,
                    static_cast<float>(std::cos(yaw / 2))};
      emulator.set_rigid_body(parsed[i].id, p, q, true);
    }
    pose_timer.expires_after(std::chrono::milliseconds(5));
    pose_timer.async_wait([&](const boost::system::error_code& ec) {
      if (!ec) {
        update();
      }
    });
  };
  update();
  run_until_signal_or(io, duration_s);
  const auto& c = emulator.counters();
  emit({{"emulator",
         {{"frames_sent", c.frames_sent},
          {"connects", c.connects},
          {"model_def_requests", c.model_def_requests},
          {"keepalives", c.keepalives},
          {"echoes", c.echoes},
          {"unrecognized", c.unrecognized},
          {"send_errors", c.send_errors}}}});
  return 0;
}

json stats_json(const Client& client) {
  const auto& c = client.counters();
  json errors = json::object();
  for (std::size_t k = 0; k < kErrorKindCount; ++k) {
    if (c.parse_errors[k] != 0) {
      errors[std::string(to_string(static_cast<ErrorKind>(k)))] = c.parse_errors[k];
    }
  }
  auto lat = [](const LatencyStats& s) {
    return json{{"count", s.count},
                {"mean_s", s.mean},
                {"min_s", s.min},
                {"max_s", s.max},
                {"stddev_s", s.stddev()}};
  };
  return {{"stats",
           {{"state", to_string(client.state())},
            {"datagrams", c.datagrams},
            {"frames", c.frames},
            {"samples", c.samples},
            {"untracked_samples", c.untracked_samples},
            {"parse_errors", errors},
            {"frame_gaps", c.frame_gaps},
            {"frames_missed", c.frames_missed},
            {"frames_reordered", c.frames_reordered},
            {"server_restarts", c.server_restarts},
            {"foreign_packets", c.foreign_packets},
            {"silences", c.silences},
            {"system_latency", lat(client.system_latency())},
            {"software_latency", lat(client.software_latency())}}}};
}

int listen(ClientConfig config, std::uint64_t count, double duration_s) {
  asio::io_context io;
  const auto epoch = std::chrono::steady_clock::now();
  std::uint64_t seen = 0;
  Client client(io, std::move(config), [&](const RigidBodySample& s) {
    emit({{"sample", tool::to_json(s, epoch)}});
    if (count != 0 && ++seen >= count) {
      io.stop();
    }
  });
  client.start();
  run_until_signal_or(io, duration_s);
  if (client.server_info()) {
    emit({{"server_info", tool::to_json(*client.server_info())}});
  }
  emit(stats_json(client));
  return client.counters().frames > 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "NatNet (OptiTrack Motive) tools: decode datagrams and captures, emulate Motive, listen to a "
      "server"};
  app.require_subcommand(1);
  bool verbose = false;
  app.add_flag("-v,--verbose", verbose, "debug logging on stderr");

  auto* dump = app.add_subcommand(
      "dump", "decode raw datagram files or a pcap/pcapng capture into JSON lines");
  std::vector<std::string> files;
  std::string pcap;
  std::string dump_version;
  bool lenient = false;
  std::vector<std::uint16_t> ports = {1510, 1511};
  dump->add_option("files", files,
                   "files each holding one datagram (from the 4-byte NatNet header on)");
  dump->add_option("--pcap", pcap, "a pcap or pcapng capture of Motive traffic");
  dump->add_option("--version", dump_version,
                   "NatNet version to decode with (default: from SERVERINFO)");
  dump->add_option("--port", ports,
                   "UDP ports that carry NatNet in the capture (default 1510 1511)");
  dump->add_flag("--lenient", lenient, "accept bytes left over and mis-sized 4.1 sections");

  auto* serve_cmd = app.add_subcommand("serve", "run the Motive emulator");
  EmulatorConfig ec;
  std::string serve_version = "4.1";
  bool serve_unicast = false;
  std::vector<std::string> bodies;
  double serve_duration = 0;
  std::string motion = "circle";
  serve_cmd->add_option("--version", serve_version, "NatNet bitstream version to stream")
      ->capture_default_str();
  serve_cmd->add_option("--rate", ec.rate_hz, "frames per second")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 2000.0));
  serve_cmd->add_flag("--unicast", serve_unicast,
                      "unicast to connected clients instead of multicast");
  serve_cmd->add_option("--address", ec.address, "address of the command socket")
      ->capture_default_str();
  serve_cmd->add_option("--command-port", ec.command_port, "command port")->capture_default_str();
  serve_cmd->add_option("--data-port", ec.data_port, "data port (multicast)")
      ->capture_default_str();
  serve_cmd->add_option("--group", ec.multicast_group, "multicast group")->capture_default_str();
  serve_cmd->add_option("--interface", ec.multicast_interface,
                        "multicast interface, address or name (default: --address)");
  serve_cmd->add_option("--body", bodies, "rigid body ID:NAME (repeatable; default 1:quad)");
  serve_cmd->add_option("--motion", motion, "circle or still")
      ->capture_default_str()
      ->check(CLI::IsMember({"circle", "still"}));
  serve_cmd->add_option("--duration", serve_duration,
                        "stop after this many seconds (0: until Ctrl-C)");

  auto* listen_cmd =
      app.add_subcommand("listen", "connect to a NatNet server and print rigid-body samples");
  ClientConfig cc;
  std::string config_file;
  bool listen_unicast = false;
  std::string listen_version;
  std::uint64_t count = 0;
  double listen_duration = 0;
  bool listen_lenient = false;
  listen_cmd->add_option("--config", config_file,
                         "a JSON file whose \"mocap\" section configures the client");
  listen_cmd->add_option("--server", cc.server_address, "Motive's address")->capture_default_str();
  listen_cmd->add_option("--interface", cc.local_interface, "local interface, address or name");
  listen_cmd->add_flag("--unicast", listen_unicast,
                       "unicast with keep-alives instead of multicast");
  listen_cmd->add_option("--command-port", cc.command_port, "server command port")
      ->capture_default_str();
  listen_cmd->add_option("--data-port", cc.data_port, "data port")->capture_default_str();
  listen_cmd->add_option("--group", cc.multicast_group, "multicast group")->capture_default_str();
  listen_cmd->add_option("--rigid-body", cc.rigid_body_name,
                         "only this rigid body (name from MODELDEF)");
  listen_cmd->add_option("--version", listen_version,
                         "decode as this NatNet version (default: from SERVERINFO)");
  listen_cmd->add_option("--count", count, "stop after this many samples");
  listen_cmd->add_option("--duration", listen_duration, "stop after this many seconds");
  listen_cmd->add_flag("--lenient", listen_lenient,
                       "accept bytes left over and mis-sized 4.1 sections");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  setup_logging(verbose);
  try {
    if (dump->parsed()) {
      const auto v = parse_version_option(dump_version);
      if (!pcap.empty()) {
        return dump_pcap(pcap, v, lenient, ports);
      }
      if (files.empty()) {
        emit_error("usage", "dump needs FILE... or --pcap CAPTURE");
        return 2;
      }
      return dump_files(files, v, lenient);
    }
    if (serve_cmd->parsed()) {
      const auto v = parse_version_option(serve_version);
      ec.version = v.value_or(Version{4, 1, 0, 0});
      ec.multicast = !serve_unicast;
      return serve(ec, bodies, serve_duration, motion);
    }
    if (listen_cmd->parsed()) {
      if (!config_file.empty()) {
        const json doc = hoverlink::ConfigReader::load_file(config_file);
        hoverlink::ConfigReader root(doc, "");
        auto mocap = root.child("mocap");
        cc = ClientConfig::parse(mocap);
      } else {
        cc.multicast = !listen_unicast;
        cc.strict = !listen_lenient;
        cc.natnet_version = parse_version_option(listen_version);
      }
      return listen(cc, count, listen_duration);
    }
  } catch (const CLI::ValidationError& e) {
    emit_error("usage", e.what());
    return 2;
  } catch (const std::exception& e) {
    emit_error("startup", e.what());
    return 1;
  }
  return 0;
}
