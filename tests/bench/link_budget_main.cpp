// hoverlink-bench-link-budget: what the link spends at a config's rates (docs/BENCHMARKS.md),
// run by scripts/bench-link-budget.
//
//   1. Frame sizes, measured: one frame of each type encoded by the protocol library (a real
//      handshake between a ground and a vehicle endpoint, then each message).
//   2. The budget at the config's rates, each direction, against the line (baud / 10 bytes/s,
//      8N1): COMMAND every control period (HEARTBEAT only when no uplink frame went out for
//      heartbeat_period_s), TELEMETRY at onboard.telemetry_rate_hz, HELLO at the shim's
//      in-session period; the PARAMS upload once per session; and the one-way wire time of
//      each frame (bytes x 10 / baud, plus the XBee's packetisation gap: facts/link.md).
//   3. MAVLink 2's equivalents at the same rates, unsigned and signed (mavlink_sizes.hpp).
//   4. Measured: a real flight of the daemon against the shim (FlightRig) at the config's
//      control period, its serial byte counters over a window of steady flight.
#include <cmath>
#include <fstream>
#include <iostream>
#include <string>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "app/config.hpp"
#include "flight_rig.hpp"
#include "hoverlink/protocol.hpp"
#include "hoverlink/shim/shim.h"
#include "link/line_budget.hpp"
#include "mavlink_sizes.hpp"

