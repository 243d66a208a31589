#include "natnet/tool/pcap_reader.hpp"

#include <pcap/pcap.h>

#include <algorithm>
#include <cstring>
#include <memory>

namespace hoverlink::natnet::tool {

namespace {

// Link types by value (pcap/dlt.h), so that DLT_* differences between platforms do not matter.
constexpr int kNull = 0;  // BSD loopback: 4-byte address family, host byte order
constexpr int kEthernet = 1;
constexpr int kRaw12 = 12;  // DLT_RAW on most platforms
constexpr int kRaw14 = 14;  // DLT_RAW on OpenBSD
constexpr int kRaw = 101;   // LINKTYPE_RAW
constexpr int kLoop = 108;  // OpenBSD loopback: family in network byte order
constexpr int kLinuxSll = 113;
constexpr int kIpv4 = 228;
constexpr int kLinuxSll2 = 276;

std::uint16_t be16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>((p[0] << 8) | p[1]);
}
std::uint32_t be32(const std::uint8_t* p) {
  return (static_cast<std::uint32_t>(p[0]) << 24) | (static_cast<std::uint32_t>(p[1]) << 16) |
         (static_cast<std::uint32_t>(p[2]) << 8) | p[3];
}

std::string ip_string(std::uint32_t a) {
  return std::to_string(a >> 24) + "." + std::to_string((a >> 16) & 0xFF) + "." +
         std::to_string((a >> 8) & 0xFF) + "." + std::to_string(a & 0xFF);
}

}  // namespace

Reassembler::Result Reassembler::add(std::uint32_t src, std::uint32_t dst, std::uint16_t id,
                                     std::uint8_t protocol, std::size_t offset, bool more,
                                     std::span<const std::uint8_t> data, double time_s) {
  Result r;
  const std::size_t end = offset + data.size();
  if (end > 65535 - 20) {
    r.problem = "fragment ends beyond the largest IPv4 datagram";
    return r;
  }
  if (more && data.size() % 8 != 0) {
    r.problem = "non-final fragment whose length is not a multiple of 8";
    return r;
  }
  const auto key = std::make_tuple(src, dst, id, protocol);
  auto it = pending_.find(key);
  if (it == pending_.end()) {
    if (pending_.size() >= 64) {
      r.problem = "more than 64 fragmented datagrams in flight";
      return r;
    }
    it = pending_.emplace(key, Pending{}).first;
    it->second.first_s = time_s;
  }
  Pending& p = it->second;
  for (const auto& [b, e] : p.pieces) {
    if (offset < e && b < end) {
      pending_.erase(it);
      r.problem = "overlapping fragments (datagram dropped)";
      return r;
    }
  }
  if (!more) {
    if (p.total && *p.total != end) {
      pending_.erase(it);
      r.problem = "two last fragments (datagram dropped)";
      return r;
    }
    p.total = end;
  }
  if (p.data.size() < end) {
    p.data.resize(end);
  }
  std::copy(data.begin(), data.end(), p.data.begin() + static_cast<std::ptrdiff_t>(offset));
  p.pieces.emplace_back(offset, end);
  std::size_t covered = 0;
  for (const auto& [b, e] : p.pieces) {
    covered += e - b;
  }
  if (p.total && covered == *p.total) {
    if (p.data.size() != *p.total) {
      pending_.erase(it);
      r.problem = "fragment beyond the last fragment (datagram dropped)";
      return r;
    }
    r.complete = true;
    r.payload = std::move(p.data);
    pending_.erase(it);
  }
  return r;
}

std::vector<std::string> Reassembler::expire(double now_s, bool all) {
  std::vector<std::string> gone;
  for (auto it = pending_.begin(); it != pending_.end();) {
    if (all || now_s - it->second.first_s > 30.0) {
      gone.push_back("incomplete fragmented datagram from " + ip_string(std::get<0>(it->first)) +
                     " (IP id " + std::to_string(std::get<2>(it->first)) + ") dropped");
      it = pending_.erase(it);
    } else {
      ++it;
    }
  }
  return gone;
}

