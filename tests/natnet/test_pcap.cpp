// Capture replay: pcap files written here with libpcap's pcap_dump API (and a pcapng file
// written block by block) from the real fixture payloads, over every supported link type,
// with IPv4 fragments, foreign traffic and damaged frames; then the CLI on them.
#include <gtest/gtest.h>
#include <pcap/pcap.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include "natnet/tool/json_output.hpp"
#include "natnet/tool/pcap_reader.hpp"
#include "test_support.hpp"

namespace hoverlink::natnet::tool {
namespace {

using nlohmann::json;
using Bytes = std::vector<std::uint8_t>;

void be16(Bytes& b, std::uint16_t v) {
  b.push_back(static_cast<std::uint8_t>(v >> 8));
  b.push_back(static_cast<std::uint8_t>(v));
}

constexpr std::uint32_t kServer = 0xC0A8010A;  // 192.168.1.10
constexpr std::uint32_t kClient = 0xC0A80114;  // 192.168.1.20
constexpr std::uint32_t kGroup = 0xEFFF2A63;   // 239.255.42.99

// IPv4 packets carrying one UDP datagram, split into fragments of at most `mtu_payload`
// bytes of IP payload (a multiple of 8) when given.
std::vector<Bytes> ip_udp(std::uint32_t src, std::uint32_t dst, std::uint16_t sport,
                          std::uint16_t dport, const Bytes& payload, std::uint16_t id,
                          std::size_t mtu_payload = 0, std::uint8_t protocol = 17) {
  Bytes udp;
  be16(udp, sport);
  be16(udp, dport);
  be16(udp, static_cast<std::uint16_t>(8 + payload.size()));
  be16(udp, 0);
  udp.insert(udp.end(), payload.begin(), payload.end());
  const std::size_t piece = mtu_payload == 0 ? udp.size() : mtu_payload;
  std::vector<Bytes> packets;
  for (std::size_t off = 0; off < udp.size(); off += piece) {
    const std::size_t n = std::min(piece, udp.size() - off);
    const bool more = off + n < udp.size();
    Bytes ip = {0x45, 0};
    be16(ip, static_cast<std::uint16_t>(20 + n));
    be16(ip, id);
    be16(ip, static_cast<std::uint16_t>((more ? 0x2000 : 0) | (off / 8)));
    ip.push_back(64);
    ip.push_back(protocol);
    be16(ip, 0);  // checksum: not checked by the reader
    for (std::uint32_t a : {src, dst}) {
      be16(ip, static_cast<std::uint16_t>(a >> 16));
      be16(ip, static_cast<std::uint16_t>(a));
    }
    ip.insert(ip.end(), udp.begin() + static_cast<std::ptrdiff_t>(off),
              udp.begin() + static_cast<std::ptrdiff_t>(off + n));
    packets.push_back(ip);
  }
  return packets;
}

Bytes link(int dlt, const Bytes& ip, std::uint16_t ethertype = 0x0800) {
  Bytes f;
  switch (dlt) {
    case DLT_EN10MB:
      f = {0x01, 0x00, 0x5e, 0x7f, 0x2a, 0x63, 0x02, 0, 0, 0, 0, 1};
      be16(f, 0x8100);  // with a VLAN tag
      be16(f, 42);
      be16(f, ethertype);
      break;
    case DLT_LINUX_SLL:
      f = {0, 0, 0, 1, 0, 6, 2, 0, 0, 0, 0, 1, 0, 0};
      be16(f, ethertype);
      break;
    case DLT_LINUX_SLL2:
      be16(f, ethertype);
      f.insert(f.end(), {0, 0, 0, 0, 0, 2, 0, 1, 0, 6, 2, 0, 0, 0, 0, 1, 0, 0});
      break;
    case DLT_NULL: {
      const std::uint32_t family = ethertype == 0x0800 ? 2 : 30;
      const auto* p = reinterpret_cast<const std::uint8_t*>(&family);
      f.assign(p, p + 4);
      break;
    }
    default:  // DLT_RAW
      break;
  }
  f.insert(f.end(), ip.begin(), ip.end());
  return f;
}

struct Capture {
  std::vector<Bytes> frames;
  std::vector<std::size_t> original_lengths;  // 0: same as captured
  void add(Bytes f, std::size_t original = 0) {
    frames.push_back(std::move(f));
    original_lengths.push_back(original);
  }
};

// The scenario: SERVERINFO to the client, two frames to the group (the second fragmented),
// DNS and TCP noise, an IPv6 frame, overlapping fragments, a frame cut by the snap length.
Capture scenario(int dlt) {
  Capture c;
  const Bytes info = test::fixture("frame-motive-1.9.0-000.bin");
  const Bytes f1 = test::fixture("frame-motive-1.9.0-001.bin");
  const Bytes f2 = test::fixture("frame-motive-1.9.0-002.bin");
  c.add(link(dlt, ip_udp(kServer, kClient, 1510, 50000, info, 1)[0]));
  c.add(link(dlt, ip_udp(kServer, kGroup, 50001, 1511, f1, 2)[0]));
  c.add(
      link(dlt, ip_udp(kServer, kClient, 53, 40000, Bytes{1, 2, 3}, 3)[0]));  // other port: ignored
  c.add(link(dlt, ip_udp(kServer, kClient, 1510, 1511, Bytes(20, 0), 4, 0, 6)[0]));  // TCP: ignored
  for (auto& frag : ip_udp(kServer, kGroup, 50001, 1511, f2, 5, 128)) {              // 3 fragments
    c.add(link(dlt, frag));
  }
  if (dlt != DLT_RAW) {
    c.add(link(dlt, Bytes{0x60, 0, 0, 0, 0, 0, 17, 64}, 0x86DD));  // IPv6
  }
  auto overlap = ip_udp(kServer, kGroup, 50001, 1511, f1, 6, 64);
  overlap[1] = overlap[0];  // the same piece twice
  c.add(link(dlt, overlap[0]));
  c.add(link(dlt, overlap[1]));
  auto cut = link(dlt, ip_udp(kServer, kGroup, 50001, 1511, f1, 7)[0]);
  const std::size_t full = cut.size();
  cut.resize(60);
  c.add(cut, full);
  return c;
}

// Writes `bytes` to `path`; a failed write fails the test.
void write_bytes(const std::filesystem::path& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  EXPECT_TRUE(out.good()) << "cannot write " << path;
}

std::filesystem::path write_pcap(int dlt, const Capture& c, const std::string& name) {
  auto path =
      std::filesystem::temp_directory_path() / (name + "-" + std::to_string(::getpid()) + ".pcap");
  std::unique_ptr<pcap_t, decltype(&pcap_close)> dead(pcap_open_dead(dlt, 65535), &pcap_close);
  pcap_dumper_t* dumper = pcap_dump_open(dead.get(), path.c_str());
  EXPECT_NE(dumper, nullptr) << pcap_geterr(dead.get());
  for (std::size_t i = 0; i < c.frames.size(); ++i) {
    pcap_pkthdr h{};
    h.ts.tv_sec = 1700000000 + static_cast<long>(i);
    h.ts.tv_usec = 250000;
    h.caplen = static_cast<bpf_u_int32>(c.frames[i].size());
    h.len = static_cast<bpf_u_int32>(c.original_lengths[i] != 0 ? c.original_lengths[i]
                                                                : c.frames[i].size());
    pcap_dump(reinterpret_cast<u_char*>(dumper), &h, c.frames[i].data());
  }
  pcap_dump_close(dumper);
  return path;
}

// pcapng (libpcap reads it but cannot write it): section header, interface, enhanced packets.
std::filesystem::path write_pcapng(int dlt, const Capture& c, const std::string& name) {
  Bytes out;
  auto u32 = [&](std::uint32_t v) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    out.insert(out.end(), p, p + 4);
  };
  auto u16 = [&](std::uint16_t v) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    out.insert(out.end(), p, p + 2);
  };
  u32(0x0A0D0D0A);
  u32(28);
  u32(0x1A2B3C4D);
  u16(1);
  u16(0);
  u32(0xFFFFFFFF);
  u32(0xFFFFFFFF);
  u32(28);
  u32(1);
  u32(20);
  u16(static_cast<std::uint16_t>(dlt));
  u16(0);
  u32(65535);
  u32(20);
  for (std::size_t i = 0; i < c.frames.size(); ++i) {
    const Bytes& f = c.frames[i];
    const std::size_t padded = (f.size() + 3) / 4 * 4;
    const auto len = static_cast<std::uint32_t>(32 + padded);
    const std::uint64_t ts = (1700000000ULL + i) * 1000000ULL + 250000;  // microseconds
    u32(6);
    u32(len);
    u32(0);
    u32(static_cast<std::uint32_t>(ts >> 32));
    u32(static_cast<std::uint32_t>(ts));
    u32(static_cast<std::uint32_t>(f.size()));
    u32(static_cast<std::uint32_t>(c.original_lengths[i] != 0 ? c.original_lengths[i] : f.size()));
    out.insert(out.end(), f.begin(), f.end());
    out.resize(out.size() + padded - f.size());
    u32(len);
  }
  auto path = std::filesystem::temp_directory_path() /
              (name + "-" + std::to_string(::getpid()) + ".pcapng");
  write_bytes(path, out);
  return path;
}

