// The executables as an operator uses them: hoverlinkd check-config / gains / keygen / run
// (signals, exit codes, the log) and the hoverlink client (answers, refusals and exit codes),
// against the real shim behind a pty and the Motive emulator run in a thread of the test.
#include <sys/stat.h>

#include <atomic>
#include <thread>

#include <gtest/gtest.h>
#include <boost/asio/executor_work_guard.hpp>

#include "app/operator_server.hpp"
#include "child_process.hpp"
#include "fake_vehicle.hpp"

namespace hoverlink::app {
namespace {

using namespace std::chrono_literals;
using testing::ChildProcess;
using testing::TempDir;

const std::string kHoverlinkd = HOVERLINKD_PATH;
const std::string kHoverlink = HOVERLINK_PATH;
const std::string kConfigDir = std::string(HOVERLINK_SOURCE_DIR) + "/config";

int run_tool(const std::vector<std::string>& argv, const TempDir& dir, std::string* output) {
  ChildProcess child(argv, dir.file("tool.out"));
  const auto code = child.wait_exit(20s);
  if (output != nullptr) *output = child.output();
  return code.value_or(-1);
}

TEST(HoverlinkdCli, CheckConfigNamesTheKeyPathAndExitsNonZero) {
  TempDir dir("hoverlink-cli");
  testing::write_key_file(dir.file("link.key"), testing::kShellTestKey);
  testing::write_json(dir.file("good.json"), {{"include", {kConfigDir + "/lab.json"}},
                                              {"link", {{"key_file", dir.file("link.key")}}}});
  std::string out;
  EXPECT_EQ(run_tool({kHoverlinkd, "check-config", dir.file("good.json")}, dir, &out), 0) << out;
  EXPECT_NE(out.find("config OK"), std::string::npos) << out;
  testing::write_json(dir.file("bad.json"), {{"include", {dir.file("good.json")}},
                                             {"link", {{"serial", {{"baud", 7}}}}}});
  EXPECT_EQ(run_tool({kHoverlinkd, "check-config", dir.file("bad.json")}, dir, &out), 1);
  EXPECT_NE(out.find("/link/serial/baud"), std::string::npos) << out;
  EXPECT_NE(out.find("allowed"), std::string::npos) << out;
  // The merged form, for inspection.
  EXPECT_EQ(run_tool({kHoverlinkd, "check-config", "--print", dir.file("good.json")}, dir, &out),
            0);
  EXPECT_NE(out.find("\"vehicle\""), std::string::npos);
}

TEST(HoverlinkdCli, GainsReadsTheIncludedSectionsWithoutTheKey) {
  TempDir dir("hoverlink-cli");
  std::string out;
  // lab.json names /etc/hoverlink/link.key, which need not exist for the design report.
  ASSERT_EQ(
      run_tool({kHoverlinkd, "gains", "--config", kConfigDir + "/lab.json", "--json"}, dir, &out),
      0)
      << out;
  const auto j = nlohmann::json::parse(out.substr(out.find('{')));
  EXPECT_TRUE(j.is_object());
  EXPECT_EQ(run_tool({kHoverlinkd, "gains", "--config", dir.file("none.json")}, dir, &out), 1);
}

TEST(HoverlinkdCli, KeygenRefusesToOverwrite) {
  TempDir dir("hoverlink-cli");
  std::string out;
  ASSERT_EQ(run_tool({kHoverlinkd, "keygen", dir.file("k")}, dir, &out), 0) << out;
  struct stat info {};
  ASSERT_EQ(::stat(dir.file("k").c_str(), &info), 0);
  EXPECT_EQ(info.st_mode & 0777, 0600U);
  EXPECT_EQ(run_tool({kHoverlinkd, "keygen", dir.file("k")}, dir, &out), 1);
  EXPECT_NE(out.find("not overwritten"), std::string::npos) << out;
}

// The fake lab (shim on a pty, emulator) on its own thread, and hoverlinkd run on it.
class DaemonProcess : public ::testing::Test {
 protected:
  DaemonProcess() : dir_("hoverlink-proc") {
    testing::write_key_file(dir_.file("link.key"), testing::kShellTestKey);
    motive_ = testing::make_motive(io_);
    vehicle_ =
        std::make_unique<testing::PtyVehicle>(io_, dir_.file("xbee"), testing::kShellTestKey);
    auto config = testing::shell_config(dir_, vehicle_->device(), motive_->command_port());
    config["logging"]["level"] = "info";
    testing::write_json(dir_.file("daemon.json"), config);
    lab_ = std::thread([this] { io_.run(); });
  }

 public:
  ~DaemonProcess() override {
    daemon_.reset();
    io_.stop();
    lab_.join();
  }

 protected:
  void start_daemon() {
    daemon_ = std::make_unique<ChildProcess>(
        std::vector<std::string>{kHoverlinkd, "run", "--config", dir_.file("daemon.json")},
        dir_.file("daemon.out"));
    ASSERT_TRUE(testing::wait_for([&] { return status().value("ok", false); }, 10s))
        << daemon_->output();
  }

  nlohmann::json status() {
    try {
      return operator_request(socket(), {{"cmd", "status"}});
    } catch (const std::exception&) {
      return {{"ok", false}};
    }
  }
  [[nodiscard]] std::string socket() const { return dir_.file("run/hoverlink.sock"); }

