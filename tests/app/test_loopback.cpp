// Loopback flights: hoverlinkd against `hoverlink-sim loopback` (real UDP on 127.0.0.1, a real
// pty paced at 38,400 baud, the real shim in the simulated vehicle), driven through the
// operator socket as a person would, judged from the daemon's flight log.
//
//   - a hover of at least 20 s at 0.3 m, then SIGTERM: landing, disarm, exit 0, log complete
//   - a 1 s mocap dropout: hold, then the vehicle's failsafe lands it
//   - the radio link cut: the vehicle's failsafe lands it, the daemon follows when it is back
//   - the serial pty closed and reopened (a relay owned by the test between the daemon's pty
//     and the simulator's): the daemon reopens it and keeps flying
//
// Every wait is on an event (a status, a log row, an exit) with a timeout that bounds a failure.
#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <termios.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <limits>
#include <map>
#include <thread>

#include <gtest/gtest.h>

#include "app/operator_server.hpp"
#include "child_process.hpp"
#include "fake_vehicle.hpp"
#include "ground/ground_core.hpp"

namespace hoverlink::app {
namespace {

using namespace std::chrono_literals;
using testing::ChildProcess;
using testing::TempDir;

const std::string kHoverlinkd = HOVERLINKD_PATH;
const std::string kSim = HOVERLINK_SIM_PATH;
const std::string kConfigDir = std::string(HOVERLINK_SOURCE_DIR) + "/config";
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The daemon's flight log, read back.
struct FlightLogData {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  std::size_t incomplete_rows = 0;  // rows without one field per column
  nlohmann::json sidecar;

