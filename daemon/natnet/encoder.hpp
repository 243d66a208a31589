// NatNet encoders: the byte-exact SDK layout of each version, used by the Motive emulator and
// the tests. decode(encode(x, v), v) == normalized(x, v) for every supported version.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "natnet/types.hpp"
#include "natnet/version.hpp"

namespace hoverlink::natnet {

enum class EncodeStatus : std::uint8_t { ok, too_large, unsupported_version };

// Each replaces `out` with one whole datagram (header included). On failure `out` is empty.
EncodeStatus encode_frame(const FrameOfData& frame, Version version,
                          std::vector<std::uint8_t>& out);
EncodeStatus encode_model_def(const ModelDef& def, Version version, std::vector<std::uint8_t>& out);
// Layout chosen by info.natnet_version (connection info from 3.0).
EncodeStatus encode_server_info(const ServerInfo& info, std::vector<std::uint8_t>& out);
// Any message with a raw payload (CONNECT, KEEPALIVE, ECHO..., REQUEST_MODELDEF).
EncodeStatus encode_message(MessageId id, std::span<const std::uint8_t> payload,
                            std::vector<std::uint8_t>& out);
// The SDK's CONNECT: 256-byte client name, client version, requested NatNet version.
EncodeStatus encode_connect(std::string_view client_name, Version natnet_version,
                            std::vector<std::uint8_t>& out);

// `frame` as `version` carries it: fields the version lacks are zeroed or dropped (rigid-body
// markers from 3.0, assets before 4.1, ...), which is what a decoder of that version returns.
FrameOfData normalized(const FrameOfData& frame, Version version);
// Drops datasets the version cannot carry (unknown types, force plates and devices before
// 3.0) and fields it lacks (marker descriptions before 3.0, names before 4.0, rotation offset
// before 4.2).
ModelDef normalized(const ModelDef& def, Version version);

}  // namespace hoverlink::natnet