  int client(const std::vector<std::string>& args, std::string* out) {
    std::vector<std::string> argv{kHoverlink, "--socket", socket()};
    argv.insert(argv.end(), args.begin(), args.end());
    ChildProcess child(argv, dir_.file("client.out"));
    const auto code = child.wait_exit(10s);
    *out = child.output();
    return code.value_or(-1);
  }

  bool wait_mode(const std::string& mode, std::chrono::milliseconds timeout = 5s) {
    return testing::wait_for([&] { return status().value("mode", "") == mode; }, timeout);
  }

  void arm() {
    ASSERT_TRUE(testing::wait_for(
        [&] {
          const auto s = status();
          return s.value("ok", false) && s["link"]["alive"].get<bool>() &&
                 s["link"]["params_applied"].get<bool>() && s["mocap"]["valid"].get<bool>();
        },
        10s))
        << status().dump(2);
    std::string out;
    ASSERT_EQ(client({"arm"}, &out), 0) << out;
    ASSERT_TRUE(wait_mode("armed")) << status().dump(2);
  }

  TempDir dir_;
  boost::asio::io_context io_;
  std::unique_ptr<natnet::Emulator> motive_;
  std::unique_ptr<testing::PtyVehicle> vehicle_;
  std::thread lab_;
  std::unique_ptr<ChildProcess> daemon_;
};

TEST_F(DaemonProcess, ClientRefusalsPrintWhyAndExitNonZero) {
  start_daemon();
  std::string out;
  EXPECT_EQ(client({"takeoff"}, &out), 1);
  EXPECT_NE(out.find("takeoff refused"), std::string::npos) << out;
  EXPECT_EQ(client({"goto", "9", "0", "1"}, &out), 1);
  EXPECT_NE(out.find("refused"), std::string::npos) << out;
  EXPECT_EQ(client({"status"}, &out), 0);
  EXPECT_NE(out.find("mode        disarmed"), std::string::npos) << out;
  EXPECT_EQ(client({"status", "--json"}, &out), 0);
  EXPECT_EQ(nlohmann::json::parse(out)["mode"], "disarmed");
  // A daemon that is not there.
  std::vector<std::string> argv{kHoverlink, "--socket", dir_.file("nobody.sock"), "status"};
  ChildProcess nobody(argv, dir_.file("nobody.out"));
  EXPECT_EQ(nobody.wait_exit(10s), 2);
  EXPECT_NE(nobody.output().find("cannot reach the daemon"), std::string::npos);
  daemon_->signal(SIGTERM);
  EXPECT_EQ(daemon_->wait_exit(10s), 0) << daemon_->output();
}

TEST_F(DaemonProcess, SigtermWhileArmedDisarmsAndExitsZeroWithTheLogComplete) {
  start_daemon();
  arm();
  daemon_->signal(SIGTERM);
  ASSERT_EQ(daemon_->wait_exit(10s), 0) << daemon_->output();
  const std::string out = daemon_->output();
  EXPECT_NE(out.find("SIGTERM: shutting down"), std::string::npos) << out;
  EXPECT_NE(out.find("vehicle DISARMED"), std::string::npos) << out;
  const auto logs = dir_.file("logs");
  std::ifstream sidecar_in(logs + "/latest.json");
  const auto sidecar = nlohmann::json::parse(sidecar_in);
  std::ifstream csv(logs + "/latest.csv");
  std::size_t lines = 0;
  for (std::string line; std::getline(csv, line);) ++lines;
  EXPECT_EQ(sidecar["rows"].get<std::size_t>(), lines - 1);
  EXPECT_EQ(sidecar["summary"]["exit_code"], 0);
}

TEST_F(DaemonProcess, SecondSignalExitsAtOnceAndSaysTheFailsafeTakesOver) {
  start_daemon();
  arm();
  std::string out;
  ASSERT_EQ(client({"takeoff"}, &out), 0) << out;
  ASSERT_TRUE(wait_mode("flying"));
  daemon_->signal(SIGINT);
  ASSERT_TRUE(testing::wait_for(
      [&] { return daemon_->output().find("SIGINT: shutting down") != std::string::npos; }, 5s));
  daemon_->signal(SIGINT);
  EXPECT_EQ(daemon_->wait_exit(5s), 1);
  EXPECT_NE(daemon_->output().find("failsafe takes over"), std::string::npos) << daemon_->output();
}

TEST_F(DaemonProcess, KillFromTheClientStopsTheMotors) {
  start_daemon();
  arm();
  std::string out;
  ASSERT_EQ(client({"takeoff"}, &out), 0) << out;
  ASSERT_TRUE(wait_mode("flying"));
  ASSERT_EQ(client({"kill"}, &out), 0) << out;
  EXPECT_NE(out.find("KILL sent"), std::string::npos) << out;
  EXPECT_TRUE(wait_mode("killed"));
  ASSERT_TRUE(
      testing::wait_for([&] { return status()["vehicle"].value("reason", "") == "kill"; }, 5s))
      << status().dump(2);
  EXPECT_EQ(client({"disarm"}, &out), 0) << out;
  daemon_->signal(SIGTERM);
  EXPECT_EQ(daemon_->wait_exit(10s), 0) << daemon_->output();
}

}  // namespace
}  // namespace hoverlink::app