struct Replay {
  std::vector<json> packets;
  std::vector<CaptureProblem> problems;
};

Replay replay(const std::filesystem::path& path) {
  Replay r;
  PacketDumper dumper(std::nullopt, DecodeOptions{});
  std::string error;
  const bool ok = read_capture(
      path.string(), CaptureOptions{},
      [&](const Datagram& d) {
        json j = dumper.dump(d.payload, d.source);
        j["time"] = d.time_s;
        r.packets.push_back(j);
      },
      [&](const CaptureProblem& p) { r.problems.push_back(p); }, error);
  EXPECT_TRUE(ok) << error;
  return r;
}

void expect_scenario(const Replay& r, int dlt) {
  ASSERT_EQ(r.packets.size(), 3U);
  EXPECT_EQ(r.packets[0]["message"], "server_info");
  EXPECT_EQ(r.packets[0]["source"], "192.168.1.10:1510");
  EXPECT_EQ(r.packets[0]["server_info"]["natnet_version"], "2.9.0.0");
  EXPECT_EQ(r.packets[1]["frame"]["frame_number"], 11823217);
  EXPECT_EQ(r.packets[2]["frame"]["frame_number"], 11823218);  // reassembled from 3 fragments
  EXPECT_EQ(r.packets[2]["natnet_version"], "2.9.0.0");        // taken from the SERVERINFO
  EXPECT_NEAR(r.packets[1]["time"].get<double>(), 1700000001.25, 1e-6);
  for (const auto& p : r.packets) {
    EXPECT_FALSE(p.contains("error")) << p.dump();
  }
  std::vector<std::string> kinds;
  for (const auto& p : r.problems) {
    kinds.push_back(p.kind);
  }
  std::vector<std::string> expected;
  if (dlt != DLT_RAW) {
    expected.push_back("not_ipv4");
  }
  expected.insert(expected.end(),
                  {"fragment", "truncated"});  // overlapping fragments; cut by snap length
  EXPECT_EQ(kinds, expected);
}

