// The "mocap" configuration section and interface resolution.
#include <gtest/gtest.h>

#include "natnet/config.hpp"
#include "natnet/net.hpp"

namespace hoverlink::natnet {
namespace {

using nlohmann::json;

ClientConfig parse(const std::string& text) {
  const json doc = json::parse(text);
  ConfigReader r(doc, "/mocap");
  return ClientConfig::parse(r);
}

std::string error_of(const std::string& text) {
  try {
    parse(text);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(NatNetConfig, DefaultsAndAFullSection) {
  const ClientConfig d = parse("{}");
  EXPECT_EQ(d.server_address, "127.0.0.1");
  EXPECT_TRUE(d.multicast);
  EXPECT_EQ(d.command_port, 1510);
  EXPECT_EQ(d.data_port, 1511);
  EXPECT_TRUE(d.strict);
  EXPECT_FALSE(d.natnet_version);
  const ClientConfig c =
      parse(R"({"server": "192.168.1.10", "interface": "eth0", "transport": "unicast",
      "multicast_group": "239.255.42.98", "command_port": 1610, "data_port": 1611, "rigid_body": "quad",
      "handshake_timeout_s": 2, "silence_timeout_s": 0.25, "keepalive_interval_s": 1.5,
      "reconnect_backoff_max_s": 10, "strict": false, "natnet_version": "3.0"})");
  EXPECT_EQ(c.server_address, "192.168.1.10");
  EXPECT_EQ(c.local_interface, "eth0");
  EXPECT_FALSE(c.multicast);
  EXPECT_EQ(c.multicast_group, "239.255.42.98");
  EXPECT_EQ(c.command_port, 1610);
  EXPECT_EQ(c.data_port, 1611);
  EXPECT_EQ(c.rigid_body_name, "quad");
  EXPECT_EQ(c.handshake_timeout, std::chrono::milliseconds(2000));
  EXPECT_EQ(c.silence_timeout, std::chrono::milliseconds(250));
  EXPECT_EQ(c.keepalive_interval, std::chrono::milliseconds(1500));
  EXPECT_EQ(c.reconnect_backoff_max, std::chrono::milliseconds(10000));
  EXPECT_FALSE(c.strict);
  EXPECT_EQ(c.natnet_version, (Version{3, 0, 0, 0}));
  EXPECT_EQ(parse(R"({"rigid_body_id": 4})").rigid_body_id, 4);
}

TEST(NatNetConfig, BadValuesNameTheKey) {
  EXPECT_EQ(
      error_of(R"({"sever": "1.2.3.4"})").rfind("config error at /mocap/sever: unknown key", 0),
      0U);
  EXPECT_EQ(error_of(R"({"server": "motive.local"})"),
            "config error at /mocap/server: \"motive.local\" is not an IPv4 address");
  EXPECT_EQ(
      error_of(R"({"multicast_group": "10.0.0.1"})"),
      "config error at /mocap/multicast_group: \"10.0.0.1\" is not an IPv4 multicast address");
  EXPECT_EQ(error_of(R"({"transport": "tcp"})"),
            "config error at /mocap/transport: \"tcp\" is not allowed; allowed: \"multicast\", "
            "\"unicast\"");
  EXPECT_EQ(error_of(R"({"data_port": 0})"),
            "config error at /mocap/data_port: 0 is out of range; allowed: 1 to 65535");
  EXPECT_NE(error_of(R"({"natnet_version": "5.0"})").find("not a supported NatNet version"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"rigid_body": "quad", "rigid_body_id": 1})").find("not both"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"silence_timeout_s": 0})").find("out of range"), std::string::npos);
}

TEST(NatNetInterface, ResolvesAddressesAndNames) {
  EXPECT_EQ(resolve_interface("").to_string(), "0.0.0.0");
  EXPECT_EQ(resolve_interface("10.1.2.3").to_string(), "10.1.2.3");
  EXPECT_EQ(resolve_interface("lo").to_string(), "127.0.0.1");
  try {
    resolve_interface("nosuch0");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(
        e.what(),
        "interface \"nosuch0\" does not exist (give its name, e.g. eth0, or an IPv4 address)");
  }
}

}  // namespace
}  // namespace hoverlink::natnet
