// hoverlink-bench-latency: the end-to-end latency of hoverlinkd (docs/BENCHMARKS.md), run by
// scripts/bench-latency. For each mocap rate, in the same run and on the same machine:
//
//   daemon: NatNet datagram sent (sender's steady clock, just before sendto) -> the NatNet
//           client's read -> estimator -> GroundCore::step -> GroundLink COMMAND (MAC, CRC,
//           COBS) -> SerialPort::write_frame's write(2) returned -> the COMMAND's first byte
//           read on the far end of the pty (a thread blocked in read(2) on the master);
//   floor:  the same datagrams' twins -> FloorForwarder: recvmsg(2), one write(2) of a frame
//           of the same size to its own pty -> first byte read on its master.
//
// The daemon is in session with the real shim, armed and flying. Its control period is the
// shortest whole multiple of the mocap period at which its COMMANDs fit the line (the path of a
// step does not depend on T; the lab's 50 ms would make 10,000 steps take 500 s): at 100 Hz
// every datagram starts a step (T = 10 ms, 1,800 B/s); at 360 Hz every second one does
// (T = 5.6 ms, 3,240 B/s), because 360 COMMANDs a second are 6,480 B/s, more than 38,400 baud
// carries, and the daemon then (rightly) never finds room for the PARAMS upload. The pty is raw
// and not paced. Percentiles are nearest-rank over every step of every round (each round a
// fresh daemon and vehicle), with the spread of the rounds beside them.
#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <unordered_map>
#include <vector>

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "flight_rig.hpp"
#include "link/line_budget.hpp"
#include "percentiles.hpp"

