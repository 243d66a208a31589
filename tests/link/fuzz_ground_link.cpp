// libFuzzer target: the ground end of the link (GroundLink) as the daemon drives it, with the
// downlink under the fuzzer's control. The input is a script of actions at fuzzer-chosen
// (monotonic) times: raw bytes; frames of a real vehicle endpoint (HELLO, TELEMETRY,
// PARAMS_ACK with arbitrary fields) and frames forged with the key (any type, session, counter
// and payload bytes), each delivered intact, dropped, altered in one byte, truncated or split
// across two reads with time passing between; replays of the last frame; the ground's own
// duties (poll, COMMAND, parameter sets, kill, port state, a sink that refuses); vehicle reboots.
// The ground's frames reach the vehicle endpoint. Key 00..0f and a vehicle of boot_id 42 whose
// first session nonce is 0x5EED0001: the session of tests/vectors, so that the vectors' frames
// (and the protocol fuzzer's seeds) are valid raw bytes here after one HELLO.
//
// Invariants, after every action:
//  - no crash, exception or UB (ASan, UBSan); every counter of LinkHealth only grows;
//  - every block received is judged once: the ground receiver's per-block counters sum to the
//    blocks an independent collector sees complete (each rejected input counted exactly once),
//    and health().ground_rx is the endpoint's;
//  - the health is finite and sane: ages and times finite, losses in [0, 1], round trips
//    finite, >= 0 and min <= mean <= max, the latest TELEMETRY's floats finite, alive only in a
//    session, parameters never both applied and refused;
//  - the uplink is accounted for: frames written = commands + heartbeats + params + syncs,
//    bytes_sent = their sizes, send_refused = the sink's refusals; each is one whole frame that
//    the vehicle's receiver can decode (no framing, CRC, length or payload verdict).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include "../fuzz/invariant.hpp"
#include "hoverlink/protocol.hpp"
#include "link/ground_link.hpp"

namespace {

using hoverlink::fuzz::require;

using namespace hoverlink;
using Bytes = std::vector<std::uint8_t>;

const protocol::Key kKey = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
constexpr std::uint32_t kBootId = 42;
constexpr std::uint32_t kFirstNonce = 0x5EED0001u;
constexpr int kMaxActions = 3000;

struct Reader {
  const std::uint8_t* p;
  std::size_t n;
  std::uint8_t byte() {
    if (n == 0) {
      return 0;
    }
    --n;
    return *p++;
  }
  std::uint16_t u16() { return static_cast<std::uint16_t>(byte() | (byte() << 8)); }
  std::uint32_t u32() { return u16() | (static_cast<std::uint32_t>(u16()) << 16); }
  Bytes bytes(std::size_t k) {
    Bytes b;
    while (k-- > 0 && n > 0) {
      b.push_back(byte());
    }
    return b;
  }
  // A float from two bytes: ordinary values mostly, sometimes infinity or NaN.
  float value(float scale) {
    const auto raw = static_cast<std::int16_t>(u16());
    if (raw == INT16_MIN) {
      return NAN;
    }
    if (raw == INT16_MAX) {
      return INFINITY;
    }
    return static_cast<float>(raw) * scale;
  }
};

// Sees the same bytes as the ground's receiver and counts completed blocks (link.c's collector:
// a non-empty block at its delimiter, an overflow once per oversize run).
struct BlockCounter {
  std::size_t len = 0;
  bool discarding = false;
  std::uint64_t verdicts = 0;
  void feed(std::uint8_t b) {
    if (b == 0) {
      if (!discarding && len > 0) {
        ++verdicts;
      }
      len = 0;
      discarding = false;
    } else if (!discarding) {
      if (len >= HL_MAX_WIRE_FRAME) {
        ++verdicts;
        len = 0;
        discarding = true;
      } else {
        ++len;
      }
    }
  }
};

class Harness {
 public:
  explicit Harness(double t0)
      : now_(t0),
        ground_(config(), [this] { return next_nonce(); }),
        vehicle_(protocol::Role::vehicle, kKey, kBootId) {
    ground_.on_event = [](const std::string& text) {
      require(!text.empty(), "an event says what");
    };
    ground_.on_telemetry = [this](const protocol::Telemetry& t, double now_s) {
      require(now_s == now_ && std::isfinite(t.battery_v), "a TELEMETRY hook call");
    };
  }

  void run(Reader& in) {
    const std::uint8_t setup = in.byte();
    ground_.on_port_state((setup & 1u) == 0, now_);
    if (setup & 2u) {
      set_params(in);
    }
    check();
    for (int steps = 0; in.n > 0 && steps < kMaxActions; ++steps) {
      act(in);
      check();
    }
  }

 private:
  static link::GroundLinkConfig config() {
    link::GroundLinkConfig c;
    c.key = kKey;
    return c;
  }

