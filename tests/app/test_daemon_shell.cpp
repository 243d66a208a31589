// The daemon's shell in-process, on one io_context with the real shim behind a pty and the
// Motive emulator on 127.0.0.1: handshake and parameter upload, the arming rules, KILL written
// at once, the shutdown sequence and a complete log, serial port loss and recovery, operator
// refusals, the status. Real time, real sockets and ptys: LABELS integration.
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <boost/asio/io_context.hpp>

#include "app/config.hpp"
#include "app/daemon.hpp"
#include "fake_vehicle.hpp"

namespace hoverlink::app {
namespace {

using namespace std::chrono_literals;
using testing::PtyVehicle;
using testing::TempDir;

class DaemonShell : public ::testing::Test {
 protected:
  DaemonShell() : dir_("hoverlink-shell") {
    testing::write_key_file(dir_.file("link.key"), testing::kShellTestKey);
    spdlog::set_level(spdlog::level::warn);
  }

  void start(const protocol::Key& vehicle_key = testing::kShellTestKey,
             const nlohmann::json& overrides = nlohmann::json::object()) {
    motive_ = testing::make_motive(io_);
    vehicle_ = std::make_unique<PtyVehicle>(io_, dir_.file("xbee"), vehicle_key);
    document_ = testing::shell_config(dir_, vehicle_->device(), motive_->command_port());
    testing::write_json(dir_.file("daemon.json"), document_);
    nlohmann::json merged = load_config_document(dir_.file("daemon.json"));
    merge_into(merged, overrides);
    DaemonOptions options;
    options.config_path = dir_.file("daemon.json");
    options.config_document = merged;
    options.handle_signals = false;
    daemon_ = std::make_unique<Daemon>(io_, parse_daemon_config(merged), options);
    daemon_->start();
  }

  // Runs the io_context until `done` holds; the timeout only bounds a failure.
  template <class Pred>
  bool run_until(Pred done, std::chrono::milliseconds timeout = 5000ms) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (!done()) {
      if (std::chrono::steady_clock::now() > deadline) {
        return false;
      }
      io_.run_for(2ms);
    }
    return true;
  }

  nlohmann::json op(const std::string& cmd) { return daemon_->handle_operator({{"cmd", cmd}}); }

  bool ready() {
    const auto s = daemon_->status();
    return s["link"]["alive"].get<bool>() && s["link"]["params_applied"].get<bool>() &&
           s["mocap"]["valid"].get<bool>();
  }

  void arm_and_wait() {
    ASSERT_TRUE(run_until([&] { return ready(); })) << daemon_->status().dump(2);
    const auto reply = op("arm");
    ASSERT_TRUE(reply["ok"].get<bool>()) << reply.dump();
    ASSERT_TRUE(run_until([&] { return daemon_->core().mode() == ground::Mode::armed; }))
        << daemon_->status().dump(2);
    ASSERT_EQ(vehicle_->shim().state, HL_SHIM_ARMED);
  }