namespace hoverlink::bench {
namespace {

// The goal for the daemon against the floor (docs/BENCHMARKS.md).
constexpr double kGoalRatioToFloor = 2.0;
constexpr double kGoalP99Us = 200.0;
// Setup before the measured window: handshake, PARAMS, arming and take-off take a few seconds;
// the sender's buffers are sized for this much besides the window.
constexpr double kSetupAllowanceS = 30.0;
// The window may take this many times its nominal length (late wake-ups skip datagrams).
constexpr double kWindowSlack = 3.0;

struct Spans {
  std::vector<double> sent_to_written, sent_to_first_byte, received_to_written,
      written_to_first_byte, sent_to_kernel_rx;
  void append(const Spans& o) {
    for (auto [to, from] : {std::pair{&sent_to_written, &o.sent_to_written},
                            std::pair{&sent_to_first_byte, &o.sent_to_first_byte},
                            std::pair{&received_to_written, &o.received_to_written},
                            std::pair{&written_to_first_byte, &o.written_to_first_byte},
                            std::pair{&sent_to_kernel_rx, &o.sent_to_kernel_rx}}) {
      to->insert(to->end(), from->begin(), from->end());
    }
  }
  [[nodiscard]] nlohmann::json json() const {
    nlohmann::json j = {{"sent_to_written_us", to_json(summarize(sent_to_written))},
                        {"sent_to_first_byte_us", to_json(summarize(sent_to_first_byte))},
                        {"received_to_written_us", to_json(summarize(received_to_written))},
                        {"written_to_first_byte_us", to_json(summarize(written_to_first_byte))}};
    if (!sent_to_kernel_rx.empty()) {
      j["sent_to_kernel_rx_us"] = to_json(summarize(sent_to_kernel_rx));
    }
    return j;
  }
};

struct Round {
  Spans daemon, floor;
  nlohmann::json counters;
};

using FirstBytes = std::unordered_map<std::string, Clock::time_point>;

FirstBytes index_frames(std::vector<PtyFarEnd::Frame> frames) {
  FirstBytes index;
  index.reserve(frames.size());
  for (auto& f : frames) {
    index.emplace(std::move(f.bytes), f.first_byte);
  }
  return index;
}

std::array<double, 3> load_average() {
  std::array<double, 3> load{};
  std::ifstream in("/proc/loadavg");
  in >> load[0] >> load[1] >> load[2];
  return load;
}

constexpr double kCommandBytes =
    static_cast<double>(protocol::wire_size(protocol::MessageType::command));

// Mocap periods per control period: the fewest at which a COMMAND per step fits the line.
int samples_per_step(double rate_hz, unsigned baud) {
  const double line = baud / link::kBitsPerByte8N1;
  return static_cast<int>(std::ceil(kCommandBytes * rate_hz / line - 1e-9));
}

Round run_round(double rate_hz, unsigned baud, std::size_t steps, double warmup_s) {
  const double period = samples_per_step(rate_hz, baud) / rate_hz;
  RigOptions options;
  options.control_period_s = period;
  options.mocap_period_s = 1.0 / rate_hz;
  options.baud = baud;
  options.with_floor = true;
  options.max_frames = static_cast<std::size_t>(
      std::ceil((kSetupAllowanceS + warmup_s + kWindowSlack * static_cast<double>(steps) * period) *
                rate_hz));
  FlightRig rig(options);
  rig.take_off();
  std::this_thread::sleep_for(std::chrono::duration<double>(warmup_s));

  // The window: the next `steps` COMMANDs traced from here on, and the floor's datagrams
  // received from the same moment.
  const auto status_before = rig.on_daemon([](app::Daemon& d) { return d.status(); });
  const auto window_start = Clock::now();
  const std::size_t first = rig.traced();
  const auto deadline =
      window_start +
      std::chrono::duration<double>(kWindowSlack * static_cast<double>(steps) * period + 10.0);
  while (rig.traced() < first + steps) {
    if (Clock::now() > deadline) {
      throw std::runtime_error(fmt::format(
          "only {} of {} steps traced at {} Hz within the window; is the machine overloaded?",
          rig.traced() - first, steps, rate_hz));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  // The floor's twin of the last datagram comes half a mocap period later.
  std::this_thread::sleep_for(std::chrono::duration<double>(2 * period + 0.05));
  const auto status_after = rig.on_daemon([](app::Daemon& d) { return d.status(); });
  rig.stop();

  Round round;
  std::size_t daemon_unmatched = 0, floor_unmatched = 0;
  const FirstBytes vehicle_bytes = index_frames(rig.vehicle_end().take_frames());
  for (std::size_t i = first; i < first + steps; ++i) {
    const CommandTrace& t = rig.traces()[i];
    const auto sent = rig.sender().daemon_sent(t.mocap_frame);
    const auto far = vehicle_bytes.find(t.frame());
    if (!sent || far == vehicle_bytes.end()) {
      ++daemon_unmatched;
      continue;
    }
    round.daemon.sent_to_written.push_back(microseconds(t.written - *sent));
    round.daemon.sent_to_first_byte.push_back(microseconds(far->second - *sent));
    round.daemon.received_to_written.push_back(microseconds(t.written - t.received));
    round.daemon.written_to_first_byte.push_back(microseconds(far->second - t.written));
  }
  const FirstBytes floor_bytes = index_frames(rig.floor_end()->take_frames());
  std::size_t floor_steps = 0;
  for (const auto& t : rig.forwarder()->traces()) {
    if (t.received < window_start || floor_steps == steps) {
      continue;
    }
    ++floor_steps;
    const auto sent = rig.sender().floor_sent(t.frame);
    const auto far = floor_bytes.find(t.bytes);
    if (!sent || far == floor_bytes.end()) {
      ++floor_unmatched;
      continue;
    }
    round.floor.sent_to_written.push_back(microseconds(t.written - *sent));
    round.floor.sent_to_first_byte.push_back(microseconds(far->second - *sent));
    round.floor.received_to_written.push_back(microseconds(t.written - t.received));
    round.floor.written_to_first_byte.push_back(microseconds(far->second - t.written));
    round.floor.sent_to_kernel_rx.push_back(microseconds(t.kernel_rx - *sent));
  }

  const auto delta = [&](const nlohmann::json::json_pointer& p) {
    return status_after.value(p, 0.0) - status_before.value(p, 0.0);
  };
  using P = nlohmann::json::json_pointer;
  const double steps_run = delta(P("/daemon/steps"));
  round.counters = {{"daemon_steps", steps_run},
                    {"daemon_steps_started_by_a_sample", static_cast<double>(steps)},
                    {"daemon_unmatched_at_far_end", daemon_unmatched},
                    {"floor_datagrams", floor_steps},
                    {"floor_unmatched_at_far_end", floor_unmatched},
                    {"sender_errors", rig.sender().send_errors()},
                    {"serial_short_writes", delta(P("/serial/short_writes"))},
                    {"natnet_frames_missed", delta(P("/mocap/client/frames_missed"))},
                    {"natnet_parse_errors", delta(P("/mocap/client/parse_errors"))},
                    {"mode_at_end", status_after.value(P("/mode"), std::string("?"))}};
  return round;
}

nlohmann::json spread(const std::vector<Round>& rounds, Spans Round::*side) {
  // Median, min and max over the rounds of each round's p50, p99 and p99.9.
  nlohmann::json out;
  for (const auto& [name, pick] :
       {std::pair{"sent_to_written_us", &Spans::sent_to_written},
        std::pair{"sent_to_first_byte_us", &Spans::sent_to_first_byte}}) {
    for (const auto& [stat, p] :
         {std::pair{"p50", 0.5}, std::pair{"p99", 0.99}, std::pair{"p99.9", 0.999}}) {
      std::vector<double> values;
      for (const auto& r : rounds) {
        auto v = (r.*side).*pick;
        std::sort(v.begin(), v.end());
        values.push_back(nearest_rank(v, p));
      }
      std::sort(values.begin(), values.end());
      out[name][stat] = {
          {"median", nearest_rank(values, 0.5)}, {"min", values.front()}, {"max", values.back()}};
    }
  }
  return out;
}

}  // namespace
}  // namespace hoverlink::bench

int main(int argc, char** argv) {
  using namespace hoverlink::bench;
  CLI::App app{
      "hoverlink-bench-latency: NatNet datagram -> COMMAND write and first byte on the "
      "pty, hoverlinkd against a minimal forwarder (docs/BENCHMARKS.md)"};
  std::vector<double> rates{100.0, 360.0};
  std::size_t steps = 10000;
  std::size_t rounds = 3;
  double warmup_s = 1.0;
  unsigned baud = 38400;  // config/lab.json's link.serial.baud
  std::string out_path;
  app.add_option("--rates", rates, "mocap rates, Hz (the control period is one mocap period)")
      ->delimiter(',')
      ->check(CLI::Range(20.0, 1000.0))
      ->capture_default_str();
  app.add_option("--steps", steps, "control steps measured per rate, over all rounds")
      ->check(CLI::Range(100, 1000000))
      ->capture_default_str();
  app.add_option("--rounds", rounds, "fresh daemon and vehicle per rate and round")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  app.add_option("--warmup-s", warmup_s, "flying before the window opens, s")
      ->check(CLI::Range(0.0, 60.0))
      ->capture_default_str();
  app.add_option("--baud", baud, "the line the COMMANDs must fit (the daemon's serial.baud)")
      ->check(CLI::Range(1200U, 4000000U))
      ->capture_default_str();
  app.add_option("--out", out_path, "JSON results file")->required();
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::warn);