  std::uint32_t next_nonce() {
    if (nonces_++ == 0) {
      return kFirstNonce;
    }
    lcg_ = lcg_ * 1664525u + 1013904223u;
    return lcg_;
  }

  link::FrameSink sink() {
    return [this](std::span<const std::uint8_t> frame) {
      if (refuse_) {
        ++refused_;
        return false;
      }
      ++written_;
      written_bytes_ += frame.size();
      uplink(frame);
      return true;
    };
  }

  // A frame the ground wrote: one whole frame, decodable by the vehicle's receiver.
  void uplink(std::span<const std::uint8_t> frame) {
    require(!frame.empty() && frame.size() <= protocol::max_frame_size, "uplink frame size");
    require(frame.back() == 0 &&
                std::find(frame.begin(), frame.end() - 1, std::uint8_t{0}) == frame.end() - 1,
            "an uplink frame is one block and its delimiter");
    if (!connected_) {
      return;
    }
    const auto r = vehicle_.open(frame.first(frame.size() - 1));
    require(r.has_value(), "the vehicle judges an uplink frame");
    using S = protocol::RxStatus;
    require(r->status != S::framing && r->status != S::oversize && r->status != S::crc &&
                r->status != S::malformed && r->status != S::invalid_payload,
            "an uplink frame is well formed");
  }

  void feed(std::span<const std::uint8_t> bytes) {
    for (const auto b : bytes) {
      blocks_.feed(b);
    }
    ground_.on_bytes(bytes, now_, sink());
  }

  void advance(double dt) {
    now_ += dt;
    ground_.poll(now_, sink());
  }

  // Delivers a frame the way the fuzzer says: intact, dropped, altered, truncated or split.
  void deliver(Reader& in, std::span<const std::uint8_t> frame) {
    if (frame.empty()) {
      return;
    }
    last_.assign(frame.begin(), frame.end());
    Bytes b(frame.begin(), frame.end());
    switch (in.byte() % 8) {
      case 0:
      case 1:
      case 2:
        break;
      case 3:  // lost on the radio
        return;
      case 4: {  // one byte altered (the delimiter too, sometimes)
        const std::size_t at = in.byte() % b.size();
        b[at] = static_cast<std::uint8_t>(b[at] ^ (in.byte() | 1u));
        break;
      }
      case 5:  // cut short, then whatever follows
        b.resize(in.byte() % b.size());
        break;
      case 6: {  // split across two reads, time passing between
        const std::size_t at = in.byte() % b.size();
        feed(std::span(b).first(at));
        advance(in.byte() * 1e-3);
        feed(std::span(b).subspan(at));
        return;
      }
      default:  // garbage in front
        b.insert(b.begin(), in.byte());
        break;
    }
    feed(b);
  }

  void set_params(Reader& in) {
    link::OnboardParams p{};
    p.fill(1.0f);
    p[in.byte() % p.size()] = in.value(0.01f);
    ground_.set_params(p);
  }