bool LinkDecoder::supported(int dlt) {
  switch (dlt) {
    case kNull:
    case kEthernet:
    case kRaw12:
    case kRaw14:
    case kRaw:
    case kLoop:
    case kLinuxSll:
    case kIpv4:
    case kLinuxSll2:
      return true;
    default:
      return false;
  }
}

void LinkDecoder::frame(std::size_t index, double time_s, std::span<const std::uint8_t> b,
                        std::size_t original_length,
                        const std::function<void(const Datagram&)>& on_datagram,
                        const std::function<void(const CaptureProblem&)>& on_problem) {
  auto problem = [&](const char* kind, std::string message) {
    on_problem(CaptureProblem{index, time_s, kind, std::move(message)});
  };
  if (b.size() < original_length) {
    problem("truncated", "captured " + std::to_string(b.size()) + " of " +
                             std::to_string(original_length) +
                             " bytes (capture snap length too small)");
    return;
  }
  std::size_t off = 0;
  std::uint32_t ethertype = 0;
  switch (dlt_) {
    case kEthernet: {
      if (b.size() < 14) {
        problem("link_header", "Ethernet frame shorter than its header");
        return;
      }
      ethertype = be16(b.data() + 12);
      off = 14;
      while ((ethertype == 0x8100 || ethertype == 0x88A8) && b.size() >= off + 4) {  // VLAN tags
        ethertype = be16(b.data() + off + 2);
        off += 4;
      }
      break;
    }
    case kLinuxSll:
      if (b.size() < 16) {
        problem("link_header", "Linux cooked (SLL) frame shorter than its header");
        return;
      }
      ethertype = be16(b.data() + 14);
      off = 16;
      break;
    case kLinuxSll2:
      if (b.size() < 20) {
        problem("link_header", "Linux cooked (SLL2) frame shorter than its header");
        return;
      }
      ethertype = be16(b.data());
      off = 20;
      break;
    case kNull:
    case kLoop: {
      if (b.size() < 4) {
        problem("link_header", "loopback frame shorter than its header");
        return;
      }
      std::uint32_t family = 0;
      if (dlt_ == kLoop) {
        family = be32(b.data());
      } else {
        std::memcpy(&family, b.data(), 4);
        if (family > 0xFFFF) {  // written on a host of the other byte order
          family = be32(b.data());
        }
      }
      // AF_INET is 2 everywhere; AF_INET6 is 10 (Linux), 24, 28 or 30 (the BSDs, macOS).
      ethertype = family == 2                                                      ? 0x0800
                  : (family == 10 || family == 24 || family == 28 || family == 30) ? 0x86DD
                                                                                   : 0;
      off = 4;
      break;
    }
    default:  // raw IP
      if (b.empty() || (b[0] >> 4) != 4) {
        problem("not_ipv4", "raw IP frame that is not IPv4");
        return;
      }
      ethertype = 0x0800;
      break;
  }
  if (ethertype != 0x0800) {
    ++ignored_;
    if (ethertype == 0x86DD) {
      problem("not_ipv4", "IPv6 frame: NatNet capture replay reads IPv4 only");
    }
    return;
  }
  ipv4(index, time_s, b.subspan(off), on_datagram, on_problem);
}