namespace hoverlink::bench {
namespace {

using protocol::MessageType;

// XBee Pro S1 transparent mode (facts/link.md): an RF packet leaves after RO character times of
// silence (default RO = 3) or when this many bytes have gathered.
constexpr double kXbeeRoCharacters = 3.0;
constexpr std::size_t kXbeePacketBytes = 100;
// The mocap rate of the measured flight: a whole multiple of the lab's 20 Hz control rate.
constexpr double kFlightMocapHz = 100.0;
constexpr double kFlightWarmupS = 2.0;

struct FrameSizes {
  std::map<std::string, std::size_t> bytes;  // wire bytes, delimiter included
};

// One real frame of every type, through a real handshake.
FrameSizes measure_frames() {
  const protocol::Key key{};  // the key changes bytes, not sizes
  protocol::Endpoint ground(protocol::Role::ground, key);
  protocol::Endpoint vehicle(protocol::Role::vehicle, key, 1);
  protocol::FrameBuffer buffer{};
  FrameSizes sizes;
  const auto note = [&](MessageType type, const protocol::Sent& sent) {
    if (!sent.ok()) {
      throw std::runtime_error(fmt::format("encoding {} failed: {}", protocol::to_string(type),
                                           protocol::to_string(sent.status)));
    }
    sizes.bytes[std::string(protocol::to_string(type))] = sent.frame.size();
    return sent.frame;
  };
  const auto deliver = [](protocol::Endpoint& to, std::span<const std::uint8_t> frame) {
    std::optional<protocol::Received> last;
    to.feed(frame, [&](const protocol::Received& r) { last = r; });
    if (!last || last->status != protocol::RxStatus::ok) {
      throw std::runtime_error("the handshake of the frame-size measurement failed");
    }
    return *last;
  };
  const auto hello =
      deliver(ground, note(MessageType::hello, vehicle.send_hello(HL_SHIM_DISARMED, buffer)));
  const auto challenge = std::get<protocol::Hello>(*hello.message).challenge;
  deliver(vehicle, note(MessageType::sync, ground.send_sync(challenge, 0x5EED0001U, buffer)));
  note(MessageType::command,
       ground.send(protocol::Command{4.905F, 0.5F, -0.25F, HL_CMD_FLAG_ARM}, buffer));
  note(MessageType::heartbeat, ground.send(protocol::Heartbeat{0}, buffer));
  protocol::ParamsPage page{};
  page.generation = 1;
  page.page_count = HL_PARAM_PAGES;
  for (auto& v : page.values) v = 1.5F;  // no zero bytes: COBS at its usual size
  note(MessageType::params, ground.send(page, buffer));
  protocol::Telemetry t{};
  t.roll = 0.01F;
  t.battery_v = 11.8F;
  t.state = HL_SHIM_FLYING;
  note(MessageType::telemetry, vehicle.send(t, buffer));
  note(MessageType::params_ack,
       vehicle.send(protocol::ParamsAck{1, 0, HL_ACK_STAGED, HL_ACK_NO_SLOT, 1}, buffer));
  // A frame shorter than 254 bytes gains exactly one COBS byte: the size does not depend on
  // the content. Checked against the protocol's own table, which must agree.
  for (const auto type :
       {MessageType::command, MessageType::heartbeat, MessageType::params, MessageType::sync,
        MessageType::telemetry, MessageType::params_ack, MessageType::hello}) {
    const auto name = std::string(protocol::to_string(type));
    if (sizes.bytes.at(name) != protocol::wire_size(type)) {
      throw std::runtime_error(fmt::format("{}: encoded {} bytes, protocol::wire_size says {}",
                                           name, sizes.bytes.at(name), protocol::wire_size(type)));
    }
  }
  return sizes;
}

struct Rates {
  double line_bytes_per_s;
  double baud;
  double command_hz;
  double heartbeat_hz_idle;  // in session, no COMMAND going out
  double telemetry_hz;
  double telemetry_max_hz;
  double hello_hz_session;
  double hello_hz_no_session;
};

nlohmann::json flow(const char* what, double bytes, double hz, double line) {
  return {{"what", what},
          {"frame_bytes", bytes},
          {"rate_hz", hz},
          {"bytes_per_s", bytes * hz},
          {"line_fraction", bytes * hz / line}};
}

nlohmann::json direction(const char* name, nlohmann::json flows, double line) {
  double total = 0;
  for (const auto& f : flows) total += f["bytes_per_s"].get<double>();
  return {{"direction", name},
          {"flows", flows},
          {"bytes_per_s", total},
          {"line_bytes_per_s", line},
          {"line_fraction", total / line}};
}

nlohmann::json hoverlink_budget(const FrameSizes& f, const Rates& r) {
  const auto b = [&](MessageType t) {
    return double(f.bytes.at(std::string(protocol::to_string(t))));
  };
  const double line = r.line_bytes_per_s;
  const double params_bytes = b(MessageType::params) * HL_PARAM_PAGES;
  const double acks_bytes = b(MessageType::params_ack) * HL_PARAM_PAGES;
  return {
      {"flying",
       {direction(
            "uplink",
            {flow("COMMAND every control period", b(MessageType::command), r.command_hz, line)},
            line),
        direction("downlink",
                  {flow("TELEMETRY", b(MessageType::telemetry), r.telemetry_hz, line),
                   flow("HELLO (in session)", b(MessageType::hello), r.hello_hz_session, line)},
                  line)}},
      {"idle_in_session",
       {direction("uplink",
                  {flow("HEARTBEAT (no COMMAND due)", b(MessageType::heartbeat),
                        r.heartbeat_hz_idle, line)},
                  line),
        direction("downlink",
                  {flow("TELEMETRY", b(MessageType::telemetry), r.telemetry_hz, line),
                   flow("HELLO (in session)", b(MessageType::hello), r.hello_hz_session, line)},
                  line)}},
      {"telemetry_at_its_maximum",
       direction("downlink",
                 {flow("TELEMETRY", b(MessageType::telemetry), r.telemetry_max_hz, line),
                  flow("HELLO (in session)", b(MessageType::hello), r.hello_hz_session, line)},
                 line)},
      {"no_session_downlink",
       direction("downlink",
                 {flow("HELLO (no session)", b(MessageType::hello), r.hello_hz_no_session, line)},
                 line)},
      {"session_start_one_off",
       {{"uplink_bytes", b(MessageType::sync) + params_bytes},
        {"uplink_line_s", (b(MessageType::sync) + params_bytes) / line},
        {"downlink_bytes", acks_bytes},
        {"downlink_line_s", acks_bytes / line},
        {"what", fmt::format("SYNC + {} PARAMS pages up, {} PARAMS_ACK down", HL_PARAM_PAGES,
                             HL_PARAM_PAGES)}}}};
}

nlohmann::json wire_times(const FrameSizes& f, const Rates& r) {
  nlohmann::json out = nlohmann::json::array();
  const double byte_s = link::kBitsPerByte8N1 / r.baud;
  for (const auto& [name, bytes] : f.bytes) {
    const double uart = static_cast<double>(bytes) * byte_s;
    const double gap = kXbeeRoCharacters * byte_s;
    out.push_back({{"frame", name},
                   {"wire_bytes", bytes},
                   {"uart_ms", uart * 1e3},
                   {"xbee_ro_gap_ms", gap * 1e3},
                   {"rf_packets", (bytes + kXbeePacketBytes - 1) / kXbeePacketBytes},
                   // UART into the sending XBee, its RO gap, UART out of the receiving one; the
                   // radio's air time and acknowledgement (a few ms, facts/link.md) come on top.
                   {"one_way_ms_without_air", (2 * uart + gap) * 1e3}});
  }
  return out;
}

nlohmann::json mavlink_budget(const Rates& r) {
  using namespace mavlink;
  const double line = r.line_bytes_per_s;
  nlohmann::json messages = nlohmann::json::array();
  for (const auto* m : {&kHeartbeat, &kSetAttitudeTarget, &kManualControl, &kAttitude,
                        &kServoOutputRaw, &kSysStatus}) {
    messages.push_back(
        {{"name", m->name},
         {"id", m->id},
         {"role", m->role},
         {"payload_bytes", {m->min_payload, m->max_payload}},
         {"wire_bytes", {wire_bytes(m->min_payload, false), wire_bytes(m->max_payload, false)}},
         {"wire_bytes_signed",
          {wire_bytes(m->min_payload, true), wire_bytes(m->max_payload, true)}},
         {"uart_ms",
          double(wire_bytes(m->max_payload, false)) * link::kBitsPerByte8N1 / r.baud * 1e3},
         {"uart_ms_signed",
          double(wire_bytes(m->max_payload, true)) * link::kBitsPerByte8N1 / r.baud * 1e3}});
  }
  nlohmann::json cases = nlohmann::json::array();
  for (const bool sign : {false, true}) {
    const auto w = [&](const Message& m) { return double(wire_bytes(m.max_payload, sign)); };
    const double telemetry = w(kAttitude) + w(kServoOutputRaw) + w(kSysStatus);
    // MAVLink components send HEARTBEAT at 1 Hz whatever else they send
    // (https://mavlink.io/en/services/heartbeat.html).
    constexpr double kHeartbeatHz = 1.0;
    cases.push_back(
        {{"signed", sign},
         {"uplink_set_attitude_target",
          direction("uplink",
                    {flow("SET_ATTITUDE_TARGET every control period", w(kSetAttitudeTarget),
                          r.command_hz, line),
                     flow("HEARTBEAT", w(kHeartbeat), kHeartbeatHz, line)},
                    line)},
         {"uplink_manual_control", direction("uplink",
                                             {flow("MANUAL_CONTROL every control period",
                                                   w(kManualControl), r.command_hz, line),
                                              flow("HEARTBEAT", w(kHeartbeat), kHeartbeatHz, line)},
                                             line)},
         {"downlink", direction("downlink",
                                {flow("ATTITUDE + SERVO_OUTPUT_RAW + SYS_STATUS", telemetry,
                                      r.telemetry_hz, line),
                                 flow("HEARTBEAT", w(kHeartbeat), kHeartbeatHz, line)},
                                line)},
         {"telemetry_set_bytes", telemetry},
         {"telemetry_set_rf_packets",
          (static_cast<std::size_t>(telemetry) + kXbeePacketBytes - 1) / kXbeePacketBytes}});
  }
  return {{"frame",
           "header 10 + payload + checksum 2 (+ signature 13); payload lengths of "
           "common.xml / minimal.xml (MAVLINK_MSG_ID_*_MIN_LEN .. _LEN); sizes at the "
           "full length (with extension fields)"},
          {"messages", messages},
          {"budgets", cases}};
}

// A real flight at the config's rates: the serial port's byte counters in steady flight.
nlohmann::json measure_flight(const nlohmann::json& document, double period_s, double seconds) {
  RigOptions options;
  options.control_period_s = period_s;
  options.mocap_period_s = 1.0 / kFlightMocapHz;
  options.max_frames = static_cast<std::size_t>((60.0 + seconds) * kFlightMocapHz);
  for (const char* section : {"control", "estimation", "onboard", "safety"}) {
    if (document.contains(section)) options.overrides[section] = document[section];
  }
  if (document.contains("link") && document["link"].contains("timings")) {
    options.overrides["link"]["timings"] = document["link"]["timings"];
  }
  FlightRig rig(options);
  rig.take_off();
  std::this_thread::sleep_for(std::chrono::duration<double>(kFlightWarmupS));
  const auto before = rig.on_daemon([](app::Daemon& d) { return d.status(); });
  const auto t0 = Clock::now();
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  const auto after = rig.on_daemon([](app::Daemon& d) { return d.status(); });
  const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
  rig.stop();
  using P = nlohmann::json::json_pointer;
  const auto rate = [&](const char* pointer) {
    return (after.value(P(pointer), 0.0) - before.value(P(pointer), 0.0)) / elapsed;
  };
  return {{"what",
           "hoverlinkd in-process against the real shim on a pty (unpaced), flying, "
           "mocap at 100 Hz unicast; serial counters over the window"},
          {"window_s", elapsed},
          {"mode", after.value(P("/mode"), std::string("?"))},
          {"uplink_bytes_per_s", rate("/serial/bytes_out")},
          {"downlink_bytes_per_s", rate("/serial/bytes_in")},
          {"uplink_frames_per_s", rate("/serial/frames_out")},
          {"commands_per_s", rate("/link/commands_sent")},
          {"telemetry_per_s", rate("/link/telemetry_received")},
          {"steps_per_s", rate("/daemon/steps")}};
}

}  // namespace
}  // namespace hoverlink::bench

