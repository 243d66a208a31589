// The shim on the link: handshake and HELLO rates, forged, altered, replayed and reflected
// frames ignored and counted, TELEMETRY rate and content, and the serial output budget.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>

#include "shim_rig.hpp"

using shimtest::Bytes;
using shimtest::default_params;
using shimtest::Rig;

namespace {

constexpr std::uint8_t ARM = HL_CMD_FLAG_ARM;
constexpr std::uint8_t KILL = HL_CMD_FLAG_KILL;

std::vector<std::uint32_t> times_of(const Rig& rig, std::uint8_t type) {
  std::vector<std::uint32_t> t;
  for (const auto& f : rig.down) {
    if (f.type == type) t.push_back(f.t_ms);
  }
  return t;
}

void fly(Rig& rig) {
  rig.arm();
  rig.run(100, 4.9f, ARM);
  ASSERT_EQ(rig.state(), HL_SHIM_FLYING);
}

// Opens a wire frame (COBS + delimiter), lets `edit` change the inner bytes, recomputes the CRC
// (as an attacker can), and closes it again.
Bytes rewrite(const Bytes& wire, const std::function<void(std::vector<std::uint8_t>&)>& edit) {
  std::uint8_t inner[HL_MAX_INNER_FRAME];
  std::size_t n = 0;
  EXPECT_EQ(hl_cobs_decode(wire.data(), wire.size() - 1, inner, sizeof inner, &n), 0);
  std::vector<std::uint8_t> body(inner, inner + n - HL_CRC_SIZE);
  edit(body);
  const std::uint16_t crc = hl_crc16(body.data(), body.size());
  body.push_back(static_cast<std::uint8_t>(crc & 0xFF));
  body.push_back(static_cast<std::uint8_t>(crc >> 8));
  Bytes out(HL_MAX_WIRE_FRAME + 1);
  const std::size_t m = hl_cobs_encode(body.data(), body.size(), out.data(), out.size());
  out.resize(m);
  out.push_back(0x00);
  return out;
}

// The same frame with one bit of its inner bytes flipped and the original CRC kept.
Bytes corrupt(const Bytes& wire, std::size_t index, std::uint8_t mask) {
  std::uint8_t inner[HL_MAX_INNER_FRAME];
  std::size_t n = 0;
  EXPECT_EQ(hl_cobs_decode(wire.data(), wire.size() - 1, inner, sizeof inner, &n), 0);
  inner[index] ^= mask;
  Bytes out(HL_MAX_WIRE_FRAME + 1);
  out.resize(hl_cobs_encode(inner, n, out.data(), out.size()));
  out.push_back(0x00);
  return out;
}

}  // namespace

TEST(ShimLink, HelloFourTimesASecondWithoutASessionOnceWithOne) {
  Rig rig;
  rig.auto_sync = false;
  for (int i = 0; i < 400; ++i) rig.tick();  // 2 s
  auto t = times_of(rig, HL_MSG_HELLO);
  ASSERT_GE(t.size(), 8u);
  EXPECT_EQ(t[0], 10005u);  // at the first loop pass after boot, then every 250 ms
  for (std::size_t i = 2; i < t.size(); ++i) EXPECT_EQ(t[i] - t[i - 1], 250u);
  EXPECT_EQ(rig.last_hello().session_g, 0u);
  EXPECT_EQ(rig.last_hello().state, HL_SHIM_DISARMED);
  rig.auto_sync = true;
  rig.down.clear();
  ASSERT_TRUE(rig.connect());
  for (int i = 0; i < 1000; ++i) rig.tick();  // 5 s
  t = times_of(rig, HL_MSG_HELLO);
  ASSERT_GE(t.size(), 5u);
  // the first HELLO of the session comes at once (it shows the new session_g), then 1 Hz
  for (std::size_t i = 2; i < t.size(); ++i) EXPECT_EQ(t[i] - t[i - 1], 1000u);
  EXPECT_EQ(rig.last_hello().session_g, rig.ground().session_g);
  EXPECT_EQ(rig.shim().counters.sessions, 1u);
}

