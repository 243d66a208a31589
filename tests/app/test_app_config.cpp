// The daemon's configuration (includes, validation naming the key path, the shipped configs),
// the key generator, the duration statistics, the simulator's ready line, the status summary.
#include <sys/stat.h>

#include <fstream>

#include <gtest/gtest.h>

#include "app/config.hpp"
#include "app/keygen.hpp"
#include "app/operator_client.hpp"
#include "app/sim_process.hpp"
#include "app/stats.hpp"
#include "control/config.hpp"
#include "fake_vehicle.hpp"
#include "hoverlink/params.h"
#include "hoverlink/protocol.hpp"
#include "link/ground_link.hpp"

namespace hoverlink::app {
namespace {

using testing::TempDir;
using testing::write_json;

const std::string kConfigDir = std::string(HOVERLINK_SOURCE_DIR) + "/config";

// A config that includes a shipped one and points the key file at a fresh key.
std::string with_key(const TempDir& dir, const std::string& shipped,
                     const nlohmann::json& extra = nlohmann::json::object()) {
  testing::write_key_file(dir.file("link.key"), testing::kShellTestKey);
  nlohmann::json doc = {{"include", {kConfigDir + "/" + shipped}},
                        {"link", {{"key_file", dir.file("link.key")}}}};
  merge_into(doc, extra);
  write_json(dir.file("test.json"), doc);
  return dir.file("test.json");
}

ConfigError config_error_of(const nlohmann::json& document) {
  try {
    (void)parse_daemon_config(document);
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted: " << document.dump();
  return ConfigError("", "");
}

TEST(DaemonConfig, ShippedConfigsParse) {
  TempDir dir("hoverlink-config");
  const auto lab = parse_daemon_config(load_config_document(with_key(dir, "lab.json")));
  EXPECT_EQ(lab.link.serial.device, "/dev/hoverlink-xbee");
  EXPECT_EQ(lab.link.serial.baud, 38400U);
  EXPECT_FALSE(lab.link.ground.insecure);
  EXPECT_TRUE(lab.mocap.multicast);
  EXPECT_EQ(lab.operator_socket.socket, "/run/hoverlink/hoverlink.sock");
  EXPECT_EQ(lab.flight.vehicle.mass_kg, 0.5);    // from the included vehicle.json
  EXPECT_EQ(lab.flight.control.period_s, 0.05);  // from the included control.json
  const auto loop = parse_daemon_config(load_config_document(with_key(dir, "loopback.json")));
  EXPECT_FALSE(loop.mocap.multicast);
  EXPECT_EQ(loop.recorder.directory, "results/runs");
}

TEST(DaemonConfig, IncludesMergeDeepAndTheIncludingFileWins) {
  TempDir dir("hoverlink-config");
  write_json(dir.file("a.json"), {{"logging", {{"level", "debug"}, {"status_line", "off"}}},
                                  {"recorder", {{"directory", "from-a"}}}});
  std::filesystem::create_directory(dir.file("sub"));
  write_json(dir.file("sub/b.json"), {{"include", {"../a.json"}}, {"recorder", {{"prefix", "b"}}}});
  write_json(dir.file("top.json"), {{"include", {"sub/b.json"}}, {"logging", {{"level", "warn"}}}});
  const auto doc = load_config_document(dir.file("top.json"));
  EXPECT_FALSE(doc.contains("include"));
  EXPECT_EQ(doc["logging"]["level"], "warn");         // the including file wins
  EXPECT_EQ(doc["logging"]["status_line"], "off");    // objects merge key by key
  EXPECT_EQ(doc["recorder"]["directory"], "from-a");  // relative to the including file
  EXPECT_EQ(doc["recorder"]["prefix"], "b");
}

TEST(DaemonConfig, IncludeErrorsNameTheFileAndIndex) {
  TempDir dir("hoverlink-config");
  write_json(dir.file("loop1.json"), {{"include", {"loop2.json"}}});
  write_json(dir.file("loop2.json"), {{"include", {"loop1.json"}}});
  try {
    (void)load_config_document(dir.file("loop1.json"));
    FAIL() << "a cycle was accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), "/include/0");
    EXPECT_NE(std::string(e.what()).find("includes itself"), std::string::npos) << e.what();
  }
  write_json(dir.file("missing.json"), {{"include", {"ok.json", "nope.json"}}});
  write_json(dir.file("ok.json"), nlohmann::json::object());
  try {
    (void)load_config_document(dir.file("missing.json"));
    FAIL() << "a missing include was accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), "/include/1");
    EXPECT_NE(std::string(e.what()).find("nope.json"), std::string::npos) << e.what();
  }
  write_json(dir.file("bad.json"), {{"include", "ok.json"}});
  EXPECT_THROW((void)load_config_document(dir.file("bad.json")), ConfigError);
}

// Found by fuzz_daemon_config: every way a file can fail to be JSON is a ConfigError naming it.
TEST(DaemonConfig, UnreadableAndOutOfRangeFilesAreConfigErrors) {
  TempDir dir("hoverlink-config");
  std::filesystem::create_directory(dir.file("sub"));
  write_json(dir.file("dir.json"), {{"include", {"sub"}}});
  try {  // libstdc++'s filebuf threw std::ios_base::failure (EISDIR) out of the parser
    (void)load_config_document(dir.file("dir.json"));
    FAIL() << "a directory was included";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)load_config_document(dir.file("sub")), ConfigError);
  // A FIFO as an include would block start-up in the read: refused before it is opened.
  ASSERT_EQ(::mkfifo(dir.file("fifo.json").c_str(), 0600), 0);
  write_json(dir.file("fifo-include.json"), {{"include", {"fifo.json"}}});
  try {
    (void)load_config_document(dir.file("fifo-include.json"));
    FAIL() << "a FIFO was included";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("not a regular file"), std::string::npos) << e.what();
  }
  {
    std::ofstream out(dir.file("huge.json"));
    out << R"({"safety": {"mocap_timeout_s": 1e400}})";
  }
  try {  // nlohmann's out_of_range (not a parse_error) escaped as itself
    (void)load_config_document(dir.file("huge.json"));
    FAIL() << "1e400 was read";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("huge.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("1e400"), std::string::npos) << e.what();
  }
}

TEST(DaemonConfig, ManyInclusionsWithoutACycleAreBounded) {
  // Each file includes the next ten times: 10^4 reads without the bound on inclusions in all.
  TempDir dir("hoverlink-config");
  write_json(dir.file("d.json"), {{"logging", {{"level", "warn"}}}});
  for (const char* pair : {"cd", "bc", "ab"}) {
    write_json(dir.file(std::string(1, pair[0]) + ".json"),
               {{"include", std::vector<std::string>(10, std::string(1, pair[1]) + ".json")}});
  }
  write_json(dir.file("few.json"), {{"include", {"c.json", "d.json"}}});
  EXPECT_EQ(load_config_document(dir.file("few.json"))["logging"]["level"], "warn");  // 12 reads
  try {
    (void)load_config_document(dir.file("a.json"));
    FAIL() << "10^4 inclusions were read";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("64 files included"), std::string::npos) << e.what();
  }
}

TEST(DaemonConfig, ErrorsNameTheKeyPath) {
  TempDir dir("hoverlink-config");
  const auto base = load_config_document(with_key(dir, "loopback.json"));
  struct Case {
    nlohmann::json patch;
    std::string path;
  };
  const std::vector<Case> cases = {
      {{{"link", {{"serial", {{"baud", 12}}}}}}, "/link/serial/baud"},
      {{{"link", {{"serial", {{"parity", "even"}}}}}}, "/link/serial/parity"},
      {{{"link", {{"timings", {{"heartbeat_period_s", 5.0}}}}}},
       "/link/timings/heartbeat_period_s"},
      {{{"link", {{"auth", "maybe"}}}}, "/link/auth"},
      {{{"mocap", {{"transport", "carrier pigeon"}}}}, "/mocap/transport"},
      {{{"safety", {{"mocap_timeout_s", "soon"}}}}, "/safety/mocap_timeout_s"},
      {{{"recorder", {{"flush_interval_s", 0.0}}}}, "/recorder/flush_interval_s"},
      {{{"logging", {{"level", "loud"}}}}, "/logging/level"},
      {{{"operator", {{"sockets", "/tmp/x"}}}}, "/operator/sockets"},
      {{{"control", {{"period_s", 7}}}}, "/control/period_s"},
      {{{"vehicle", {{"mass_kg", 0}}}}, "/vehicle/mass_kg"},
      {{{"recorderr", nlohmann::json::object()}}, "/recorderr"},
  };
  for (const auto& c : cases) {
    nlohmann::json doc = base;
    merge_into(doc, c.patch);
    EXPECT_EQ(config_error_of(doc).path(), c.path) << c.patch.dump();
  }
  // Missing required sections.
  nlohmann::json no_link = base;
  no_link.erase("link");
  EXPECT_EQ(config_error_of(no_link).path(), "/link");
}

// `base` with another control period and baud.
nlohmann::json with_period(const nlohmann::json& base, double period_s, unsigned baud) {
  nlohmann::json doc = base;
  merge_into(doc,
             {{"control", {{"period_s", period_s}}}, {"link", {{"serial", {{"baud", baud}}}}}});
  return doc;
}

TEST(DaemonConfig, ControlPeriodStaysWithinWhatTheVehicleTakes) {
  // The yaw OIC onboard is designed for the control period: its PSI_PERIOD_S range bounds it.
  const hl_param_info* psi_period = hl_param_info_of(HL_P_PSI_PERIOD_S);
  ASSERT_NE(psi_period, nullptr);
  EXPECT_EQ(static_cast<float>(control::kMaxControlPeriodS), psi_period->max);

  TempDir dir("hoverlink-config");
  const auto base = load_config_document(with_key(dir, "loopback.json"));
  EXPECT_NO_THROW((void)parse_daemon_config(with_period(base, control::kMaxControlPeriodS, 38400)));
  EXPECT_EQ(config_error_of(with_period(base, 0.21, 38400)).path(), "/control/period_s");
}

TEST(DaemonConfig, RefusesACommandStreamThatWouldFillTheLine) {
  TempDir dir("hoverlink-config");
  const auto base = load_config_document(with_key(dir, "loopback.json"));
  // A COMMAND frame on an 8N1 line: its bytes times 10 bits; at most 90 % of the line.
  const double command_s =
      static_cast<double>(protocol::wire_size(protocol::MessageType::command)) * 10.0 / 38400.0;
  const double shortest_s = command_s / 0.9;
  EXPECT_NO_THROW((void)parse_daemon_config(with_period(base, shortest_s * 1.01, 38400)));
  const ConfigError error = config_error_of(with_period(base, shortest_s * 0.99, 38400));
  EXPECT_EQ(error.path(), "/control/period_s");
  EXPECT_NE(std::string(error.what()).find("parameter upload"), std::string::npos) << error.what();
  // The same period on a faster line leaves room.
  EXPECT_NO_THROW((void)parse_daemon_config(with_period(base, shortest_s * 0.99, 115200)));
}

TEST(DaemonConfig, KeyFileRulesFollowTheSpec) {
  TempDir dir("hoverlink-config");
  const std::string path = with_key(dir, "loopback.json");
  auto doc = load_config_document(path);
  ::chmod(dir.file("link.key").c_str(), 0644);
  const auto readable = config_error_of(doc);
  EXPECT_EQ(readable.path(), "/link/key_file");
  EXPECT_NE(std::string(readable.what()).find("chmod 600"), std::string::npos);
  doc["link"]["auth"] = "insecure-no-key";
  EXPECT_EQ(config_error_of(doc).path(), "/link/key_file");  // both given
  doc["link"].erase("key_file");
  EXPECT_TRUE(parse_daemon_config(doc).link.ground.insecure);
}

TEST(Keygen, WritesA128BitKeyWithMode0600AndNeverOverwrites) {
  TempDir dir("hoverlink-keygen");
  const std::string path = dir.file("link.key");
  const mode_t old_mask = ::umask(0);  // the file's mode must not depend on the umask
  write_new_key_file(path);
  ::umask(old_mask);
  struct stat info {};
  ASSERT_EQ(::stat(path.c_str(), &info), 0);
  EXPECT_EQ(info.st_mode & 0777, 0600U);
  const auto key = link::load_key_file(path);  // the daemon accepts it
  std::ifstream in(path);
  std::string text;
  std::getline(in, text);
  EXPECT_EQ(text.size(), 32U);
  EXPECT_THROW(write_new_key_file(path), std::runtime_error);
  write_new_key_file(dir.file("other.key"));
  EXPECT_NE(link::load_key_file(dir.file("other.key")), key);  // fresh randomness
}

TEST(DurationStats, QuantilesMeanAndExtremes) {
  DurationStats stats(1e-4, 0.5);
  for (int i = 1; i <= 100; ++i) {
    stats.add(i * 1e-3);  // 1 .. 100 ms
  }
  EXPECT_EQ(stats.count(), 100U);
  EXPECT_NEAR(stats.mean_s(), 0.0505, 1e-9);
  EXPECT_DOUBLE_EQ(stats.min_s(), 0.001);
  EXPECT_DOUBLE_EQ(stats.max_s(), 0.1);
  EXPECT_NEAR(stats.quantile_s(0.5), 0.050, 2e-4);
  EXPECT_NEAR(stats.quantile_s(0.95), 0.095, 2e-4);
  stats.add(2.0);  // beyond the histogram: max exact, quantile capped
  EXPECT_DOUBLE_EQ(stats.max_s(), 2.0);
  EXPECT_LE(stats.quantile_s(1.0), 2.0);
  stats.add(std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(stats.count(), 101U);
}

TEST(SimReadyLine, ParsesWhatTheSimulatorPrints) {
  const auto r = parse_ready_line("ready pty=/tmp/hoverlink-sim/pty natnet=127.0.0.1:1510");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->pty, "/tmp/hoverlink-sim/pty");
  EXPECT_EQ(r->natnet_host, "127.0.0.1");
  EXPECT_EQ(r->natnet_port, 1510);
  EXPECT_FALSE(parse_ready_line("loopback: starting"));
  EXPECT_FALSE(parse_ready_line("ready pty=/x"));
  EXPECT_FALSE(parse_ready_line("ready pty=/x natnet=127.0.0.1"));
  EXPECT_FALSE(parse_ready_line("ready pty=/x natnet=127.0.0.1:99999"));
  // The port is the whole rest of the word (std::stoi took "1510x" as 1510).
  EXPECT_FALSE(parse_ready_line("ready pty=/x natnet=127.0.0.1:1510x"));
  EXPECT_FALSE(parse_ready_line("ready pty=/x natnet=127.0.0.1:+1510"));
  EXPECT_FALSE(parse_ready_line("ready pty=/x natnet=127.0.0.1:0"));
  EXPECT_TRUE(parse_ready_line("ready natnet=[::1]:65535 pty=/x"));
}

TEST(StatusSummary, ReadsAPartialStatusWithoutThrowing) {
  const auto text = format_status({{"mode", "flying"}, {"link", {{"alive", true}}}});
  EXPECT_NE(text.find("flying"), std::string::npos);
  EXPECT_NE(text.find("not heard from"), std::string::npos);
}

// Found by fuzz_operator_request: a vector of strings threw type_error, and a count out of the
// integer's range was a float-to-integer conversion out of range (UB).
TEST(StatusSummary, ReadsMistypedFieldsWithoutThrowingOrUB) {
  const auto status = nlohmann::json::parse(R"({
    "state": {"position_m": ["a", 1, 2], "angles_rad": [1, 2]},
    "command": {"flags": -1},
    "mocap": {"rejected": 1e300},
    "daemon": {"log_rows": -1e30, "state_age_ms": [1]},
    "vehicle": {"state": 1}})");
  std::string text;
  ASSERT_NO_THROW(text = format_status(status));
  EXPECT_NE(text.find("position    ? m"), std::string::npos) << text;
  EXPECT_NE(text.find("flags 0x00"), std::string::npos) << text;
  EXPECT_NO_THROW((void)format_status(nlohmann::json::array({1, 2})));
}

TEST(ReplySummary, ReadsAnyReply) {
  EXPECT_EQ(summarize_reply("arm", {{"ok", true}, {"message", "arming"}}).text, "arm: arming");
  const auto refused = summarize_reply("arm", {{"ok", false}, {"error", "no fresh mocap"}});
  EXPECT_FALSE(refused.accepted);
  EXPECT_EQ(refused.text, "arm refused: no fresh mocap");
  // reply.value("message", "ok") threw type_error for a message that is not a string.
  EXPECT_EQ(summarize_reply("arm", {{"ok", true}, {"message", 5}}).text, "arm: ok");
  EXPECT_FALSE(summarize_reply("arm", {{"ok", "yes"}}).accepted);
  EXPECT_EQ(summarize_reply("arm", nlohmann::json::array()).text, "arm refused: no reason given");
}

}  // namespace
}  // namespace hoverlink::app
