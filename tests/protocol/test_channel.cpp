// A noisy channel: 1,000,000 frames (COMMAND up, TELEMETRY down, mixed) through a byte error rate
// of 1e-3 (single, double and triple bit errors within a byte, inserted and deleted bytes),
// seeded. Zero corrupted frames may be accepted; every lost frame must be accounted for
// (sent = accepted + gaps); every frame that arrives intact after an intact delimiter must be
// accepted (resynchronisation at the next delimiter); every block must be judged and counted.
#include <gtest/gtest.h>

#include <bit>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <random>

#include "helpers.hpp"
#include "hoverlink/protocol.h"

using hltest::BlockCounter;
using hltest::Bytes;
using hltest::judged;

namespace {

constexpr int kFrames = 1'000'000;
constexpr double kByteErrorRate = 1e-3;

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// The payload of the frame with this counter, derived from it (so nothing needs storing).
void command_for(std::uint32_t counter, std::uint8_t out[HL_COMMAND_PAYLOAD]) {
  const std::uint64_t r = splitmix64(counter);
  const hl_command c{static_cast<float>(r % 20000) * 0.001f,
                     static_cast<float>(static_cast<int>((r >> 16) % 20001) - 10000) * 0.002f,
                     static_cast<float>(static_cast<int>((r >> 32) % 20001) - 10000) * 0.002f,
                     static_cast<std::uint8_t>((r >> 48) & HL_CMD_FLAGS_DEFINED)};
  hl_command_pack(&c, out);
}

void telemetry_for(std::uint32_t counter, std::uint8_t out[HL_TELEMETRY_PAYLOAD]) {
  const std::uint64_t r = splitmix64(0x5A5A5A5A00000000ull | counter);
  hl_telemetry t{};
  t.roll = static_cast<float>(static_cast<int>(r % 6001) - 3000) * 1e-4f;
  t.pitch = static_cast<float>(static_cast<int>((r >> 8) % 6001) - 3000) * 1e-4f;
  t.yaw = static_cast<float>(static_cast<int>((r >> 16) % 60001) - 30000) * 1e-4f;
  t.rate_p = static_cast<float>(static_cast<int>((r >> 24) % 2001) - 1000) * 1e-3f;
  t.rate_q = static_cast<float>(static_cast<int>((r >> 32) % 2001) - 1000) * 1e-3f;
  t.rate_r = static_cast<float>(static_cast<int>((r >> 40) % 2001) - 1000) * 1e-3f;
  for (int i = 0; i < 4; ++i) {
    t.pwm_us[i] = static_cast<std::uint16_t>(1000 + ((r >> (8 * i)) % 1000));
  }
  t.battery_v = 10.0f + static_cast<float>((r >> 48) % 2000) * 1e-3f;
  t.state = static_cast<std::uint8_t>((r >> 56) % 5);
  t.reason = static_cast<std::uint8_t>((r >> 59) % 13);
  t.last_command_seq = static_cast<std::uint16_t>(counter * 3);
  t.frames_accepted = static_cast<std::uint16_t>(counter);
  t.gaps = static_cast<std::uint16_t>(counter >> 4);
  t.malformed = static_cast<std::uint8_t>(counter);
  t.params_generation = 1;
  hl_telemetry_pack(&t, out);
}

// Byte error channel: before each byte, with probability p, one event of five kinds.
class Channel {
 public:
  explicit Channel(std::uint64_t seed) : rng_(seed), skip_(kByteErrorRate) { next_ = skip_(rng_); }

  struct Result {
    bool touched = false;        // an event hit one of the frame's bytes
    bool delimiter_hit = false;  // its final delimiter was flipped or deleted
  };

