// Capture replay: the UDP datagrams in a pcap or pcapng file (libpcap), with their link
// layer (Ethernet with VLAN tags, Linux cooked SLL and SLL2, raw IPv4, BSD loopback) and IPv4
// fragments reassembled. Everything that cannot be used is reported, never skipped silently.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <tuple>
#include <vector>

namespace hoverlink::natnet::tool {

struct Datagram {
  std::size_t frame_index = 0;  // 1-based packet number in the capture (the last fragment's)
  double time_s = 0;            // capture timestamp, s since the epoch
  std::string source;           // "a.b.c.d:port"
  std::string destination;
  std::uint16_t source_port = 0;
  std::uint16_t destination_port = 0;
  std::span<const std::uint8_t> payload;  // valid during the callback
};

struct CaptureProblem {
  std::size_t frame_index = 0;
  double time_s = 0;
  std::string
      kind;  // "link_type", "truncated", "not_ipv4", "ip_header", "fragment", "udp_header", ...
  std::string message;
};

struct CaptureOptions {
  std::vector<std::uint16_t> ports = {1510,
                                      1511};  // either port matches; empty = every UDP datagram
};

// IPv4 reassembly of fragmented UDP datagrams (RFC 791 offsets; overlaps rejected). Bounded:
// at most 64 datagrams in flight, each at most 65535 bytes; one not complete within 30 s of
// capture time is dropped and reported.
class Reassembler {
 public:
  struct Result {
    bool complete = false;
    std::vector<std::uint8_t> payload;  // the whole IP payload once complete
    std::string problem;                // non-empty: this fragment was rejected
  };
  Result add(std::uint32_t src, std::uint32_t dst, std::uint16_t id, std::uint8_t protocol,
             std::size_t offset, bool more, std::span<const std::uint8_t> data, double time_s);
  // Datagrams older than 30 s at `now_s`, removed (their descriptions for the report).
  std::vector<std::string> expire(double now_s, bool all = false);

 private:
  struct Pending {
    std::vector<std::uint8_t> data;
    std::vector<std::pair<std::size_t, std::size_t>> pieces;  // [begin, end)
    std::optional<std::size_t> total;
    double first_s = 0;
  };
  std::map<std::tuple<std::uint32_t, std::uint32_t, std::uint16_t, std::uint8_t>, Pending> pending_;
};

// Decodes one captured link-layer frame of link type `dlt` (pcap DLT_* value).
// Calls on_datagram for a UDP datagram on a matching port, on_problem when the frame is not
// usable; non-UDP IPv4 and UDP on other ports are ignored (counted in `ignored`).
class LinkDecoder {
 public:
  LinkDecoder(int dlt, CaptureOptions options) : dlt_(dlt), options_(std::move(options)) {}
  void frame(std::size_t index, double time_s, std::span<const std::uint8_t> bytes,
             std::size_t original_length, const std::function<void(const Datagram&)>& on_datagram,
             const std::function<void(const CaptureProblem&)>& on_problem);
  void finish(const std::function<void(const CaptureProblem&)>& on_problem);
  [[nodiscard]] std::size_t ignored() const { return ignored_; }
  static bool supported(int dlt);

 private:
  void ipv4(std::size_t index, double time_s, std::span<const std::uint8_t> ip,
            const std::function<void(const Datagram&)>& on_datagram,
            const std::function<void(const CaptureProblem&)>& on_problem);
  int dlt_;
  CaptureOptions options_;
  Reassembler reassembler_;
  std::size_t ignored_ = 0;
};

// Reads a whole capture file. Returns false with `error` set when the file cannot be opened
// or its link type is not supported.
bool read_capture(const std::string& path, const CaptureOptions& options,
                  const std::function<void(const Datagram&)>& on_datagram,
                  const std::function<void(const CaptureProblem&)>& on_problem, std::string& error);

}  // namespace hoverlink::natnet::tool