  TempDir dir_;
  boost::asio::io_context io_;
  std::unique_ptr<natnet::Emulator> motive_;
  std::unique_ptr<PtyVehicle> vehicle_;
  nlohmann::json document_;
  std::unique_ptr<Daemon> daemon_;
};

TEST_F(DaemonShell, UploadsParamsAndArmsOnlyWithMocapLinkAndParams) {
  start();
  // Nothing heard yet: each missing condition is named.
  auto reply = op("arm");
  EXPECT_FALSE(reply["ok"].get<bool>());
  EXPECT_NE(reply["error"].get<std::string>().find("arm refused"), std::string::npos);

  ASSERT_TRUE(run_until([&] { return ready(); })) << daemon_->status().dump(2);
  const auto& health = daemon_->ground_link().health();
  EXPECT_EQ(health.sessions, 1U);
  EXPECT_TRUE(health.params.applied);
  EXPECT_EQ(vehicle_->shim().state, HL_SHIM_DISARMED);

  // Mocap goes away: arming is refused and says why.
  motive_->set_streaming(false);
  ASSERT_TRUE(run_until([&] { return !daemon_->status()["mocap"]["valid"].get<bool>(); }));
  reply = op("arm");
  EXPECT_FALSE(reply["ok"].get<bool>());
  EXPECT_NE(reply["error"].get<std::string>().find("no fresh mocap"), std::string::npos)
      << reply.dump();
  motive_->set_streaming(true);
  arm_and_wait();
}

TEST_F(DaemonShell, WrongKeyMeansNoSessionAndArmingSaysSo) {
  protocol::Key other = testing::kShellTestKey;
  other[0] ^= 0xFF;
  start(other);
  // Mocap comes, the HELLOs come but do not verify: no session.
  ASSERT_TRUE(run_until([&] {
    return daemon_->status()["mocap"]["valid"].get<bool>() &&
           daemon_->ground_link().health().ground_rx.auth_failures >= 2;
  })) << daemon_->status().dump(2);
  const auto reply = op("arm");
  EXPECT_FALSE(reply["ok"].get<bool>());
  EXPECT_NE(reply["error"].get<std::string>().find("no link session"), std::string::npos)
      << reply.dump();
  EXPECT_EQ(daemon_->ground_link().health().sessions, 0U);
}

TEST_F(DaemonShell, KillIsWrittenAtOnceNotAtTheNextStep) {
  start();
  arm_and_wait();
  ASSERT_TRUE(op("takeoff")["ok"].get<bool>());
  ASSERT_TRUE(run_until([&] { return vehicle_->shim().state == HL_SHIM_FLYING; }));
  // The COMMAND with KILL goes out inside the operator request, before any other handler
  // (a step, a tick) can run.
  const auto sent_before = daemon_->ground_link().health().commands_sent;
  const auto reply = op("kill");
  EXPECT_TRUE(reply["ok"].get<bool>()) << reply.dump();
  EXPECT_NE(reply["message"].get<std::string>().find("KILL sent"), std::string::npos);
  EXPECT_EQ(daemon_->ground_link().health().commands_sent, sent_before + 1);
  EXPECT_EQ(daemon_->core().mode(), ground::Mode::killed);
  ASSERT_TRUE(run_until([&] { return vehicle_->shim().kill_latched != 0; }));
  // Motors off; disarm clears it.
  EXPECT_TRUE(op("disarm")["ok"].get<bool>());
  ASSERT_TRUE(run_until([&] {
    return daemon_->ground_link().health().vehicle_state ==
               std::optional<std::uint8_t>(HL_SHIM_DISARMED) &&
           daemon_->core().mode() == ground::Mode::disarmed;
  })) << daemon_->status().dump(2);
}

TEST_F(DaemonShell, ShutdownDisarmsThenFinishesWithACompleteLog) {
  start();
  arm_and_wait();
  daemon_->request_shutdown("test");
  ASSERT_TRUE(run_until([&] { return daemon_->finished(); })) << daemon_->status().dump(2);
  EXPECT_EQ(daemon_->exit_code(), 0);
  ASSERT_TRUE(run_until([&] { return vehicle_->shim().state == HL_SHIM_DISARMED; }));
  // The log: a header, one row per step, the sidecar with the row count and the summary.
  const std::string csv = daemon_->log_path();
  std::ifstream in(csv);
  std::string line;
  std::size_t lines = 0;
  std::string last;
  while (std::getline(in, line)) {
    ++lines;
    last = line;
  }
  ASSERT_GE(lines, 2U);
  const auto columns = ground::GroundCore::log_columns().size();
  EXPECT_EQ(static_cast<std::size_t>(std::count(last.begin(), last.end(), ',')), columns - 1);
  std::ifstream sidecar_in(FlightLog::sidecar_path_for(csv));
  const auto sidecar = nlohmann::json::parse(sidecar_in);
  EXPECT_EQ(sidecar["rows"].get<std::size_t>(), lines - 1);
  EXPECT_EQ(sidecar["summary"]["exit_code"], 0);
  EXPECT_TRUE(sidecar["ground"].contains("gains"));
  EXPECT_TRUE(sidecar["ground"].contains("onboard_params"));
  EXPECT_EQ(sidecar["generator"], "hoverlinkd");
  EXPECT_EQ(sidecar["config"]["link"]["key_file"], dir_.file("link.key"));
  EXPECT_TRUE(sidecar.contains("version"));
  EXPECT_TRUE(sidecar.contains("start_time_utc"));
  // The operator socket is gone with the daemon.
  EXPECT_FALSE(std::filesystem::exists(dir_.file("run/hoverlink.sock")));
}

TEST_F(DaemonShell, SerialPortLossIsRecoveredOnTheSameSession) {
  start();
  ASSERT_TRUE(run_until([&] { return ready(); }));
  const auto commands = daemon_->ground_link().health().commands_sent;
  vehicle_->unplug();
  ASSERT_TRUE(run_until([&] { return !daemon_->serial().is_open(); }));
  vehicle_->plug_in();
  ASSERT_TRUE(run_until([&] { return daemon_->serial().is_open(); }));
  EXPECT_EQ(daemon_->serial().stats().opens, 2U);
  EXPECT_EQ(daemon_->serial().stats().losses, 1U);
  // Bytes flow again: new COMMANDs reach the vehicle and TELEMETRY comes back.
  const auto telemetry = daemon_->ground_link().health().telemetry_received;
  ASSERT_TRUE(run_until([&] {
    const auto& h = daemon_->ground_link().health();
    return h.commands_sent > commands + 5 && h.telemetry_received > telemetry + 5 && ready();
  })) << daemon_->status().dump(2);
  arm_and_wait();
}

TEST_F(DaemonShell, OperatorRefusalsSayWhy) {
  start();
  ASSERT_TRUE(run_until([&] { return ready(); }));
  auto reply = op("takeoff");
  EXPECT_FALSE(reply["ok"].get<bool>());
  EXPECT_NE(reply["error"].get<std::string>().find("arm first"), std::string::npos);
  reply = daemon_->handle_operator({{"cmd", "goto"}, {"x", 0}, {"y", 0}, {"z", 0.5}});
  EXPECT_FALSE(reply["ok"].get<bool>());
  EXPECT_NE(reply["error"].get<std::string>().find("not flying"), std::string::npos);
  reply = daemon_->handle_operator({{"cmd", "goto"}, {"x", 0}});
  EXPECT_FALSE(reply["ok"].get<bool>());
  EXPECT_NE(reply["error"].get<std::string>().find("needs numbers"), std::string::npos);
  reply = op("fly");
  EXPECT_FALSE(reply["ok"].get<bool>());
  EXPECT_NE(reply["error"].get<std::string>().find("unknown command"), std::string::npos);
  reply = op("land");
  EXPECT_FALSE(reply["ok"].get<bool>());
  EXPECT_NE(reply["error"].get<std::string>().find("not flying"), std::string::npos);
}

TEST_F(DaemonShell, StatusCarriesLinkSerialMocapAndStateAge) {
  start();
  ASSERT_TRUE(run_until([&] {
    return ready() && daemon_->ground_link().health().rtt.samples >= 3 &&
           daemon_->state_age().count() >= 10;
  }));
  const auto s = daemon_->status();
  // The shell's own share, with no line model (the fake vehicle answers within a millisecond):
  std::cout << "shell: state age " << s["daemon"]["state_age_ms"].dump() << "; rtt "
            << s["link"]["rtt_mean_ms"] << " ms mean\n";
  EXPECT_TRUE(s["ok"].get<bool>());
  EXPECT_EQ(s["mode"], "disarmed");
  EXPECT_EQ(s["link"]["auth"], "SipHash-2-4");
  EXPECT_GT(s["link"]["rtt_ms"].get<double>(), 0.0);
  EXPECT_TRUE(s["serial"]["open"].get<bool>());
  EXPECT_EQ(s["mocap"]["client"]["state"], "streaming");
  // Steps are started by the first sample after each boundary: the state is a few ms old
  // (the emulator's 4 ms exposure-to-transmit plus the loopback), never a period.
  EXPECT_LT(s["daemon"]["state_age_ms"]["p50_ms"].get<double>(), 25.0);
  EXPECT_GE(s["daemon"]["state_age_ms"]["min_ms"].get<double>(), 3.9);
  EXPECT_GT(s["daemon"]["log_rows"].get<std::size_t>(), 0U);
}

TEST_F(DaemonShell, CommandTraceNamesTheSampleBehindEachStepAndItsCommand) {
  start();
  ASSERT_TRUE(run_until([&] { return ready(); })) << daemon_->status().dump(2);
  struct Seen {
    std::int32_t mocap_frame;
    Daemon::Clock::time_point received, written;
    std::vector<std::uint8_t> frame;
  };
  std::vector<Seen> seen;
  const auto commands_before = daemon_->ground_link().health().commands_sent;
  daemon_->on_command_written = [&](const Daemon::CommandTrace& t) {
    seen.push_back({t.mocap_frame, t.sample_received, t.written, {t.frame.begin(), t.frame.end()}});
  };
  ASSERT_TRUE(run_until([&] { return seen.size() >= 10; }));
  daemon_->on_command_written = nullptr;
  const auto commands = daemon_->ground_link().health().commands_sent - commands_before;
  // Only COMMANDs, one per step a sample started (a step the overdue timer starts has none).
  EXPECT_LE(seen.size(), commands);
  for (std::size_t i = 0; i < seen.size(); ++i) {
    // A whole COMMAND (not a HEARTBEAT or a PARAMS page), delimiter included.
    EXPECT_EQ(seen[i].frame.size(), protocol::wire_size(protocol::MessageType::command));
    EXPECT_EQ(seen[i].frame.back(), 0);
    EXPECT_LE(seen[i].received, seen[i].written);
    if (i > 0) {
      EXPECT_GT(seen[i].mocap_frame, seen[i - 1].mocap_frame);  // each step its own sample
    }
  }
}

}  // namespace
}  // namespace hoverlink::app
