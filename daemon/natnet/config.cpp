#include "natnet/config.hpp"

#include <arpa/inet.h>

#include <cmath>

namespace hoverlink::natnet {

namespace {

bool is_ipv4(const std::string& s) {
  in_addr a{};
  return inet_pton(AF_INET, s.c_str(), &a) == 1;
}

std::chrono::milliseconds seconds_key(ConfigReader& r, std::string_view key,
                                      std::chrono::milliseconds fallback, double min_s,
                                      double max_s) {
  const double s =
      r.number_or(key, std::chrono::duration<double>(fallback).count(), {min_s, max_s, "s"});
  return std::chrono::milliseconds(std::llround(s * 1000.0));
}

}  // namespace

ClientConfig ClientConfig::parse(ConfigReader& section) {
  ClientConfig c;
  c.server_address = section.string_or("server", c.server_address);
  if (!is_ipv4(c.server_address)) {
    throw section.error_at("server", "\"" + c.server_address + "\" is not an IPv4 address");
  }
  c.local_interface = section.string_or("interface", "");
  c.multicast =
      section.choice_or("transport", "multicast", {"multicast", "unicast"}) == "multicast";
  c.multicast_group = section.string_or("multicast_group", c.multicast_group);
  in_addr g{};
  if (inet_pton(AF_INET, c.multicast_group.c_str(), &g) != 1 || (ntohl(g.s_addr) >> 28) != 0xE) {
    throw section.error_at("multicast_group",
                           "\"" + c.multicast_group + "\" is not an IPv4 multicast address");
  }
  c.command_port = static_cast<std::uint16_t>(section.integer_or("command_port", 1510, 1, 65535));
  c.data_port = static_cast<std::uint16_t>(section.integer_or("data_port", 1511, 1, 65535));
  if (section.has("rigid_body_id")) {
    c.rigid_body_id = static_cast<std::int32_t>(section.integer("rigid_body_id", 0, 2147483647));
  }
  c.rigid_body_name = section.string_or("rigid_body", "");
  if (c.rigid_body_id && !c.rigid_body_name.empty()) {
    throw section.error_at("rigid_body",
                           "give either rigid_body (a name) or rigid_body_id, not both");
  }
  c.handshake_timeout = seconds_key(section, "handshake_timeout_s", c.handshake_timeout, 0.05, 60);
  c.silence_timeout = seconds_key(section, "silence_timeout_s", c.silence_timeout, 0.02, 60);
  c.keepalive_interval =
      seconds_key(section, "keepalive_interval_s", c.keepalive_interval, 0.05, 60);
  c.reconnect_backoff_max =
      seconds_key(section, "reconnect_backoff_max_s", c.reconnect_backoff_max, 0.05, 600);
  c.strict = section.boolean_or("strict", true);
  const std::string v = section.string_or("natnet_version", "auto");
  if (v != "auto") {
    c.natnet_version = Version::parse(v);
    if (!c.natnet_version || !c.natnet_version->supported()) {
      throw section.error_at("natnet_version", "\"" + v +
                                                   "\" is not a supported NatNet version; allowed: "
                                                   "\"auto\" or 2.5 to 4.x, e.g. \"3.0\"");
    }
  }
  section.finish();
  return c;
}

}  // namespace hoverlink::natnet
