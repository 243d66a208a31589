// libFuzzer target for capture replay: link-layer frames (byte 0 picks the link type, byte 1
// how many frames the rest is cut into, so that fragments can meet) through LinkDecoder and
// every datagram found through the JSON dumper, as `hoverlink-natnet dump --pcap` does.
#include <cstddef>
#include <cstdint>
#include <span>

#include "natnet/tool/json_output.hpp"
#include "natnet/tool/pcap_reader.hpp"

using namespace hoverlink::natnet;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) {
    return 0;
  }
  static constexpr int kLinkTypes[] = {0, 1, 12, 101, 108, 113, 228, 276};
  tool::LinkDecoder decoder(kLinkTypes[data[0] % std::size(kLinkTypes)], tool::CaptureOptions{{}});
  tool::PacketDumper dumper(std::nullopt, DecodeOptions{});
  const std::size_t frames = 1 + data[1] % 8;
  const std::span<const std::uint8_t> rest(data + 2, size - 2);
  const std::size_t piece = rest.size() / frames + 1;
  std::size_t index = 0;
  for (std::size_t off = 0; off < rest.size(); off += piece) {
    const auto frame = rest.subspan(off, std::min(piece, rest.size() - off));
    ++index;
    decoder.frame(
        index, static_cast<double>(index), frame, frame.size(),
        [&](const tool::Datagram& d) { (void)tool::line(dumper.dump(d.payload, d.source)); },
        [](const tool::CaptureProblem&) {});
  }
  decoder.finish([](const tool::CaptureProblem&) {});
  return 0;
}