  void act(Reader& in) {
    protocol::FrameBuffer buffer{};
    const std::uint8_t op = in.byte();
    switch (op % 10) {
      case 0:  // time passes: up to 6.5 s, then the ground's periodic duties
        advance(in.u16() * 1e-4);
        break;
      case 1: {  // raw bytes
        const Bytes b = in.bytes(in.byte());
        feed(b);
        break;
      }
      case 2: {  // the vehicle's HELLO (a state out of range is refused by the endpoint)
        const auto sent = vehicle_.send_hello(static_cast<hl_shim_state>(in.byte() % 6), buffer);
        deliver(in, sent.frame);
        break;
      }
      case 3: {  // the vehicle's TELEMETRY, arbitrary fields (refused unless in a session)
        protocol::Telemetry t{};
        t.roll = in.value(1e-3f);
        t.pitch = in.value(1e-3f);
        t.yaw = in.value(1e-3f);
        t.rate_p = in.value(1e-2f);
        t.rate_q = in.value(1e-2f);
        t.rate_r = in.value(1e-2f);
        for (auto& pwm : t.pwm_us) {
          pwm = in.u16();
        }
        t.battery_v = in.value(1e-3f);
        t.state = in.byte() % 6;
        t.reason = in.byte() % 17;
        const std::uint8_t echo = in.byte();
        // Mostly the seq of a COMMAND the ground sent (a round trip), else anything.
        t.last_command_seq =
            (echo & 1u) != 0
                ? static_cast<std::uint16_t>(ground_.endpoint().tx_counter() - 1u - (echo >> 1))
                : in.u16();
        t.frames_accepted = in.u16();
        t.crc_failures = in.u16();
        t.auth_failures = in.u16();
        t.replays = in.u16();
        t.gaps = in.u16();
        t.malformed = in.byte();
        t.params_generation = in.byte();
        deliver(in, vehicle_.send(t, buffer).frame);
        break;
      }
      case 4: {  // the vehicle's PARAMS_ACK, arbitrary fields
        protocol::ParamsAck a{};
        const std::uint8_t g = in.byte();
        a.generation = (g & 1u) != 0 ? ground_.health().params.generation : g;
        a.page = in.byte() % 8;
        a.status = in.byte() % 6;
        a.bad_slot = in.byte();
        a.received_mask = in.u16();
        deliver(in, vehicle_.send(a, buffer).frame);
        break;
      }
      case 5: {  // a forged frame: any type, session, counter and payload, sealed with the key
        static constexpr std::uint8_t kTypes[] = {HL_MSG_TELEMETRY, HL_MSG_PARAMS_ACK, HL_MSG_HELLO,
                                                  HL_MSG_SYNC,      HL_MSG_COMMAND,    0x1F};
        const std::uint8_t sel = in.byte();
        const std::uint8_t type = kTypes[sel % std::size(kTypes)];
        std::uint32_t sv = ground_.endpoint().session_v();
        std::uint32_t sg = ground_.endpoint().session_g();
        if ((sel & 0x80u) != 0) {
          sv = in.u32();
          sg = in.u32();
        }
        // Near the receiver's last counter (the future, a replay, the past) or anywhere.
        const auto delta = static_cast<std::int16_t>(in.u16());
        std::uint32_t counter = ground_.endpoint().rx_last() + static_cast<std::uint32_t>(delta);
        if (type == HL_MSG_HELLO) {
          sv = sg = 0;
          counter &= 0xFFFFu;
        } else if ((sel & 0x40u) != 0) {
          counter = in.u32();
        }
        const int size = hl_payload_size(type);
        Bytes payload = in.bytes(size < 0 ? 0u : static_cast<std::size_t>(size));
        payload.resize(size < 0 ? 0u : static_cast<std::size_t>(size));
        const std::size_t n = hl_frame_encode(kKey.data(), sv, sg, counter, type, payload.data(),
                                              payload.size(), buffer.data(), buffer.size());
        deliver(in, std::span(buffer).first(n));
        break;
      }
      case 6: {  // the ground's own doings
        const std::uint8_t what = in.byte();
        switch (what % 6) {
          case 0: {
            protocol::Command c{};
            c.thrust_n = in.value(1e-3f);
            c.tau_phi = in.value(1e-3f);
            c.tau_theta = in.value(1e-3f);
            c.flags = in.byte();
            (void)ground_.send_command(c, now_, sink());
            break;
          }
          case 1:
            set_params(in);
            break;
          case 2:
            ground_.set_kill((what & 0x80u) != 0);
            break;
          case 3:
            ground_.on_port_state((what & 0x80u) != 0, now_);
            break;
          case 4:
            refuse_ = (what & 0x80u) != 0;
            break;
          default:
            connected_ = (what & 0x80u) != 0;
            break;
        }
        break;
      }
      case 7:  // the last frame again (a replay, or a duplicate from the radio)
        feed(last_);
        break;
      case 8:  // the vehicle reboots: a new boot id, no session
        vehicle_ = protocol::Endpoint(protocol::Role::vehicle, kKey, in.u32());
        break;
      default:  // a short silence, as between the daemon's reads
        advance(in.byte() * 1e-3);
        break;
    }
  }

  template <typename T>
  static void grows(T now, T before, const char* what) {
    require(now >= before, what);
  }