TEST(ShimLink, FramesBeforeASessionAreRefused) {
  Rig rig;
  rig.auto_sync = false;
  // a ground that believes it has a session the vehicle never agreed to
  hl_link other{};
  hl_link_init(&other, HL_ROLE_GROUND, shimtest::kKey.data(), 0);
  Bytes sync(64);
  sync.resize(hl_link_sync(&other, 0x12345678u, 99u, sync.data(), sync.size()));
  const hl_command c{0.0f, 0.0f, 0.0f, ARM};
  std::uint8_t p[HL_COMMAND_PAYLOAD];
  hl_command_pack(&c, p);
  Bytes cmd(64);
  cmd.resize(hl_link_seal(&other, HL_MSG_COMMAND, p, sizeof p, cmd.data(), cmd.size()));
  rig.feed(sync);  // a challenge never issued: refused
  rig.feed(cmd);
  rig.tick();
  EXPECT_FALSE(rig.shim().link.in_session);
  EXPECT_EQ(rig.shim().link.counters.replays + rig.shim().link.counters.auth_failures, 1u);
  EXPECT_EQ(rig.shim().link.counters.no_session, 1u);
  EXPECT_EQ(rig.shim().counters.commands, 0u);
}

TEST(ShimLink, ForgedFramesAreIgnoredAndCounted) {
  Rig rig;
  fly(rig);
  // the right session, the wrong key
  auto wrong = shimtest::kKey;
  wrong[3] ^= 0x40;
  hl_link forger = rig.ground();
  std::memcpy(forger.key, wrong.data(), sizeof forger.key);
  const hl_command kill{0.0f, 0.0f, 0.0f, KILL};
  std::uint8_t p[HL_COMMAND_PAYLOAD];
  hl_command_pack(&kill, p);
  const std::uint32_t before = rig.shim().link.counters.auth_failures;
  for (int i = 0; i < 10; ++i) {
    Bytes f(64);
    f.resize(hl_link_seal(&forger, HL_MSG_COMMAND, p, sizeof p, f.data(), f.size()));
    rig.feed(f);
    rig.tick();
  }
  EXPECT_EQ(rig.shim().link.counters.auth_failures - before, 10u);
  EXPECT_EQ(rig.state(), HL_SHIM_FLYING);
  EXPECT_EQ(rig.shim().counters.kills, 0u);
  // an altered genuine frame with its CRC recomputed: the MAC catches it
  const Bytes genuine = rig.command_frame(4.9f, 0.0f, 0.0f, ARM);
  const Bytes altered = rewrite(genuine, [](std::vector<std::uint8_t>& b) { b[3 + 6] |= KILL; });
  rig.feed(altered);
  rig.tick();
  EXPECT_EQ(rig.shim().link.counters.auth_failures - before, 11u);
  EXPECT_EQ(rig.state(), HL_SHIM_FLYING);
  // a bit flipped on the line: the CRC catches it
  const Bytes noisy = corrupt(rig.command_frame(4.9f, 0.0f, 0.0f, ARM | KILL), 3 + 6, 0x01);
  rig.feed(noisy);
  rig.tick();
  EXPECT_EQ(rig.shim().link.counters.crc_failures, 1u);
  EXPECT_EQ(rig.state(), HL_SHIM_FLYING);
  // the telemetry shows them
  rig.run(200, 4.9f, ARM);
  const auto t = rig.telemetry();
  ASSERT_FALSE(t.empty());
  EXPECT_EQ(t.back().auth_failures, rig.shim().link.counters.auth_failures);
  EXPECT_EQ(t.back().crc_failures, 1u);
}

TEST(ShimLink, ReplayedFramesAreIgnoredAndCounted) {
  Rig rig;
  fly(rig);
  const Bytes kill = rig.command_frame(0.0f, 0.0f, 0.0f, KILL);
  rig.feed(kill);
  rig.tick();
  ASSERT_EQ(rig.state(), HL_SHIM_LANDED);
  rig.run(100, 0.0f, 0);
  rig.run(100, 0.0f, ARM);
  rig.run(100, 4.9f, ARM);
  ASSERT_EQ(rig.state(), HL_SHIM_FLYING);
  const std::uint32_t replays = rig.shim().link.counters.replays;
  rig.feed(kill);  // recorded and played back
  rig.tick();
  EXPECT_EQ(rig.shim().link.counters.replays - replays, 1u);
  EXPECT_EQ(rig.state(), HL_SHIM_FLYING);
  EXPECT_EQ(rig.shim().counters.kills, 1u);
  // the SYNC that opened the session, replayed: refused, the session is unchanged
  const std::uint32_t session_g = rig.shim().link.session_g;
  rig.feed(rig.last_sync);
  rig.tick();
  EXPECT_EQ(rig.shim().link.counters.replays - replays, 2u);
  EXPECT_EQ(rig.shim().link.session_g, session_g);
}