class EveryLinkType : public ::testing::TestWithParam<int> {};

TEST_P(EveryLinkType, PcapReplaysTheRealPackets) {
  const int dlt = GetParam();
  const auto path = write_pcap(dlt, scenario(dlt), "natnet-" + std::to_string(dlt));
  expect_scenario(replay(path), dlt);
  std::filesystem::remove(path);
}

TEST_P(EveryLinkType, PcapngReplaysTheRealPackets) {
  const int dlt = GetParam();
  const auto path = write_pcapng(dlt, scenario(dlt), "natnet-" + std::to_string(dlt));
  expect_scenario(replay(path), dlt);
  std::filesystem::remove(path);
}

INSTANTIATE_TEST_SUITE_P(NatNet, EveryLinkType,
                         ::testing::Values(DLT_EN10MB, DLT_LINUX_SLL, DLT_LINUX_SLL2, DLT_RAW,
                                           DLT_NULL),
                         [](const ::testing::TestParamInfo<int>& p) {
                           return "dlt" + std::to_string(p.param);
                         });

TEST(NatNetPcap, UnsupportedLinkTypeAndMissingFileAreClearErrors) {
  Capture c;
  c.add(Bytes(40, 0));
  const auto path = write_pcap(DLT_IEEE802_11, c, "natnet-wifi");
  std::string error;
  EXPECT_FALSE(read_capture(
      path.string(), {}, [](const Datagram&) {}, [](const CaptureProblem&) {}, error));
  EXPECT_NE(error.find("is not supported"), std::string::npos) << error;
  std::filesystem::remove(path);
  EXPECT_FALSE(read_capture(
      "/nonexistent.pcap", {}, [](const Datagram&) {}, [](const CaptureProblem&) {}, error));
  EXPECT_FALSE(error.empty());
}

