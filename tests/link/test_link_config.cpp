// The "link" section: authentication and key file, serial, timings; errors name the key path.
#include "link/link_config.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

namespace hoverlink::link {
namespace {

std::string key_file() {
  const auto path = std::filesystem::path(::testing::TempDir()) /
                    ("hoverlink-link-" + std::to_string(::getpid()) + ".key");
  std::ofstream(path) << "00112233445566778899aabbccddeeff\n";
  ::chmod(path.c_str(), 0600);
  return path.string();
}

std::string error_path(const nlohmann::json& section) {
  try {
    ConfigReader reader(section, "/link");
    (void)parse_link_config(reader);
  } catch (const ConfigError& e) {
    return e.path();
  }
  return "(accepted)";
}

TEST(LinkConfig, ReadsAuthSerialAndTimings) {
  const nlohmann::json section = {{"auth", "required"},
                                  {"key_file", key_file()},
                                  {"serial", {{"device", "/dev/ttyUSB0"}, {"baud", 57600}}},
                                  {"timings",
                                   {{"heartbeat_period_s", 0.1},
                                    {"downlink_timeout_s", 2.0},
                                    {"sync_retry_s", 0.5},
                                    {"max_backlog_s", 0.02},
                                    {"params_retry_s", 0.3}}}};
  ConfigReader reader(section, "/link");
  const auto config = parse_link_config(reader);
  EXPECT_EQ(config.serial.device, "/dev/ttyUSB0");
  EXPECT_EQ(config.serial.baud, 57600U);
  EXPECT_EQ(config.ground.baud, 57600.0);  // the line budget follows the port's baud
  EXPECT_FALSE(config.ground.insecure);
  EXPECT_EQ(config.ground.key[0], 0x00);
  EXPECT_EQ(config.ground.key[15], 0xff);
  EXPECT_DOUBLE_EQ(config.ground.heartbeat_period_s, 0.1);
  EXPECT_DOUBLE_EQ(config.ground.downlink_timeout_s, 2.0);
  EXPECT_DOUBLE_EQ(config.ground.sync_retry_s, 0.5);
  EXPECT_DOUBLE_EQ(config.ground.max_backlog_s, 0.02);
  EXPECT_DOUBLE_EQ(config.ground.params_retry_s, 0.3);
}

TEST(LinkConfig, DefaultsAndTheInsecureOptOut) {
  const nlohmann::json section = {{"auth", "insecure-no-key"},
                                  {"serial", {{"device", "/tmp/pty"}}}};
  ConfigReader reader(section, "/link");
  const auto config = parse_link_config(reader);
  EXPECT_TRUE(config.ground.insecure);
  EXPECT_EQ(config.ground.key, protocol::insecure_key());
  EXPECT_EQ(config.serial.baud, 38400U);
  EXPECT_DOUBLE_EQ(config.ground.heartbeat_period_s, 0.2);
  EXPECT_DOUBLE_EQ(config.ground.downlink_timeout_s, 1.0);
}

TEST(LinkConfig, ErrorsNameTheKeyPath) {
  const nlohmann::json serial = {{"device", "/tmp/pty"}};
  EXPECT_EQ(error_path({{"serial", serial}}), "/link/key_file");  // auth required by default
  EXPECT_EQ(error_path({{"auth", "insecure-no-key"}}), "/link/serial");
  EXPECT_EQ(error_path({{"auth", "insecure-no-key"}, {"serial", serial}, {"baud", 9600}}),
            "/link/baud");  // baud belongs to serial
  EXPECT_EQ(error_path({{"auth", "insecure-no-key"},
                        {"serial", serial},
                        {"timings", {{"heartbeat_period_s", 3}}}}),
            "/link/timings/heartbeat_period_s");
  EXPECT_EQ(
      error_path(
          {{"auth", "insecure-no-key"}, {"serial", serial}, {"timings", {{"heartbeat_s", 0.2}}}}),
      "/link/timings/heartbeat_s");
  EXPECT_EQ(error_path({{"auth", "insecure-no-key"}, {"serial", {{"device", ""}}}}),
            "/link/serial/device");
  EXPECT_EQ(error_path({{"auth", "insecure-no-key"}, {"key_file", key_file()}, {"serial", serial}}),
            "/link/key_file");
}

}  // namespace
}  // namespace hoverlink::link