  Result pass(const std::uint8_t* in, std::size_t n, Bytes& out) {
    Result r;
    out.clear();
    for (std::size_t i = 0; i < n; ++i) {
      if (next_ > 0) {
        --next_;
        out.push_back(in[i]);
        continue;
      }
      next_ = skip_(rng_);
      r.touched = true;
      const unsigned kind = static_cast<unsigned>(rng_() % 5);
      ++events_[kind];
      const bool last = i + 1 == n;
      switch (kind) {
        case 0:
        case 1:
        case 2: {  // flip 1, 2 or 3 distinct bits of this byte
          std::uint8_t mask = 0;
          while (static_cast<unsigned>(std::popcount(mask)) < kind + 1) {
            mask = static_cast<std::uint8_t>(mask | (1u << (rng_() % 8)));
          }
          out.push_back(static_cast<std::uint8_t>(in[i] ^ mask));
          r.delimiter_hit |= last;
          break;
        }
        case 3:  // insert a random byte before this one
          out.push_back(static_cast<std::uint8_t>(rng_()));
          out.push_back(in[i]);
          break;
        default:  // delete this byte
          r.delimiter_hit |= last;
          break;
      }
    }
    return r;
  }

  const std::uint64_t* events() const { return events_; }

 private:
  std::mt19937_64 rng_;
  std::geometric_distribution<long> skip_;
  long next_ = 0;
  std::uint64_t events_[5] = {};
};

struct Direction {
  using PayloadFn = void (*)(std::uint32_t, std::uint8_t*);
  Direction(const char* n, hl_link* s, hl_link* r, std::uint8_t t, std::size_t size, PayloadFn fn,
            std::uint32_t first)
      : name(n),
        sender(s),
        receiver(r),
        type(t),
        payload_size(size),
        payload_for(fn),
        first_counter(first) {}
  const char* name;
  hl_link* sender;
  hl_link* receiver;
  std::uint8_t type;
  std::size_t payload_size;
  PayloadFn payload_for;
  std::uint32_t first_counter;  // first session counter of this direction
  std::uint64_t sent = 0, clean = 0, accepted = 0, corrupted_accepted = 0, clean_lost = 0;
  std::uint32_t last_accepted = 0;
  bool any_accepted = false;
  bool previous_delimiter_ok = true;
  BlockCounter blocks;
};

// Feeds the received bytes; checks every accepted frame against what was sent.
void deliver(Direction& d, const Bytes& bytes) {
  d.blocks.add(bytes);
  for (const std::uint8_t b : bytes) {
    hl_rx_frame f{};
    if (hl_link_receive_byte(d.receiver, b, &f) != HL_RX_OK) {
      continue;
    }
    std::uint8_t expected[64];
    d.payload_for(f.counter, expected);
    const bool right = f.type == d.type && f.payload_len == d.payload_size &&
                       f.counter >= d.first_counter && f.counter < d.sender->tx_counter &&
                       (!d.any_accepted || f.counter > d.last_accepted) &&
                       std::memcmp(f.payload, expected, d.payload_size) == 0;
    if (!right) {
      ++d.corrupted_accepted;
    }
    ++d.accepted;
    d.last_accepted = f.counter;
    d.any_accepted = true;
  }
}

}  // namespace

