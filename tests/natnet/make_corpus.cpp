// Writes the seed corpora of fuzz_natnet_parser (tests/natnet/corpus/fuzz_natnet_parser/) and
// fuzz_natnet_capture (tests/natnet/corpus/fuzz_natnet_capture/). For the parser:
// the real fixture packets and emulator packets of every version, each prefixed with the two
// control bytes the target reads (version index, strict flag). Regenerate with
//   build/<dir>/tests/natnet/natnet_make_corpus tests/natnet/corpus/fuzz_natnet_parser
//       tests/natnet/corpus/fuzz_natnet_capture   (one command line)
#include <filesystem>
#include <fstream>
#include <iostream>
#include <stdexcept>
#include <string>

#include "natnet/encoder.hpp"
#include "natnet/frame_builder.hpp"
#include "test_support.hpp"

using namespace hoverlink::natnet;

namespace {
// Must match kVersions in fuzz_natnet_parser.cpp.
const Version kVersions[] = {{2, 5, 0, 0}, {2, 6, 0, 0}, {2, 7, 0, 0}, {2, 9, 0, 0}, {2, 11, 0, 0},
                             {3, 0, 0, 0}, {3, 1, 0, 0}, {4, 0, 0, 0}, {4, 1, 0, 0}, {4, 2, 0, 0}};

// Writes `bytes` to `path`, or throws naming it.
void write_file(const std::filesystem::path& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  if (!out) {
    throw std::runtime_error("cannot write " + path.string());
  }
}

void write(const std::filesystem::path& dir, const std::string& name, std::uint8_t version_index,
           const std::vector<std::uint8_t>& d) {
  std::vector<std::uint8_t> out = {version_index, 1};
  out.insert(out.end(), d.begin(), d.end());
  write_file(dir / name, out);
}
}  // namespace

// Seeds for fuzz_natnet_capture: an Ethernet frame and a raw-IP frame carrying the 1.9.0
// SERVERINFO and a frame in two fragments (control bytes: link type index, frame count).
void write_capture_seeds(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  auto ip_udp = [](const std::vector<std::uint8_t>& payload, std::size_t off, std::size_t n,
                   bool more) {
    std::vector<std::uint8_t> udp = {0x05,
                                     0xE6,
                                     0x05,
                                     0xE7,
                                     static_cast<std::uint8_t>((payload.size() + 8) >> 8),
                                     static_cast<std::uint8_t>(payload.size() + 8),
                                     0,
                                     0};
    udp.insert(udp.end(), payload.begin(), payload.end());
    n = std::min(n, udp.size() - off);
    const std::size_t total = 20 + n;
    const std::uint16_t frag = static_cast<std::uint16_t>((more ? 0x2000 : 0) | (off / 8));
    std::vector<std::uint8_t> ip = {0x45,
                                    0,
                                    static_cast<std::uint8_t>(total >> 8),
                                    static_cast<std::uint8_t>(total),
                                    0,
                                    9,
                                    static_cast<std::uint8_t>(frag >> 8),
                                    static_cast<std::uint8_t>(frag),
                                    64,
                                    17,
                                    0,
                                    0,
                                    192,
                                    168,
                                    1,
                                    10,
                                    239,
                                    255,
                                    42,
                                    99};
    ip.insert(ip.end(), udp.begin() + static_cast<std::ptrdiff_t>(off),
              udp.begin() + static_cast<std::ptrdiff_t>(off + n));
    return ip;
  };
  const auto src = std::filesystem::path(HOVERLINK_SOURCE_DIR) / "tests/fixtures/natnet-v2";
  const auto info = test::read_file(src / "frame-motive-1.9.0-000.bin");
  const auto frame = test::read_file(src / "frame-motive-1.9.0-001.bin");
  auto save = [&](const std::string& name, const std::vector<std::uint8_t>& bytes) {
    write_file(dir / name, bytes);
  };
  std::vector<std::uint8_t> eth = {1, 0, 1, 0, 0x5e, 0x7f, 0x2a, 0x63,
                                   2, 0, 0, 0, 0,    1,    0x08, 0x00};
  const auto p = ip_udp(info, 0, 65535, false);
  eth.insert(eth.end(), p.begin(), p.end());
  save("ethernet-server-info", eth);
  // Raw IP (index 2 = DLT 12), two frames of equal length: the two fragments.
  const auto a = ip_udp(frame, 0, 168, true);
  auto b = ip_udp(frame, 168, 65535, false);
  b.resize(a.size(), 0);
  std::vector<std::uint8_t> raw = {2, 1};
  raw.insert(raw.end(), a.begin(), a.end());
  raw.insert(raw.end(), b.begin(), b.end());
  save("raw-fragments", raw);
}

int main(int argc, char** argv) {
  if (argc != 2 && argc != 3) {
    std::cerr << "usage: " << argv[0] << " PARSER_DIR [CAPTURE_DIR]\n";
    return 2;
  }
  if (argc == 3) {
    write_capture_seeds(argv[2]);
  }
  const std::filesystem::path dir(argv[1]);
  std::filesystem::create_directories(dir);
  const std::pair<const char*, std::uint8_t> fixtures[] = {
      {"1.5.0", 0}, {"1.7.2", 2}, {"1.9.0", 3}};
  for (const auto& [motive, index] : fixtures) {
    for (const char* n : {"000", "001"}) {
      const std::string file = std::string("frame-motive-") + motive + "-" + n + ".bin";
      write(dir, "fixture-" + std::string(motive) + "-" + n, index,
            test::read_file(std::filesystem::path(HOVERLINK_SOURCE_DIR) /
                            "tests/fixtures/natnet-v2" / file));
    }
  }
  for (std::size_t index = 0; index < std::size(kVersions); ++index) {
    const Version v = kVersions[index];
    const auto i = static_cast<std::uint8_t>(index);  // the control byte
    const std::string tag = std::to_string(v.major) + "." + std::to_string(v.minor);
    std::vector<std::uint8_t> d;
    encode_frame(test::rich_frame(), v, d);
    write(dir, "rich-frame-" + tag, i, d);
    encode_model_def(test::rich_model_def(), v, d);
    write(dir, "rich-modeldef-" + tag, i, d);
    FrameBuilder b(v);
    b.add_rigid_body(1, "quad");
    b.encode_next_frame(std::chrono::seconds(5), d);
    write(dir, "emulator-frame-" + tag, i, d);
    encode_server_info(b.server_info(1511, true, {239, 255, 42, 99}), d);
    write(dir, "server-info-" + tag, i, d);
  }
  return 0;
}