TEST(ShimLink, FramesOfAnEarlierSessionAreRefused) {
  Rig rig;
  fly(rig);
  const Bytes old_kill = rig.command_frame(0.0f, 0.0f, 0.0f, KILL);  // never delivered
  // a new daemon: new session while flying (the flight state does not change)
  hl_link_init(&rig.ground(), HL_ROLE_GROUND, shimtest::kKey.data(), 0);
  for (int i = 0;
       i < 250 && !(rig.ground().in_session && rig.shim().link.session_g == rig.ground().session_g);
       ++i) {
    rig.tick();
  }
  ASSERT_EQ(rig.shim().link.session_g, rig.ground().session_g);
  const std::uint32_t auth = rig.shim().link.counters.auth_failures;
  rig.feed(old_kill);
  rig.tick();
  EXPECT_EQ(rig.shim().link.counters.auth_failures - auth, 1u);
  EXPECT_EQ(rig.shim().counters.kills, 0u);
  EXPECT_EQ(rig.shim().counters.sessions, 2u);
}

TEST(ShimLink, ReflectedFramesAreRefused) {
  Rig rig;
  rig.ready();
  rig.drain_downlink = false;
  for (int i = 0; i < 40; ++i) rig.tick();
  std::uint8_t buf[512];
  const std::size_t n = hl_host_serial_take(rig.v(), buf, sizeof buf);
  ASSERT_GT(n, 0u);
  const std::uint32_t malformed = rig.shim().link.counters.malformed;
  rig.feed(Bytes(buf, buf + n));  // the vehicle's own frames sent back to it
  rig.tick();
  EXPECT_GT(rig.shim().link.counters.malformed, malformed);  // wrong direction
}

TEST(ShimLink, ResynchronisesAfterLineNoise) {
  Rig rig;
  rig.ready();
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> byte(0, 255);
  Bytes noise(300);
  for (auto& b : noise) b = static_cast<std::uint8_t>(byte(rng));
  rig.feed(noise);
  rig.tick();
  rig.tick();
  const std::uint32_t accepted = rig.shim().counters.commands;
  rig.feed({0x00});
  rig.command(0.0f, 0);
  rig.tick();
  EXPECT_EQ(rig.shim().counters.commands, accepted + 1);
}

TEST(ShimLink, TelemetryAtItsRateWithTheVehicleState) {
  Rig rig;
  fly(rig);
  rig.plant = nullptr;
  rig.imu_.phi = 0.1234f;
  rig.imu_.theta = -0.0567f;
  rig.imu_.psi = 1.5f;
  rig.imu_.p = 0.25f;
  rig.imu_.q = -0.5f;
  rig.imu_.r = 0.125f;
  hl_host_set_battery(rig.v(), 11.1f);
  rig.down.clear();
  rig.sync_commands();
  rig.run(2000, 4.9f, ARM);
  const auto t = times_of(rig, HL_MSG_TELEMETRY);
  ASSERT_GE(t.size(), 39u);
  ASSERT_LE(t.size(), 41u);  // TELEMETRY_RATE_HZ = 20
  for (std::size_t i = 1; i < t.size(); ++i) EXPECT_EQ(t[i] - t[i - 1], 50u);
  const hl_telemetry m = rig.telemetry().back();
  EXPECT_NEAR(m.roll, 0.1234f, 1e-4f);
  EXPECT_NEAR(m.pitch, -0.0567f, 1e-4f);
  EXPECT_NEAR(m.yaw, 1.5f, 1e-4f);
  EXPECT_NEAR(m.rate_p, 0.25f, 1e-3f);
  EXPECT_NEAR(m.rate_q, -0.5f, 1e-3f);
  EXPECT_NEAR(m.rate_r, 0.125f, 1e-3f);
  EXPECT_NEAR(m.battery_v, 11.1f, 1e-3f);
  const auto pwm = rig.pwm();
  for (int i = 0; i < 4; ++i) EXPECT_EQ(m.pwm_us[i], pwm[static_cast<std::size_t>(i)]);
  EXPECT_EQ(m.state, HL_SHIM_FLYING);
  EXPECT_EQ(m.reason, HL_REASON_THRUST);
  EXPECT_EQ(m.params_generation, 1);
  EXPECT_EQ(m.last_command_seq, rig.shim().cmd_seq);
  EXPECT_EQ(m.frames_accepted, rig.shim().link.counters.frames_accepted & 0xFFFF);
  EXPECT_EQ(rig.down_rejects.size(), 0u);
}

TEST(ShimLink, TelemetryRateFollowsTheParameters) {
  auto p = default_params();
  p[HL_P_TELEMETRY_RATE_HZ] = 50.0f;
  Rig rig;
  rig.ready(p);
  rig.down.clear();
  rig.run(2000, 0.0f, 0);
  const auto t = times_of(rig, HL_MSG_TELEMETRY);
  EXPECT_GE(t.size(), 99u);
  EXPECT_LE(t.size(), 101u);
  EXPECT_EQ(rig.shim().counters.tx_dropped_telemetry, 0u);
}