  [[nodiscard]] std::size_t index(const std::string& name) const {
    for (std::size_t i = 0; i < columns.size(); ++i) {
      if (columns[i] == name) return i;
    }
    throw std::runtime_error("no column " + name);
  }
  [[nodiscard]] double at(std::size_t row, const std::string& name) const {
    return rows[row][index(name)];
  }
};

FlightLogData read_log(const std::string& directory) {
  FlightLogData log;
  std::ifstream csv(directory + "/latest.csv");
  std::string line;
  std::getline(csv, line);
  for (std::size_t start = 0;;) {
    const auto comma = line.find(',', start);
    log.columns.push_back(line.substr(start, comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  while (std::getline(csv, line)) {
    std::vector<double> row;
    std::size_t start = 0;
    for (;;) {
      const auto comma = line.find(',', start);
      const std::string field = line.substr(start, comma - start);
      row.push_back(field.empty() ? kNaN : std::stod(field));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    if (row.size() != log.columns.size()) {
      ++log.incomplete_rows;
      continue;
    }
    log.rows.push_back(std::move(row));
  }
  std::ifstream sidecar(directory + "/latest.json");
  log.sidecar = nlohmann::json::parse(sidecar);
  return log;
}

double mode_code(ground::Mode m) {
  return static_cast<double>(m);
}

class Loopback : public ::testing::Test {
 protected:
  Loopback() : dir_("hoverlink-loop") {
    testing::write_key_file(dir_.file("link.key"), testing::kShellTestKey);
    config_ = {{"include", {kConfigDir + "/loopback.json"}},
               {"link", {{"key_file", dir_.file("link.key")}}},
               {"operator", {{"socket", dir_.file("run/hoverlink.sock")}}},
               {"recorder", {{"directory", dir_.file("logs")}}},
               {"logging", {{"level", "info"}, {"status_line", "off"}}}};
  }

 public:
  ~Loopback() override {
    if (HasFailure() && daemon_) {
      std::cerr << "---- daemon output ----\n" << daemon_->output() << "\n";
    }
  }

 protected:
  // hoverlinkd loopback with this scenario (the simulator started by the daemon).
  void start_loopback(const nlohmann::json& scenario) {
    testing::write_json(dir_.file("daemon.json"), config_);
    testing::write_json(dir_.file("scenario.json"), scenario);
    daemon_ = std::make_unique<ChildProcess>(
        std::vector<std::string>{kHoverlinkd, "loopback", "--config", dir_.file("daemon.json"),
                                 "--scenario", dir_.file("scenario.json"), "--sim", kSim},
        dir_.file("daemon.out"));
    ASSERT_TRUE(testing::wait_for([&] { return status().value("ok", false); }, 20s))
        << daemon_->output();
  }

  nlohmann::json status() {
    try {
      return operator_request(dir_.file("run/hoverlink.sock"), {{"cmd", "status"}});
    } catch (const std::exception&) {
      return {{"ok", false}};
    }
  }
  nlohmann::json command(const std::string& cmd) {
    return operator_request(dir_.file("run/hoverlink.sock"), {{"cmd", cmd}});
  }
  bool wait_status(const std::function<bool(const nlohmann::json&)>& pred,
                   std::chrono::milliseconds timeout) {
    return testing::wait_for(
        [&] {
          const auto s = status();
          return s.value("ok", false) && pred(s);
        },
        timeout);
  }

  // Ready, arm, take off; returns when the reference reaches the hover phase.
  void take_off() {
    ASSERT_TRUE(wait_status(
        [](const nlohmann::json& s) {
          return s["link"]["alive"].get<bool>() && s["link"]["params_applied"].get<bool>() &&
                 s["mocap"]["valid"].get<bool>();
        },
        15s))
        << status().dump(2);
    auto reply = command("arm");
    ASSERT_TRUE(reply["ok"].get<bool>()) << reply.dump();
    ASSERT_TRUE(wait_status([](const nlohmann::json& s) { return s["mode"] == "armed"; }, 5s));
    reply = command("takeoff");
    ASSERT_TRUE(reply["ok"].get<bool>()) << reply.dump();
    ASSERT_TRUE(wait_status(
        [](const nlohmann::json& s) { return s["mode"] == "flying" && s["phase"] == "hover"; },
        10s))
        << status().dump(2);
  }

  double uptime() { return status()["daemon"].value("uptime_s", 0.0); }

  // Waits (up to 20 s) for the daemon to report the vehicle landed or disarmed.
  void wait_until_on_the_ground() {
    ASSERT_TRUE(wait_status(
        [](const nlohmann::json& s) { return s["mode"] == "landed" || s["mode"] == "disarmed"; },
        20s))
        << status().dump(2);
  }

  void stop_with_sigterm(std::chrono::milliseconds timeout = 30s) {
    daemon_->signal(SIGTERM);
    const auto code = daemon_->wait_exit(timeout);
    ASSERT_TRUE(code.has_value()) << "no exit";
    EXPECT_EQ(*code, 0);
  }

  TempDir dir_;
  nlohmann::json config_;
  std::unique_ptr<ChildProcess> daemon_;
};

// Faults start at this simulation time: late enough that the vehicle has taken off by then even
// on a loaded machine under the sanitizers (start-up to hover takes 2-4 s there), which each
// test checks rather than assumes.
constexpr double kFaultStartS = 10.0;

// Fails the test, saying why, if the flight reached its hover after the fault began.
void expect_airborne_before_the_fault(double uptime_s) {
  ASSERT_LT(uptime_s, kFaultStartS - 1.0)
      << "the vehicle reached its hover " << uptime_s
      << " s after start, too close to the fault at " << kFaultStartS
      << " s: this machine is too slow for the real-time loopback tests";
}

nlohmann::json calm_scenario(const nlohmann::json& faults = nlohmann::json::object(),
                             const nlohmann::json& safety = nullptr) {
  nlohmann::json s = {{"scenario", {{"duration_s", 600}, {"seed", 3}, {"faults", faults}}},
                      {"sim", {{"wind", {{"crosswind", {{"enabled", false}}}}}}}};
  if (!safety.is_null()) s["safety"] = safety;
  return s;
}

TEST_F(Loopback, HoversTwentySecondsAtThirtyCentimetresThenSigtermLandsAndExitsClean) {
  start_loopback(calm_scenario());
  ASSERT_NO_FATAL_FAILURE(take_off());
  // The judged hover starts when the height loop has settled and lasts 20 s. With the shipped
  // tuning (config/control.json) the height integrator winds up during the climb (the vehicle
  // sags to about 0.15 m at the end of the take-off ramp) and then bleeds off: about 20 s
  // until |z - 0.3| stays within 3 cm, in batch mode as in loopback (measured 2026-12:
  // max |e| 43 mm over [6 s, 26 s] after the ramp, 12-14 mm over [22 s, 42 s]).
  constexpr double kSettleS = 20.0, kHoverS = 20.0;
  const double hover_from = uptime() + kSettleS;
  ASSERT_TRUE(testing::wait_for([&] { return uptime() >= hover_from + kHoverS; }, 60s));
  ASSERT_EQ(status()["mode"], "flying");
  stop_with_sigterm();

  const auto log = read_log(dir_.file("logs"));
  EXPECT_EQ(log.incomplete_rows, 0U);
  EXPECT_EQ(log.sidecar["rows"].get<std::size_t>(), log.rows.size());
  EXPECT_EQ(log.sidecar["summary"]["exit_code"], 0);
  EXPECT_NE(log.sidecar["summary"]["end_reason"].get<std::string>().find("disarmed"),
            std::string::npos);
  double sum = 0, sum2 = 0, worst = 0, age_max = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < log.rows.size(); ++i) {
    const double t = log.at(i, "t_s");
    if (t < hover_from || t > hover_from + kHoverS) continue;
    ASSERT_EQ(log.at(i, "mode"), mode_code(ground::Mode::flying)) << "t " << t;
    const double e = log.at(i, "z_m") - 0.3;
    sum += e;
    sum2 += e * e;
    worst = std::max(worst, std::abs(e));
    age_max = std::max(age_max, log.at(i, "state_age_s"));
    ++n;
  }
  ASSERT_GE(n, 390U);  // 20 s of 50 ms steps, a few lost to scheduling at most
  const double mean = sum / static_cast<double>(n);
  const double rms = std::sqrt(sum2 / static_cast<double>(n));
  std::cout << "hover " << kHoverS << " s: z error mean " << mean * 1e3 << " mm, rms " << rms * 1e3
            << " mm, max " << worst * 1e3 << " mm; state age max " << age_max * 1e3
            << " ms; rtt mean " << log.sidecar["summary"]["rtt_ms"]["mean"] << " ms\n";
  EXPECT_LT(std::abs(mean), 0.01);
  EXPECT_LT(rms, 0.03);
  EXPECT_LT(worst, 0.03);
  EXPECT_LT(age_max, 0.05);  // the state is fresh at every step: never a period old
  // After SIGTERM the vehicle landed and was disarmed: the last rows are on the ground.
  const std::size_t last = log.rows.size() - 1;
  EXPECT_EQ(log.at(last, "mode"), mode_code(ground::Mode::disarmed));
  EXPECT_LT(log.at(last, "z_m"), 0.05);
}

TEST_F(Loopback, OneSecondMocapDropoutHoldsThenTheVehicleLands) {
  // Motive is silent for 1 s of the simulation; hold for 0.5 s, then stop commanding.
  start_loopback(calm_scenario(
      {{"mocap_dropouts", {{{"start_s", kFaultStartS}, {"end_s", kFaultStartS + 1.0}}}}},
      {{"mocap_timeout_s", 0.2}, {"mocap_hold_s", 0.5}}));
  ASSERT_NO_FATAL_FAILURE(take_off());
  ASSERT_NO_FATAL_FAILURE(expect_airborne_before_the_fault(uptime()));
  ASSERT_NO_FATAL_FAILURE(wait_until_on_the_ground());
  stop_with_sigterm();
  const auto log = read_log(dir_.file("logs"));
  // The sequence, in order: flying, hold (mocap lost), failsafe landing, landed.
  std::vector<double> modes;
  for (std::size_t i = 0; i < log.rows.size(); ++i) {
    const double m = log.at(i, "mode");
    if (modes.empty() || modes.back() != m) modes.push_back(m);
  }
  const std::vector<double> expected = {
      mode_code(ground::Mode::flying), mode_code(ground::Mode::mocap_hold),
      mode_code(ground::Mode::failsafe_landing), mode_code(ground::Mode::landed)};
  auto it = modes.begin();
  for (const double m : expected) {
    it = std::find(it, modes.end(), m);
    ASSERT_NE(it, modes.end()) << "mode " << m << " missing from the sequence";
  }
  // On the ground at the end, as mocap (back since 6 s) sees it.
  EXPECT_LT(log.at(log.rows.size() - 1, "z_m"), 0.05);
}

TEST_F(Loopback, LinkCutLandsByTheVehiclesFailsafe) {
  // Both directions cut for 4 s: the shim stops hearing COMMANDs, levels, descends at 0.3 m/s
  // and lands; the daemon learns it when the link is back.
  start_loopback(
      calm_scenario({{"link_cuts", {{{"start_s", kFaultStartS}, {"end_s", kFaultStartS + 4.0}}}}}));
  ASSERT_NO_FATAL_FAILURE(take_off());
  ASSERT_NO_FATAL_FAILURE(expect_airborne_before_the_fault(uptime()));
  ASSERT_NO_FATAL_FAILURE(wait_until_on_the_ground());
  stop_with_sigterm();
  const auto log = read_log(dir_.file("logs"));
  // While the link was down (no downlink for downlink_timeout_s), mocap saw the vehicle come
  // down to the floor under its own failsafe, with no help from the ground.
  double lowest_while_down = 1.0;
  bool saw_down = false;
  for (std::size_t i = 0; i < log.rows.size(); ++i) {
    if (log.at(i, "link_alive") == 0.0 && log.at(i, "t_s") > 2.0) {
      saw_down = true;
      lowest_while_down = std::min(lowest_while_down, log.at(i, "z_m"));
    }
  }
  EXPECT_TRUE(saw_down);
  EXPECT_LT(lowest_while_down, 0.05);
  // And after it: the vehicle says LANDED (motors off until re-armed), the ground follows.
  bool vehicle_landed = false;
  for (std::size_t i = 0; i < log.rows.size(); ++i) {
    vehicle_landed =
        vehicle_landed || log.at(i, "vehicle_state") == static_cast<double>(HL_SHIM_LANDED);
  }
  EXPECT_TRUE(vehicle_landed);
}

// Bytes between the daemon's pty (owned by the test, published at `daemon_link`) and the
// simulator's pty, in a thread. reopen() closes the daemon's pty and makes a new one under the
// same name, as an unplugged and replugged USB adapter would look.
class PtyRelay {
 public:
  PtyRelay(std::string daemon_link, const std::string& sim_pty)
      : daemon_link_(std::move(daemon_link)) {
    sim_fd_ = ::open(sim_pty.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (sim_fd_ < 0) throw std::runtime_error("cannot open the simulator's pty " + sim_pty);
    termios t{};
    ::tcgetattr(sim_fd_, &t);
    ::cfmakeraw(&t);
    ::tcsetattr(sim_fd_, TCSANOW, &t);
    daemon_side_ = std::make_unique<testing::RawPty>(daemon_link_);
    thread_ = std::thread([this] { run(); });
  }
  ~PtyRelay() {
    stop_ = true;
    thread_.join();
    ::close(sim_fd_);
  }
  void reopen() {
    reopen_requested_ = true;
    while (reopen_requested_) std::this_thread::sleep_for(1ms);  // done by the relay thread
  }
  std::atomic<std::uint64_t> reopens{0};

 private:
  // Copies what `from` has to `to`, all of it: a pty takes a short write when its buffer is full.
  void forward(int from, int to) {
    std::uint8_t buffer[1024];
    const ssize_t n = ::read(from, buffer, sizeof buffer);
    for (ssize_t done = 0; done < n && !stop_;) {
      const ssize_t w = ::write(to, buffer + done, static_cast<std::size_t>(n - done));
      if (w < 0 && errno != EAGAIN && errno != EINTR) {
        return;  // the far end went away (a reopen): what it had not read is lost with it
      }
      if (w < 0) {
        pollfd out{to, POLLOUT, 0};
        (void)::poll(&out, 1, 5);
        continue;
      }
      done += w;
    }
  }

  void run() {
    while (!stop_) {
      if (reopen_requested_) {
        daemon_side_.reset();  // the daemon's reads fail now
        daemon_side_ = std::make_unique<testing::RawPty>(daemon_link_);
        ++reopens;
        reopen_requested_ = false;
      }
      pollfd fds[2] = {{sim_fd_, POLLIN, 0}, {daemon_side_->master(), POLLIN, 0}};
      if (::poll(fds, 2, 5) <= 0) continue;
      if (fds[0].revents & POLLIN) {
        forward(sim_fd_, daemon_side_->master());
      }
      if (fds[1].revents & POLLIN) {
        forward(daemon_side_->master(), sim_fd_);
      }
    }
  }

  std::string daemon_link_;
  int sim_fd_ = -1;
  std::unique_ptr<testing::RawPty> daemon_side_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> reopen_requested_{false};
  std::thread thread_;
};

TEST_F(Loopback, SerialPtyClosedAndReopenedIsRecoveredInFlight) {
  // The simulator by hand, the daemon on a pty of the test's, bytes relayed between them.
  testing::write_json(dir_.file("scenario.json"), calm_scenario());
  ChildProcess sim(
      {kSim, "loopback", "--pty", dir_.file("sim-pty"), "--natnet-port", "0", "--unicast",
       "--key-file", dir_.file("link.key"), "--scenario", dir_.file("scenario.json")},
      dir_.file("sim.out"), /*pipe_stdout=*/true);
  std::optional<std::string> ready;
  while ((ready = sim.read_line(20s)) && ready->rfind("ready ", 0) != 0) {
  }
  ASSERT_TRUE(ready) << sim.output();
  const auto port = ready->substr(ready->rfind(':') + 1);
  PtyRelay relay(dir_.file("xbee"), dir_.file("sim-pty"));
  config_["link"]["serial"] = {
      {"device", dir_.file("xbee")}, {"reopen_initial_ms", 20}, {"reopen_max_ms", 200}};
  config_["mocap"] = {{"command_port", std::stoi(port)}};
  testing::write_json(dir_.file("daemon.json"), config_);
  daemon_ = std::make_unique<ChildProcess>(
      std::vector<std::string>{kHoverlinkd, "run", "--config", dir_.file("daemon.json")},
      dir_.file("daemon.out"));
  ASSERT_TRUE(testing::wait_for([&] { return status().value("ok", false); }, 20s))
      << daemon_->output();
  ASSERT_NO_FATAL_FAILURE(take_off());
  ASSERT_TRUE(testing::wait_for([&] { return uptime() > 5.0; }, 10s));

  relay.reopen();
  ASSERT_TRUE(wait_status([](const nlohmann::json& s) { return s["serial"]["opens"] == 2; }, 5s))
      << status().dump(2);
  const auto s = status();
  EXPECT_EQ(s["serial"]["losses"], 1);
  EXPECT_TRUE(s["serial"]["open"].get<bool>());
  // Still flying on the same session: COMMANDs and TELEMETRY flow again, the vehicle never
  // went to its failsafe (the gap was far shorter than its 0.5 s link timeout).
  const auto telemetry = s["link"]["telemetry_received"].get<std::uint64_t>();
  ASSERT_TRUE(wait_status(
      [&](const nlohmann::json& x) {
        return x["link"]["telemetry_received"].get<std::uint64_t>() > telemetry + 20 &&
               x["link"]["alive"].get<bool>();
      },
      5s));
  const auto after = status();
  EXPECT_EQ(after["mode"], "flying");
  EXPECT_EQ(after["vehicle"]["state"], "FLYING");
  EXPECT_EQ(after["link"]["sessions"], 1);
  EXPECT_GT(after["state"]["position_m"][2].get<double>(), 0.1);  // in the air
  stop_with_sigterm();
  sim.signal(SIGTERM);
  EXPECT_EQ(sim.wait_exit(10s), 0);
  // From the log: never in the vehicle's failsafe, never out of flying until the SIGTERM's
  // landing.
  const auto log = read_log(dir_.file("logs"));
  bool airborne = false;
  for (std::size_t i = 0; i < log.rows.size(); ++i) {
    EXPECT_NE(log.at(i, "vehicle_state"), static_cast<double>(HL_SHIM_FAILSAFE)) << "row " << i;
    const double mode = log.at(i, "mode");
    airborne = airborne || mode == mode_code(ground::Mode::flying);
    if (airborne && mode != mode_code(ground::Mode::flying)) {
      EXPECT_TRUE(mode == mode_code(ground::Mode::landed) ||
                  mode == mode_code(ground::Mode::disarmed))
          << "row " << i << " mode " << mode;
    }
  }
}

}  // namespace
}  // namespace hoverlink::app