  void check() {
    const link::LinkHealth& h = ground_.health(now_);
    const auto& rx = h.ground_rx;
    const auto& ep = ground_.endpoint().counters();
    require(std::memcmp(&rx, &ep, sizeof rx) == 0, "health().ground_rx is the endpoint's");
    require(protocol::blocks_judged(rx) == blocks_.verdicts, "every block is judged once");
    require(h.hellos_ignored <= h.hellos_received, "only a received HELLO is ignored");

    grows(rx.frames_accepted, prev_.ground_rx.frames_accepted, "frames_accepted grows");
    grows(rx.framing_errors, prev_.ground_rx.framing_errors, "framing_errors grows");
    grows(rx.oversize, prev_.ground_rx.oversize, "oversize grows");
    grows(rx.crc_failures, prev_.ground_rx.crc_failures, "crc_failures grows");
    grows(rx.malformed, prev_.ground_rx.malformed, "malformed grows");
    grows(rx.auth_failures, prev_.ground_rx.auth_failures, "auth_failures grows");
    grows(rx.replays, prev_.ground_rx.replays, "replays grows");
    grows(rx.no_session, prev_.ground_rx.no_session, "no_session grows");
    grows(rx.invalid_payload, prev_.ground_rx.invalid_payload, "invalid_payload grows");
    grows(rx.gaps, prev_.ground_rx.gaps, "gaps grows");
    grows(h.sessions, prev_.sessions, "sessions grows");
    grows(h.commands_sent, prev_.commands_sent, "commands_sent grows");
    grows(h.heartbeats_sent, prev_.heartbeats_sent, "heartbeats_sent grows");
    grows(h.params_sent, prev_.params_sent, "params_sent grows");
    grows(h.syncs_sent, prev_.syncs_sent, "syncs_sent grows");
    grows(h.bytes_sent, prev_.bytes_sent, "bytes_sent grows");
    grows(h.send_refused, prev_.send_refused, "send_refused grows");
    grows(h.encode_failures, prev_.encode_failures, "encode_failures grows");
    grows(h.saturated_commands, prev_.saturated_commands, "saturated_commands grows");
    grows(h.telemetry_received, prev_.telemetry_received, "telemetry_received grows");
    grows(h.hellos_received, prev_.hellos_received, "hellos_received grows");
    grows(h.hellos_ignored, prev_.hellos_ignored, "hellos_ignored grows");
    grows(h.acks_received, prev_.acks_received, "acks_received grows");
    grows(h.vehicle_rx.accepted, prev_.vehicle_rx.accepted, "vehicle accepted grows");
    grows(h.vehicle_rx.crc_failures, prev_.vehicle_rx.crc_failures, "vehicle crc grows");
    grows(h.vehicle_rx.auth_failures, prev_.vehicle_rx.auth_failures, "vehicle auth grows");
    grows(h.vehicle_rx.replays, prev_.vehicle_rx.replays, "vehicle replays grows");
    grows(h.vehicle_rx.gaps, prev_.vehicle_rx.gaps, "vehicle gaps grows");
    grows(h.vehicle_rx.malformed, prev_.vehicle_rx.malformed, "vehicle malformed grows");
    grows(h.rtt.samples, prev_.rtt.samples, "rtt samples grow");

    require(h.commands_sent + h.heartbeats_sent + h.params_sent + h.syncs_sent == written_,
            "every frame written is counted under its type");
    require(h.bytes_sent == written_bytes_, "bytes_sent is what the sink took");
    require(h.send_refused == refused_, "send_refused is what the sink refused");

    require(std::isfinite(h.last_downlink_s) && std::isfinite(h.downlink_age_s) &&
                std::isfinite(h.telemetry_time_s),
            "times finite");
    require(h.uplink_loss >= 0.0 && h.uplink_loss <= 1.0 && h.downlink_loss >= 0.0 &&
                h.downlink_loss <= 1.0,
            "losses in [0, 1]");
    require(!h.alive || h.in_session, "alive only in a session");
    require(h.in_session == ground_.endpoint().in_session(), "in_session is the endpoint's");
    require(!h.in_session || h.session_g == ground_.endpoint().session_g(),
            "session_g is the endpoint's");
    require(!(h.params.applied && h.params.refused), "parameters not both applied and refused");
    require(!h.params.refused || !h.params.refusal.empty(), "a refusal says why");
    require(h.telemetry.has_value() == (h.telemetry_received > 0), "latest telemetry kept");
    if (h.telemetry) {
      const auto& t = *h.telemetry;
      require(std::isfinite(t.roll) && std::isfinite(t.pitch) && std::isfinite(t.yaw) &&
                  std::isfinite(t.rate_p) && std::isfinite(t.rate_q) && std::isfinite(t.rate_r) &&
                  std::isfinite(t.battery_v),
              "telemetry floats finite");
    }
    if (h.rtt.samples > 0) {
      const auto& r = h.rtt;
      require(std::isfinite(r.last_s) && std::isfinite(r.min_s) && std::isfinite(r.max_s) &&
                  std::isfinite(r.mean_s),
              "round trips finite");
      const double eps = 1e-9 * (1.0 + std::fabs(r.max_s));
      require(r.min_s >= 0.0 && r.min_s <= r.last_s && r.last_s <= r.max_s &&
                  r.min_s <= r.mean_s + eps && r.mean_s <= r.max_s + eps,
              "0 <= min <= mean, last <= max");
    }
    prev_ = h;
  }

  double now_;
  std::uint32_t nonces_ = 0;
  std::uint32_t lcg_ = 12345u;
  link::GroundLink ground_;
  protocol::Endpoint vehicle_;
  BlockCounter blocks_;
  Bytes last_;
  bool refuse_ = false;
  bool connected_ = true;
  std::uint64_t written_ = 0, written_bytes_ = 0, refused_ = 0;
  link::LinkHealth prev_{};
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Reader in{data, size};
  const double t0 = in.u16() * 0.01;  // the daemon's clock: seconds since it started
  Harness harness(t0);
  harness.run(in);
  return 0;
}