TEST(ShimLink, OutputNeverExceedsWhatTheLineCarriesAndDropsAreCounted) {
  // 50 Hz TELEMETRY (2,400 B/s) plus a PARAMS_ACK for each of 200 pages a second (3,400 B/s):
  // more than the 3,840 B/s the line carries
  auto p = default_params();
  p[HL_P_TELEMETRY_RATE_HZ] = 50.0f;
  Rig rig;
  rig.ready(p);
  rig.down.clear();
  const hl_shim_counters c0 = rig.shim().counters;
  std::uint32_t fed = 0;
  for (std::uint32_t t = 0; t < 10000; t += 5) {
    if (t % 50 == 0) {
      rig.command(0.0f, 0);
      for (int k = 0; k < 10; ++k) {
        rig.feed(rig.set_page_frame(1, 5, p));  // a resend: APPLIED
        ++fed;
      }
    }
    rig.tick();
  }
  const hl_shim_counters& c = rig.shim().counters;
  const std::uint32_t bytes = c.tx_bytes - c0.tx_bytes;
  EXPECT_LE(bytes, 10u * HL_SHIM_LINE_BYTES_PER_S + HL_SHIM_TX_BURST_BYTES);
  EXPECT_GT(bytes, 9u * HL_SHIM_LINE_BYTES_PER_S);  // and the line is used
  const auto count = [&](std::uint8_t type) {
    return static_cast<std::uint32_t>(times_of(rig, type).size());
  };
  const std::uint32_t tlm_dropped = c.tx_dropped_telemetry - c0.tx_dropped_telemetry;
  const std::uint32_t ack_dropped = c.tx_dropped_ack - c0.tx_dropped_ack;
  EXPECT_GT(tlm_dropped + ack_dropped, 100u);
  // every due frame is accounted for: sent or counted as dropped
  EXPECT_NEAR(static_cast<double>(count(HL_MSG_TELEMETRY) + tlm_dropped), 500.0, 2.0);
  EXPECT_NEAR(static_cast<double>(count(HL_MSG_PARAMS_ACK) + ack_dropped), fed, HL_SHIM_ACK_QUEUE);
  EXPECT_GE(count(HL_MSG_HELLO) + (c.tx_dropped_hello - c0.tx_dropped_hello), 9u);
  // and the bytes within any 1 s window never exceed the line's rate plus the burst
  std::vector<std::pair<std::uint32_t, std::size_t>> tx;
  for (const auto& f : rig.down) tx.emplace_back(f.t_ms, f.wire_len);
  for (std::size_t i = 0; i < tx.size(); ++i) {
    std::size_t sum = 0;
    for (std::size_t j = i; j < tx.size() && tx[j].first - tx[i].first < 1000u; ++j) {
      sum += tx[j].second;
    }
    ASSERT_LE(sum, HL_SHIM_LINE_BYTES_PER_S + HL_SHIM_TX_BURST_BYTES);
  }
}

TEST(ShimLink, ASlowSerialPortNeverGetsPartialFrames) {
  Rig rig;
  rig.ready();
  hl_host_set_tx_capacity(rig.v(), 40);  // smaller than a TELEMETRY frame
  rig.drain_downlink = false;
  rig.run(1000, 0.0f, 0);
  rig.drain_downlink = true;
  rig.pump();
  EXPECT_TRUE(rig.down_rejects.empty());
  EXPECT_GT(rig.shim().counters.tx_dropped_telemetry, 15u);  // they could not be written
  EXPECT_EQ(rig.shim().counters.tx_short_writes, 0u);
  hl_host_set_tx_capacity(rig.v(), HL_HOST_TX_CAPACITY);
  rig.down.clear();
  rig.run(500, 0.0f, 0);
  EXPECT_GE(rig.telemetry().size(), 9u);  // flowing again
}

TEST(ShimLink, EveryParamsPageGetsAnAckEvenInABurst) {
  Rig rig;
  ASSERT_TRUE(rig.connect());
  const auto p = default_params();
  Bytes burst;
  for (std::uint8_t page = 0; page < HL_PARAM_PAGES; ++page) {
    const Bytes f = rig.set_page_frame(1, page, p);
    burst.insert(burst.end(), f.begin(), f.end());
  }
  rig.feed(burst);  // 270 bytes at once: more than one loop pass reads
  for (int i = 0; i < 100; ++i) rig.tick();
  const auto acks = rig.acks();
  ASSERT_EQ(acks.size(), 6u);
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(acks[i].page, i);
  EXPECT_EQ(acks.back().status, HL_ACK_APPLIED);
}