TEST(ProtocolChannel, MillionFramesThroughByteErrorRate1e3) {
  const auto start = std::chrono::steady_clock::now();
  hltest::Pair p;
  // the handshake's frames (SYNC at the vehicle, HELLO at the ground) came over a clean line
  const hl_link_counters up_before = p.vehicle.counters;
  const hl_link_counters down_before = p.ground.counters;
  Direction up{"uplink", &p.ground, &p.vehicle, HL_MSG_COMMAND, HL_COMMAND_PAYLOAD, command_for, 1};
  Direction down{"downlink",           &p.vehicle,    &p.ground, HL_MSG_TELEMETRY,
                 HL_TELEMETRY_PAYLOAD, telemetry_for, 0};
  Channel up_channel(0xC0FFEE01u), down_channel(0xC0FFEE02u);
  std::mt19937 pick(0xC0FFEE03u);
  std::uint8_t frame[HL_MAX_WIRE_FRAME + 1];
  std::uint8_t payload[64];
  Bytes received;
  received.reserve(128);

  for (int i = 0; i <= kFrames + 1; ++i) {
    // the last two frames go one each way over a clean line, after an idle delimiter, so the
    // tail is accounted for too (a receiver cannot count the loss of a frame after the last)
    const bool tail = i >= kFrames;
    Direction& d = tail ? (i == kFrames ? up : down) : (pick() % 2 == 0 ? up : down);
    Channel& ch = &d == &up ? up_channel : down_channel;
    d.payload_for(d.sender->tx_counter, payload);
    const std::size_t n =
        hl_link_seal(d.sender, d.type, payload, d.payload_size, frame, sizeof frame);
    ASSERT_EQ(n, HL_WIRE_SIZE(d.payload_size));
    ++d.sent;
    Channel::Result r;
    if (tail) {
      received.assign(1, 0x00);
      received.insert(received.end(), frame, frame + n);
    } else {
      r = ch.pass(frame, n, received);
    }
    const bool expect_clean = !r.touched && (d.previous_delimiter_ok || tail);
    const std::uint64_t before = d.accepted;
    deliver(d, received);
    if (expect_clean) {
      ++d.clean;
      if (d.accepted != before + 1 || d.last_accepted != d.sender->tx_counter - 1) {
        ++d.clean_lost;
      }
    }
    d.previous_delimiter_ok = !r.delimiter_hit;
  }

  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::uint64_t* ev = up_channel.events();
  const std::uint64_t* ev2 = down_channel.events();
  std::printf(
      "channel: %d frames in %.2f s; events flip1 %llu flip2 %llu flip3 %llu insert %llu delete "
      "%llu\n",
      kFrames + 2, seconds, static_cast<unsigned long long>(ev[0]) + ev2[0],
      static_cast<unsigned long long>(ev[1]) + ev2[1],
      static_cast<unsigned long long>(ev[2]) + ev2[2],
      static_cast<unsigned long long>(ev[3]) + ev2[3],
      static_cast<unsigned long long>(ev[4]) + ev2[4]);
  for (Direction* d : {&up, &down}) {
    const hl_link_counters& c = d->receiver->counters;
    std::printf(
        "%s: sent %llu, accepted %llu, gaps %u (lost %.3f %%), clean %llu; rejected blocks: "
        "framing %u "
        "oversize %u crc %u malformed %u auth %u replay %u no_session %u invalid %u\n",
        d->name, static_cast<unsigned long long>(d->sent),
        static_cast<unsigned long long>(d->accepted), c.gaps,
        100.0 * static_cast<double>(c.gaps) / static_cast<double>(d->sent),
        static_cast<unsigned long long>(d->clean), c.framing_errors, c.oversize, c.crc_failures,
        c.malformed, c.auth_failures, c.replays, c.no_session, c.invalid_payload);
    SCOPED_TRACE(d->name);
    EXPECT_EQ(d->corrupted_accepted, 0u) << "a corrupted frame was accepted";
    EXPECT_EQ(d->clean_lost, 0u) << "an intact frame after an intact delimiter was lost: no resync";
    // every lost frame is counted: sent = accepted + gaps
    EXPECT_EQ(d->sent, d->accepted + c.gaps);
    // every block was judged and counted once
    const hl_link_counters& before = d == &up ? up_before : down_before;
    EXPECT_EQ(judged(c) - judged(before), d->blocks.blocks);
    EXPECT_EQ(d->accepted, c.frames_accepted - before.frames_accepted);
    // noise is noise: nothing authentic-but-stale, nothing out of session
    EXPECT_EQ(c.replays, 0u);
    EXPECT_EQ(c.no_session, 0u);
    EXPECT_EQ(c.invalid_payload, 0u);
    EXPECT_GT(c.crc_failures, 1000u);
    EXPECT_GT(c.framing_errors, 100u);
    EXPECT_GT(d->clean, d->sent * 9 / 10);
  }
  EXPECT_GT(down.receiver->counters.oversize, 0u);  // merged TELEMETRY frames exceed 64 bytes
}
