// libFuzzer target for the NatNet decoders. Input: byte 0 picks the version, byte 1 bit 0
// strict mode; the rest is one datagram. Besides "no crash, no read outside the input"
// (ASan/UBSan), it checks two oracles:
//  - scan_frame and decode_frame agree on accepting a frame;
//  - a frame or MODELDEF accepted in strict mode re-encodes to exactly the input bytes.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "natnet/encoder.hpp"
#include "natnet/parser.hpp"

namespace {

using namespace hoverlink::natnet;

constexpr Version kVersions[] = {{2, 5, 0, 0},  {2, 6, 0, 0}, {2, 7, 0, 0}, {2, 9, 0, 0},
                                 {2, 11, 0, 0}, {3, 0, 0, 0}, {3, 1, 0, 0}, {4, 0, 0, 0},
                                 {4, 1, 0, 0},  {4, 2, 0, 0}};

void check(bool ok) {
  if (!ok) {
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) {
    return 0;
  }
  const Version v = kVersions[data[0] % std::size(kVersions)];
  const DecodeOptions options{.strict = (data[1] & 1) != 0};
  // A copy of exactly the datagram, so that ASan sees any read past its end.
  const std::vector<std::uint8_t> d(data + 2, data + size);

  (void)decode_header(d, options);
  (void)decode_server_info(d, options);

  auto frame = decode_frame(d, v, options);
  auto info = scan_frame(d, v, options);
  check(frame.has_value() == info.has_value());
  if (info) {
    std::uint32_t n = 0;
    for_each_rigid_body(d, *info, [&](const RigidBodyView& rb) {
      ++n;
      (void)rb.marker_positions.size();
    });
    check(n == info->rigid_bodies);
    check(frame->rigid_bodies.size() == info->rigid_bodies);
  }
  if (frame && options.strict) {
    std::vector<std::uint8_t> again;
    check(encode_frame(*frame, v, again) == EncodeStatus::ok);
    check(again == d);
  }

  auto def = decode_model_def(d, v, options);
  if (def && options.strict) {
    bool unknown = false;
    for (const auto& ds : def->datasets) {
      unknown = unknown || std::holds_alternative<UnknownDataset>(ds);
    }
    if (!unknown) {  // unknown datasets re-encode as zeros
      std::vector<std::uint8_t> again;
      check(encode_model_def(*def, v, again) == EncodeStatus::ok);
      check(again == d);
    }
  }
  return 0;
}
