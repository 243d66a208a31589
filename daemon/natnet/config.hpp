// The "mocap" configuration section: how the daemon reaches Motive.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

#include "common/config_reader.hpp"
#include "natnet/version.hpp"

namespace hoverlink::natnet {

struct ClientConfig {
  std::string server_address = "127.0.0.1";  // Motive's IPv4 address; data from others is dropped
  // Local interface for multicast and the command socket: an IPv4 address or an interface
  // name ("eth0"); empty = let the kernel choose (INADDR_ANY).
  std::string local_interface;
  bool multicast = true;                          // false: unicast with keep-alives
  std::string multicast_group = "239.255.42.99";  // used when SERVERINFO does not name one (2.x)
  std::uint16_t command_port = 1510;
  std::uint16_t data_port = 1511;  // 3.0+ servers announce theirs in SERVERINFO, which wins
  // The rigid body the daemon tracks, by id or by name (MODELDEF); neither = deliver all.
  std::optional<std::int32_t> rigid_body_id;
  std::string rigid_body_name;
  std::chrono::milliseconds handshake_timeout{1000};   // CONNECT or REQUEST_MODELDEF unanswered
  std::chrono::milliseconds silence_timeout{500};      // no frame: server silent, reconnect
  std::chrono::milliseconds keepalive_interval{1000};  // unicast KEEPALIVE period
  std::chrono::milliseconds reconnect_backoff_max{5000};
  bool strict = true;  // DecodeOptions::strict for every packet
  // Bitstream version to decode with; nullopt = the one SERVERINFO announces.
  std::optional<Version> natnet_version;

  // Reads and validates a "mocap" object (unknown keys are errors), e.g.
  //   {"server": "192.168.1.10", "interface": "eth0", "transport": "multicast",
  //    "rigid_body": "quad", "silence_timeout_s": 0.5}
  static ClientConfig parse(ConfigReader& section);
};

}  // namespace hoverlink::natnet