TEST(NatNetPcap, ReassemblerHandlesOrderAndRejectsNonsense) {
  Reassembler r;
  const Bytes a(16, 1);
  const Bytes b(5, 2);
  auto x = r.add(1, 2, 9, 17, 16, false, b, 0);  // last piece first
  EXPECT_FALSE(x.complete);
  EXPECT_TRUE(x.problem.empty());
  x = r.add(1, 2, 9, 17, 0, true, a, 0);
  ASSERT_TRUE(x.complete);
  EXPECT_EQ(x.payload.size(), 21U);
  EXPECT_EQ(x.payload[20], 2);
  EXPECT_FALSE(
      r.add(1, 2, 10, 17, 0, true, Bytes(7, 0), 0).problem.empty());  // not a multiple of 8
  EXPECT_FALSE(
      r.add(1, 2, 11, 17, 65528, false, Bytes(16, 0), 0).problem.empty());  // beyond 64 KiB
  EXPECT_TRUE(r.add(1, 2, 12, 17, 0, true, Bytes(8, 0), 0).problem.empty());
  EXPECT_EQ(r.expire(40.0).size(), 1U);  // never completed
}

// The command-line tool on a capture and on nonsense: JSON lines, a clear exit status.
TEST(NatNetCli, DumpsACaptureAndNeverCrashes) {
  const auto tool =
      std::filesystem::path(HOVERLINK_BINARY_DIR) / "daemon" / "natnet" / "hoverlink-natnet";
  ASSERT_TRUE(std::filesystem::exists(tool)) << tool;
  const auto path = write_pcap(DLT_EN10MB, scenario(DLT_EN10MB), "natnet-cli");
  auto run = [&](const std::string& args, int& status) {
    std::string out;
    FILE* p = ::popen((tool.string() + " " + args + " 2>/dev/null").c_str(), "r");
    char buf[4096];
    std::size_t n = 0;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) {
      out.append(buf, n);
    }
    status = ::pclose(p);
    return out;
  };
  int status = 0;
  const std::string out = run("dump --pcap " + path.string(), status);
  std::vector<json> lines;
  std::size_t start = 0;
  for (std::size_t nl = out.find('\n'); nl != std::string::npos;
       start = nl + 1, nl = out.find('\n', start)) {
    lines.push_back(json::parse(out.substr(start, nl - start)));
  }
  ASSERT_EQ(lines.size(), 6U) << out;  // 3 packets and 3 problems
  EXPECT_EQ(lines[0]["message"], "server_info");
  EXPECT_EQ(lines[1]["frame"]["rigid_bodies"].size(), 1U);
  EXPECT_NE(WEXITSTATUS(status), 0);  // problems were reported
  std::filesystem::remove(path);
  // A file of garbage as a datagram, with and without a version.
  const auto junk =
      std::filesystem::temp_directory_path() / ("natnet-junk-" + std::to_string(::getpid()));
  { write_bytes(junk, {7, 0, 4, 0, 0xFF, 0xFF, 0xFF, 0xFF}); }
  const std::string e = run("dump --version 4.1 " + junk.string(), status);
  EXPECT_EQ(WEXITSTATUS(status), 1);
  EXPECT_EQ(json::parse(e)["error"]["kind"], "truncated");
  const std::string g = run("dump --pcap " + junk.string(), status);
  EXPECT_EQ(WEXITSTATUS(status), 1);
  EXPECT_EQ(json::parse(g)["error"]["kind"], "capture");
  std::filesystem::remove(junk);
  // The real datagram files, each decoded in order with no error: exit 0.
  const std::string dir = std::string(HOVERLINK_FIXTURES_DIR) + "/natnet-v2/";
  const std::string ok = run("dump " + dir + "frame-motive-1.5.0-000.bin " + dir +
                                 "frame-motive-1.5.0-001.bin " + dir + "frame-motive-1.5.0-002.bin",
                             status);
  EXPECT_EQ(WEXITSTATUS(status), 0) << ok;
}

}  // namespace
}  // namespace hoverlink::natnet::tool
