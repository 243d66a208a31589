// JSON for decoded NatNet packets (nlohmann-json), one object per packet, every field.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include <nlohmann/json.hpp>

#include "natnet/parser.hpp"
#include "natnet/sample.hpp"
#include "natnet/types.hpp"

namespace hoverlink::natnet::tool {

nlohmann::json to_json(const ServerInfo& s);
nlohmann::json to_json(const FrameOfData& f);
nlohmann::json to_json(const ModelDef& d);
nlohmann::json to_json(const ParseError& e);
nlohmann::json to_json(const RigidBodySample& s, std::chrono::steady_clock::time_point epoch);

// Decodes a stream of datagrams into JSON objects; the version comes from `forced`, else from
// the last SERVERINFO seen. Every object has "source", "message_id", "message" and "size";
// decoded content under the message's name, or "error" when it could not be decoded.
class PacketDumper {
 public:
  PacketDumper(std::optional<Version> forced, DecodeOptions options)
      : forced_(forced), options_(options) {}
  nlohmann::json dump(std::span<const std::uint8_t> datagram, const std::string& source);
  [[nodiscard]] std::size_t errors() const { return errors_; }
  [[nodiscard]] std::optional<Version> version() const { return forced_ ? forced_ : seen_; }

 private:
  nlohmann::json error(nlohmann::json j, const ParseError& e);
  std::optional<Version> forced_;
  std::optional<Version> seen_;
  DecodeOptions options_;
  std::size_t errors_ = 0;
};

// One JSON line (invalid UTF-8 in names replaced, never an exception).
std::string line(const nlohmann::json& j);

}  // namespace hoverlink::natnet::tool