void LinkDecoder::ipv4(std::size_t index, double time_s, std::span<const std::uint8_t> ip,
                       const std::function<void(const Datagram&)>& on_datagram,
                       const std::function<void(const CaptureProblem&)>& on_problem) {
  auto problem = [&](const char* kind, std::string message) {
    on_problem(CaptureProblem{index, time_s, kind, std::move(message)});
  };
  for (const auto& m : reassembler_.expire(time_s)) {
    problem("fragment", m);
  }
  if (ip.size() < 20 || (ip[0] >> 4) != 4) {
    problem("ip_header", "not an IPv4 header");
    return;
  }
  const std::size_t ihl = static_cast<std::size_t>(ip[0] & 0x0F) * 4;
  const std::size_t total = be16(ip.data() + 2);
  if (ihl < 20 || total < ihl || total > ip.size()) {
    problem("ip_header", "IPv4 header length " + std::to_string(ihl) + " / total length " +
                             std::to_string(total) + " do not fit the " +
                             std::to_string(ip.size()) + " captured bytes");
    return;
  }
  if (ip[9] != 17) {
    ++ignored_;
    return;  // not UDP
  }
  const std::uint16_t frag = be16(ip.data() + 6);
  const bool more = (frag & 0x2000) != 0;
  const std::size_t frag_offset = static_cast<std::size_t>(frag & 0x1FFF) * 8;
  const std::uint32_t src = be32(ip.data() + 12);
  const std::uint32_t dst = be32(ip.data() + 16);
  std::span<const std::uint8_t> udp = ip.subspan(ihl, total - ihl);
  std::vector<std::uint8_t> whole;
  if (more || frag_offset != 0) {
    auto r = reassembler_.add(src, dst, be16(ip.data() + 4), ip[9], frag_offset, more, udp, time_s);
    if (!r.problem.empty()) {
      problem("fragment", r.problem);
      return;
    }
    if (!r.complete) {
      return;  // waiting for more fragments
    }
    whole = std::move(r.payload);
    udp = whole;
  }
  if (udp.size() < 8) {
    problem("udp_header", "UDP datagram shorter than its header");
    return;
  }
  const std::uint16_t sport = be16(udp.data());
  const std::uint16_t dport = be16(udp.data() + 2);
  const std::size_t ulen = be16(udp.data() + 4);
  if (ulen < 8 || ulen > udp.size()) {
    problem("udp_header", "UDP length " + std::to_string(ulen) + " does not fit the " +
                              std::to_string(udp.size()) + " bytes of the IP payload");
    return;
  }
  if (!options_.ports.empty() &&
      std::find_if(options_.ports.begin(), options_.ports.end(), [&](std::uint16_t p) {
        return p == sport || p == dport;
      }) == options_.ports.end()) {
    ++ignored_;
    return;
  }
  Datagram d;
  d.frame_index = index;
  d.time_s = time_s;
  d.source = ip_string(src) + ":" + std::to_string(sport);
  d.destination = ip_string(dst) + ":" + std::to_string(dport);
  d.source_port = sport;
  d.destination_port = dport;
  d.payload = udp.subspan(8, ulen - 8);
  on_datagram(d);
}

void LinkDecoder::finish(const std::function<void(const CaptureProblem&)>& on_problem) {
  for (const auto& m : reassembler_.expire(0, true)) {
    on_problem(CaptureProblem{0, 0, "fragment", m});
  }
}

bool read_capture(const std::string& path, const CaptureOptions& options,
                  const std::function<void(const Datagram&)>& on_datagram,
                  const std::function<void(const CaptureProblem&)>& on_problem,
                  std::string& error) {
  char errbuf[PCAP_ERRBUF_SIZE] = {};
  // Nanosecond timestamps where the file has them (pcapng and nanosecond pcap).
  pcap_t* raw =
      pcap_open_offline_with_tstamp_precision(path.c_str(), PCAP_TSTAMP_PRECISION_NANO, errbuf);
  if (raw == nullptr) {
    error = errbuf;
    return false;
  }
  std::unique_ptr<pcap_t, decltype(&pcap_close)> pcap(raw, &pcap_close);
  const int dlt = pcap_datalink(raw);
  if (!LinkDecoder::supported(dlt)) {
    const char* name = pcap_datalink_val_to_name(dlt);
    error = "link type " + std::to_string(dlt) + " (" + (name != nullptr ? name : "unknown") +
            ") is not supported: Ethernet, Linux cooked SLL/SLL2, raw IPv4 and loopback are";
    return false;
  }
  LinkDecoder decoder(dlt, options);
  pcap_pkthdr* header = nullptr;
  const std::uint8_t* data = nullptr;
  std::size_t index = 0;
  int rc = 0;
  while ((rc = pcap_next_ex(raw, &header, &data)) == 1) {
    ++index;
    const double t =
        static_cast<double>(header->ts.tv_sec) + static_cast<double>(header->ts.tv_usec) * 1e-9;
    decoder.frame(index, t, std::span<const std::uint8_t>(data, header->caplen), header->len,
                  on_datagram, on_problem);
  }
  decoder.finish(on_problem);
  if (rc == -1) {
    on_problem(CaptureProblem{index + 1, 0, "file",
                              std::string("capture file damaged: ") + pcap_geterr(raw)});
  }
  return true;
}

}  // namespace hoverlink::natnet::tool