int main(int argc, char** argv) {
  using namespace hoverlink;
  using namespace hoverlink::bench;
  CLI::App app{
      "hoverlink-bench-link-budget: bytes per second each way at a config's rates, "
      "frame wire times, MAVLink's equivalents, a measured flight (docs/BENCHMARKS.md)"};
  std::string config_path = std::string(HOVERLINK_SOURCE_DIR) + "/config/lab.json";
  std::string out_path;
  double fly_s = 10.0;
  app.add_option("--config", config_path, "daemon config whose rates are used")
      ->capture_default_str();
  app.add_option("--fly-s", fly_s, "measured flight window, s (0: no flight)")
      ->check(CLI::Range(0.0, 600.0))
      ->capture_default_str();
  app.add_option("--out", out_path, "JSON results file")->required();
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::warn);

  try {
    nlohmann::json document = app::load_config_document(config_path);
    // The key is not needed for sizes or rates (the MAC is 4 bytes whatever the key), and a lab
    // config names a key file that is on the lab's PC only.
    document["link"]["auth"] = "insecure-no-key";
    document["link"].erase("key_file");
    const app::DaemonConfig config = app::parse_daemon_config(document);

    Rates rates{};
    rates.baud = config.link.serial.baud;
    rates.line_bytes_per_s = rates.baud / link::kBitsPerByte8N1;
    rates.command_hz = 1.0 / config.flight.control.period_s;
    rates.heartbeat_hz_idle = 1.0 / config.link.ground.heartbeat_period_s;
    rates.telemetry_hz = config.flight.onboard.telemetry_rate_hz;
    rates.telemetry_max_hz = hl_param_info_of(HL_P_TELEMETRY_RATE_HZ)->max;
    rates.hello_hz_session = 1000.0 / HL_SHIM_HELLO_PERIOD_SESSION_MS;
    rates.hello_hz_no_session = 1000.0 / HL_SHIM_HELLO_PERIOD_NO_SESSION_MS;
    // Heartbeats go out only when no frame went up for heartbeat_period_s (GroundLink::poll).
    const bool heartbeats_while_flying =
        config.flight.control.period_s >= config.link.ground.heartbeat_period_s;

    const FrameSizes frames = measure_frames();
    nlohmann::json results = {
        {"benchmark", "link budget"},
        {"config", config_path},
        {"baud", rates.baud},
        {"line_bytes_per_s", rates.line_bytes_per_s},
        {"rates_hz",
         {{"command", rates.command_hz},
          {"telemetry", rates.telemetry_hz},
          {"telemetry_max", rates.telemetry_max_hz},
          {"heartbeat_when_idle", rates.heartbeat_hz_idle},
          {"heartbeats_while_flying", heartbeats_while_flying},
          {"hello_in_session", rates.hello_hz_session},
          {"hello_no_session", rates.hello_hz_no_session}}},
        {"frame_bytes", frames.bytes},
        {"frame_bytes_source", "encoded by the protocol library (hoverlink::protocol::Endpoint)"},
        {"wire_times", wire_times(frames, rates)},
        {"hoverlink", hoverlink_budget(frames, rates)},
        {"mavlink2", mavlink_budget(rates)}};
    if (fly_s > 0) {
      std::cerr << fmt::format("link budget: flying {} s at T = {} s to measure the counters\n",
                               fly_s, config.flight.control.period_s);
      results["measured_flight"] = measure_flight(document, config.flight.control.period_s, fly_s);
    }
    std::ofstream out(out_path);
    out << results.dump(2) << "\n";
    if (!out) {
      std::cerr << "hoverlink-bench-link-budget: cannot write " << out_path << "\n";
      return 1;
    }
    const auto& up = results["hoverlink"]["flying"][0];
    const auto& down = results["hoverlink"]["flying"][1];
    std::cerr << fmt::format(
        "link budget: flying uplink {:.0f} B/s ({:.1f} %), downlink {:.0f} B/s "
        "({:.1f} %) of {:.0f} B/s\n",
        up["bytes_per_s"].get<double>(), 100 * up["line_fraction"].get<double>(),
        down["bytes_per_s"].get<double>(), 100 * down["line_fraction"].get<double>(),
        rates.line_bytes_per_s);
  } catch (const std::exception& e) {
    std::cerr << "hoverlink-bench-link-budget: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