  const std::size_t per_round = (steps + rounds - 1) / rounds;
  nlohmann::json results = {
      {"benchmark", "end-to-end latency: NatNet datagram to COMMAND"},
      {"clock", "std::chrono::steady_clock (CLOCK_MONOTONIC), one clock for every timestamp"},
      {"arrival",
       "the sender's clock just before sendto(2) (not the kernel's receive stamp); "
       "the floor's sent_to_kernel_rx_us shows what the loopback transfer adds"},
      {"written", "write(2) of the COMMAND (floor: of its frame) returned"},
      {"first_byte",
       "read(2) on the pty master returned with the frame's first byte (a thread "
       "blocked in read)"},
      {"pty", "raw, not paced at the baud rate (a pty does not pace bytes)"},
      {"transport", "NatNet 4.1 unicast on 127.0.0.1"},
      {"control_period",
       "the shortest whole multiple of the mocap period at which a COMMAND "
       "per step fits the line; the datagram after each boundary starts the step"},
      {"percentiles", "nearest rank over all steps of all rounds"},
      {"steps_per_rate", per_round * rounds},
      {"rounds", rounds},
      {"warmup_s", warmup_s}};
  const auto load_before = load_average();
  std::map<double, std::vector<Round>> by_rate;
  try {
    for (std::size_t r = 0; r < rounds; ++r) {
      for (const double rate : rates) {
        std::cerr << fmt::format("latency: round {}/{}, {:.0f} Hz, {} steps\n", r + 1, rounds, rate,
                                 per_round);
        by_rate[rate].push_back(run_round(rate, baud, per_round, warmup_s));
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "hoverlink-bench-latency: " << e.what() << "\n";
    return 1;
  }
  results["load_average_before"] = load_before;
  results["load_average_after"] = load_average();

  nlohmann::json runs = nlohmann::json::array();
  for (const auto& [rate, list] : by_rate) {
    Spans daemon, floor;
    nlohmann::json counters = nlohmann::json::array();
    for (const auto& round : list) {
      daemon.append(round.daemon);
      floor.append(round.floor);
      counters.push_back(round.counters);
    }
    const auto d = summarize(daemon.sent_to_written), f = summarize(floor.sent_to_written);
    const auto db = summarize(daemon.sent_to_first_byte), fb = summarize(floor.sent_to_first_byte);
    const double line = baud / hoverlink::link::kBitsPerByte8N1;
    const int per_step = samples_per_step(rate, baud);
    const double steps_hz = rate / per_step;
    nlohmann::json run = {
        {"rate_hz", rate},
        {"control_period_s", per_step / rate},
        {"datagrams_per_step", per_step},
        {"daemon", daemon.json()},
        {"floor", floor.json()},
        {"rounds",
         {{"daemon", spread(list, &Round::daemon)}, {"floor", spread(list, &Round::floor)}}},
        {"p99_ratio_to_floor", {{"written", d.p99 / f.p99}, {"first_byte", db.p99 / fb.p99}}},
        {"goal",
         {{"rule", fmt::format("p99 within {}x of the floor and under {} us", kGoalRatioToFloor,
                               kGoalP99Us)},
          {"max_ratio_to_floor", kGoalRatioToFloor},
          {"max_p99_us", kGoalP99Us},
          {"written", d.p99 <= kGoalRatioToFloor * f.p99 && d.p99 < kGoalP99Us},
          {"first_byte", db.p99 <= kGoalRatioToFloor * fb.p99 && db.p99 < kGoalP99Us}}},
        {"line",
         {{"baud", baud},
          {"line_bytes_per_s", line},
          {"command_wire_bytes", kCommandBytes},
          {"commands_per_s", steps_hz},
          {"bytes_per_s", kCommandBytes * steps_hz},
          {"line_fraction", kCommandBytes * steps_hz / line},
          {"one_command_per_datagram_bytes_per_s", kCommandBytes * rate},
          {"one_command_per_datagram_fits", kCommandBytes * rate <= line}}},
        {"counters", counters}};
    runs.push_back(run);
    std::cerr << fmt::format(
        "latency {:.0f} Hz: daemon sent->written p50 {:.1f} p99 {:.1f} p99.9 {:.1f} max {:.1f} us; "
        "floor p50 {:.1f} p99 {:.1f} p99.9 {:.1f} max {:.1f} us\n",
        rate, d.p50, d.p99, d.p999, d.max, f.p50, f.p99, f.p999, f.max);
    std::cerr << fmt::format(
        "latency {:.0f} Hz: daemon sent->first byte p50 {:.1f} p99 {:.1f} p99.9 {:.1f} max {:.1f} "
        "us; floor p50 {:.1f} p99 {:.1f} p99.9 {:.1f} max {:.1f} us\n",
        rate, db.p50, db.p99, db.p999, db.max, fb.p50, fb.p99, fb.p999, fb.max);
  }
  results["runs"] = runs;
  std::ofstream out(out_path);
  out << results.dump(2) << "\n";
  if (!out) {
    std::cerr << "hoverlink-bench-latency: cannot write " << out_path << "\n";
    return 1;
  }
  return 0;
}
