// The link (SPEC §2, §4, §7): handshake, sealing, counter reconstruction, the refusal order and
// its counters, replay and forgery accounting, sessions across reboots, and the byte-at-a-time
// receiver under garbage, truncation, bit flips, insertions and deletions.
#include <gtest/gtest.h>
#include <sodium.h>

#include <cstring>
#include <random>

#include "craft.hpp"
#include "helpers.hpp"
#include "hoverlink/protocol.h"

using hltest::BlockCounter;
using hltest::Bytes;
using hltest::Craft;
using hltest::feed;
using hltest::judged;
using hltest::kKey;
using hltest::Pair;
using V = std::vector<hl_rx_status>;

namespace {

Bytes cmd_payload(std::uint8_t flags = 0) {
  return hltest::command_payload(1.0f, 0.1f, -0.1f, flags);
}

Bytes concat(const Bytes& a, const Bytes& b) {
  Bytes r = a;
  r.insert(r.end(), b.begin(), b.end());
  return r;
}

std::uint32_t challenge_from_libsodium(std::uint32_t boot_id, std::uint32_t k) {
  std::uint8_t msg[12] = {'H', 'L', 'C', 'H'};
  hl_put_u32(msg + 4, boot_id);
  hl_put_u32(msg + 8, k);
  std::uint8_t out[8];
  crypto_shorthash(out, msg, sizeof msg, kKey.data());
  return hl_get_u32(out);
}

// Blocks a stream holds as the SPEC splits it.
std::uint64_t reference_blocks(const Bytes& stream) {
  BlockCounter counter;
  counter.add(stream);
  return counter.blocks;
}

}  // namespace

// ---- handshake ------------------------------------------------------------------------------

TEST(ProtocolLink, VehicleChallengeIsDerivedAsSpecified) {
  ASSERT_GE(sodium_init(), 0);
  hl_link v;
  hl_link_init(&v, HL_ROLE_VEHICLE, kKey.data(), 0xA1B2C3D4u);
  EXPECT_EQ(v.challenge, challenge_from_libsodium(0xA1B2C3D4u, 0));
  EXPECT_EQ(v.sync_index, 0u);
  EXPECT_FALSE(v.in_session);
  // a different boot gives a different challenge
  hl_link v2;
  hl_link_init(&v2, HL_ROLE_VEHICLE, kKey.data(), 0xA1B2C3D5u);
  EXPECT_NE(v2.challenge, v.challenge);
  // after an accepted SYNC the vehicle moves to k = 1
  Pair p(0xA1B2C3D4u);
  EXPECT_EQ(p.vehicle.sync_index, 1u);
  EXPECT_EQ(p.vehicle.challenge, challenge_from_libsodium(0xA1B2C3D4u, 1));
  EXPECT_EQ(p.vehicle.session_v, challenge_from_libsodium(0xA1B2C3D4u, 0));
}

TEST(ProtocolLink, HandshakeEstablishesTheSameSessionAtBothEnds) {
  hl_link g, v;
  hl_link_init(&g, HL_ROLE_GROUND, kKey.data(), 0);
  hl_link_init(&v, HL_ROLE_VEHICLE, kKey.data(), 99);
  Bytes hello(64);
  hello.resize(hl_link_hello(&v, HL_SHIM_DISARMED, hello.data(), hello.size()));
  ASSERT_EQ(hello.size(), HL_WIRE_SIZE(HL_HELLO_PAYLOAD));
  hl_rx_frame f{};
  ASSERT_EQ(feed(g, hello, &f), V{HL_RX_OK});
  hl_hello h{};
  ASSERT_EQ(hl_hello_unpack(f.payload, &h), HL_OK);
  EXPECT_EQ(h.challenge, v.challenge);
  EXPECT_EQ(h.session_g, 0u);
  EXPECT_EQ(h.state, HL_SHIM_DISARMED);

  Bytes sync(64);
  sync.resize(hl_link_sync(&g, h.challenge, 0xCAFEF00Du, sync.data(), sync.size()));
  ASSERT_EQ(sync.size(), HL_WIRE_SIZE(HL_SYNC_PAYLOAD));
  EXPECT_TRUE(g.in_session);
  EXPECT_EQ(g.tx_counter, 1u);
  const std::uint32_t old_challenge = v.challenge;
  ASSERT_EQ(feed(v, sync, &f), V{HL_RX_OK});
  EXPECT_EQ(f.type, HL_MSG_SYNC);
  EXPECT_TRUE(f.session_started);
  EXPECT_TRUE(v.in_session);
  EXPECT_EQ(v.session_v, old_challenge);
  EXPECT_EQ(v.session_g, 0xCAFEF00Du);
  EXPECT_EQ(g.session_v, v.session_v);
  EXPECT_EQ(g.session_g, v.session_g);
  EXPECT_NE(v.challenge, old_challenge);

  // the next HELLO shows the session and the next challenge
  hello.resize(64);
  hello.resize(hl_link_hello(&v, HL_SHIM_DISARMED, hello.data(), hello.size()));
  ASSERT_EQ(feed(g, hello, &f), V{HL_RX_OK});
  ASSERT_EQ(hl_hello_unpack(f.payload, &h), HL_OK);
  EXPECT_EQ(h.session_g, 0xCAFEF00Du);
  EXPECT_EQ(h.challenge, v.challenge);
}

TEST(ProtocolLink, HelloVerifiesAtAGroundThatNeverSawAnEarlierOne) {
  // The HELLO counter runs on; its MAC uses the counter mod 2^16 (= seq), so a ground that
  // starts late can still verify it.
  hl_link g, v;
  hl_link_init(&g, HL_ROLE_GROUND, kKey.data(), 0);
  hl_link_init(&v, HL_ROLE_VEHICLE, kKey.data(), 5);
  v.hello_counter = 0x0012FFFEu;
  for (int i = 0; i < 4; ++i) {
    Bytes hello(64);
    hello.resize(hl_link_hello(&v, HL_SHIM_DISARMED, hello.data(), hello.size()));
    hl_rx_frame f{};
    ASSERT_EQ(feed(g, hello, &f), V{HL_RX_OK}) << i;
    EXPECT_EQ(f.seq, static_cast<std::uint16_t>(0xFFFE + i));
  }
  // a HELLO replayed is accepted again (no freshness on HELLO, SPEC §4.3) and moves nothing
  Bytes hello(64);
  hello.resize(hl_link_hello(&v, HL_SHIM_DISARMED, hello.data(), hello.size()));
  ASSERT_EQ(feed(g, hello), V{HL_RX_OK});
  ASSERT_EQ(feed(g, hello), V{HL_RX_OK});
  EXPECT_FALSE(g.in_session);
  EXPECT_EQ(g.counters.gaps, 0u);
}

TEST(ProtocolLink, NoSessionFramesAreRefusedBeforeTheHandshake) {
  hl_link g, v;
  hl_link_init(&g, HL_ROLE_GROUND, kKey.data(), 0);
  hl_link_init(&v, HL_ROLE_VEHICLE, kKey.data(), 5);
  // authentic frames of some session, with a bad tag too: no_session comes before the MAC
  Craft c = hltest::session_frame(HL_MSG_COMMAND, 1, 2, 1, cmd_payload());
  EXPECT_EQ(feed(v, hltest::craft(c)), V{HL_RX_NO_SESSION});
  c.corrupt_tag = true;
  EXPECT_EQ(feed(v, hltest::craft(c)), V{HL_RX_NO_SESSION});
  Craft t = hltest::session_frame(HL_MSG_TELEMETRY, 1, 2, 0, hltest::telemetry_payload(0.1f));
  EXPECT_EQ(feed(g, hltest::craft(t)), V{HL_RX_NO_SESSION});
  EXPECT_EQ(v.counters.no_session, 2u);
  EXPECT_EQ(g.counters.no_session, 1u);
  // and nothing can be sealed
  std::uint8_t out[64];
  const Bytes p = cmd_payload();
  EXPECT_EQ(hl_link_seal(&g, HL_MSG_COMMAND, p.data(), p.size(), out, sizeof out), 0u);
}

TEST(ProtocolLink, FramesAreBuiltExactlyAsTheSpecSays) {
  // Every frame the library seals equals the frame built from SPEC §2-§4 with libsodium,
  // Boost.CRC and the reference COBS.
  Pair p;
  const std::uint32_t sv = p.ground.session_v, sg = p.ground.session_g;
  Bytes pl = cmd_payload(HL_CMD_FLAG_ARM);
  EXPECT_EQ(hltest::seal(p.ground, HL_MSG_COMMAND, pl),
            hltest::craft(hltest::session_frame(HL_MSG_COMMAND, sv, sg, 1, pl)));
  pl = {HL_CMD_FLAG_KILL};
  EXPECT_EQ(hltest::seal(p.ground, HL_MSG_HEARTBEAT, pl),
            hltest::craft(hltest::session_frame(HL_MSG_HEARTBEAT, sv, sg, 2, pl)));
  pl.assign(HL_PARAMS_PAYLOAD, 0);
  pl[0] = 1;
  pl[1] = 0x60;
  EXPECT_EQ(hltest::seal(p.ground, HL_MSG_PARAMS, pl),
            hltest::craft(hltest::session_frame(HL_MSG_PARAMS, sv, sg, 3, pl)));
  pl = hltest::telemetry_payload(-0.2f);
  EXPECT_EQ(hltest::seal(p.vehicle, HL_MSG_TELEMETRY, pl),
            hltest::craft(hltest::session_frame(HL_MSG_TELEMETRY, sv, sg, 0, pl)));
  pl = {1, 0, HL_ACK_STAGED, HL_ACK_NO_SLOT, 1, 0};
  EXPECT_EQ(hltest::seal(p.vehicle, HL_MSG_PARAMS_ACK, pl),
            hltest::craft(hltest::session_frame(HL_MSG_PARAMS_ACK, sv, sg, 1, pl)));
  // SYNC: session (challenge, nonce), counter 0
  Bytes sync_pl(8);
  hl_put_u32(sync_pl.data(), sv);
  hl_put_u32(sync_pl.data() + 4, sg);
  EXPECT_EQ(p.sync_frame, hltest::craft(hltest::session_frame(HL_MSG_SYNC, sv, sg, 0, sync_pl)));
  // HELLO: session (0, 0), counter = hello_counter mod 2^16
  p.vehicle.hello_counter = 0x10005;
  Bytes hello(64);
  hello.resize(hl_link_hello(&p.vehicle, HL_SHIM_ARMED, hello.data(), hello.size()));
  Bytes hello_pl(9);
  hl_put_u32(hello_pl.data(), p.vehicle.challenge);
  hl_put_u32(hello_pl.data() + 4, sg);
  hello_pl[8] = HL_SHIM_ARMED;
  EXPECT_EQ(hello, hltest::craft(hltest::session_frame(HL_MSG_HELLO, 0, 0, 5, hello_pl)));
}

TEST(ProtocolLink, SealedSizesAreTheSpecSizes) {
  Pair p;
  EXPECT_EQ(hltest::seal(p.ground, HL_MSG_COMMAND, cmd_payload()).size(), 18u);
  EXPECT_EQ(hltest::seal(p.ground, HL_MSG_HEARTBEAT, Bytes{0}).size(), 12u);
  Bytes params(HL_PARAMS_PAYLOAD, 0);
  params[0] = 1;
  EXPECT_EQ(hltest::seal(p.ground, HL_MSG_PARAMS, params).size(), 45u);
  EXPECT_EQ(p.sync_frame.size(), 19u);
  EXPECT_EQ(hltest::seal(p.vehicle, HL_MSG_TELEMETRY, hltest::telemetry_payload(0)).size(), 48u);
  EXPECT_EQ(hltest::seal(p.vehicle, HL_MSG_PARAMS_ACK, Bytes{1, 0, 0, 0xFF, 1, 0}).size(), 17u);
  Bytes hello(64);
  EXPECT_EQ(hl_link_hello(&p.vehicle, 0, hello.data(), hello.size()), 20u);
}

TEST(ProtocolLink, SealRefusesWrongUse) {
  Pair p;
  std::uint8_t out[64];
  const Bytes cmd = cmd_payload();
  const Bytes tel = hltest::telemetry_payload(0);
  const std::uint32_t tx = p.ground.tx_counter;
  EXPECT_EQ(hl_link_seal(&p.ground, HL_MSG_TELEMETRY, tel.data(), tel.size(), out, sizeof out), 0u);
  EXPECT_EQ(hl_link_seal(&p.vehicle, HL_MSG_COMMAND, cmd.data(), cmd.size(), out, sizeof out), 0u);
  EXPECT_EQ(hl_link_seal(&p.ground, HL_MSG_SYNC, out, 8, out + 8, 40), 0u);
  EXPECT_EQ(hl_link_seal(&p.vehicle, HL_MSG_HELLO, out, 9, out + 9, 40), 0u);
  EXPECT_EQ(hl_link_seal(&p.ground, HL_MSG_COMMAND, cmd.data(), cmd.size() - 1, out, sizeof out),
            0u);
  EXPECT_EQ(hl_link_seal(&p.ground, 0x05, cmd.data(), cmd.size(), out, sizeof out), 0u);
  EXPECT_EQ(hl_link_seal(&p.ground, HL_MSG_COMMAND, cmd.data(), cmd.size(), out, 17), 0u);
  EXPECT_EQ(p.ground.tx_counter, tx);  // nothing sealed, nothing counted
  EXPECT_EQ(hl_link_seal(&p.ground, HL_MSG_COMMAND, cmd.data(), cmd.size(), out, 18), 18u);
  EXPECT_EQ(hl_link_sync(&p.vehicle, 1, 1, out, sizeof out), 0u);
  EXPECT_EQ(hl_link_hello(&p.ground, 0, out, sizeof out), 0u);
  EXPECT_EQ(hl_link_hello(&p.vehicle, 9, out, sizeof out), 0u);  // not a shim state
  EXPECT_EQ(hl_link_sync(&p.ground, 0, 1, out, sizeof out), 0u);
  EXPECT_EQ(hl_link_sync(&p.ground, 1, 0, out, sizeof out), 0u);
  EXPECT_EQ(hl_link_sync(&p.ground, 1, 1, out, 18), 0u);
  EXPECT_EQ(p.ground.session_g, hltest::kNonce);  // a refused SYNC leaves the session alone
}

// ---- counters, replay and forgery -------------------------------------------------------------

TEST(ProtocolLink, AcceptsInOrderAndCountsGaps) {
  Pair p;
  hl_rx_frame f{};
  ASSERT_EQ(feed(p.vehicle, hltest::seal(p.ground, HL_MSG_COMMAND, cmd_payload()), &f),
            V{HL_RX_OK});
  EXPECT_EQ(f.counter, 1u);
  hltest::seal(p.ground, HL_MSG_COMMAND, cmd_payload());  // lost
  hltest::seal(p.ground, HL_MSG_COMMAND, cmd_payload());  // lost
  ASSERT_EQ(feed(p.vehicle, hltest::seal(p.ground, HL_MSG_HEARTBEAT, Bytes{0}), &f), V{HL_RX_OK});
  EXPECT_EQ(f.counter, 4u);
  EXPECT_EQ(f.type, HL_MSG_HEARTBEAT);
  EXPECT_EQ(p.vehicle.counters.gaps, 2u);
  EXPECT_EQ(p.vehicle.counters.frames_accepted, 3u);  // SYNC + 2
  EXPECT_EQ(p.vehicle.rx_last, 4u);
}

TEST(ProtocolLink, FirstDownlinkFramesOfASession) {
  // The downlink counter starts at 0: before the first accepted frame the ground acts as if
  // last = -1 (SPEC §4.4).
  {
    Pair p;
    hl_rx_frame f{};
    ASSERT_EQ(
        feed(p.ground, hltest::seal(p.vehicle, HL_MSG_TELEMETRY, hltest::telemetry_payload(0)), &f),
        V{HL_RX_OK});
    EXPECT_EQ(f.counter, 0u);
    EXPECT_EQ(p.ground.counters.gaps, 0u);
  }
  {
    Pair p;
    for (int i = 0; i < 3; ++i) {
      hltest::seal(p.vehicle, HL_MSG_TELEMETRY, hltest::telemetry_payload(0));
    }
    hl_rx_frame f{};
    ASSERT_EQ(
        feed(p.ground, hltest::seal(p.vehicle, HL_MSG_TELEMETRY, hltest::telemetry_payload(0)), &f),
        V{HL_RX_OK});
    EXPECT_EQ(f.counter, 3u);
    EXPECT_EQ(p.ground.counters.gaps, 3u);
  }
  {
    // a frame from "before the session's first frame" cannot exist: auth_failures
    Pair p;
    Craft c = hltest::session_frame(HL_MSG_TELEMETRY, p.ground.session_v, p.ground.session_g,
                                    0x9000, hltest::telemetry_payload(0));
    EXPECT_EQ(feed(p.ground, hltest::craft(c)), V{HL_RX_AUTH});
    EXPECT_FALSE(p.ground.rx_any);
  }
}

TEST(ProtocolLink, ReplaysAndForgeriesAreToldApart) {
  Pair p;
  const Bytes f1 = hltest::seal(p.ground, HL_MSG_COMMAND, cmd_payload());
  const Bytes f2 = hltest::seal(p.ground, HL_MSG_COMMAND, cmd_payload(HL_CMD_FLAG_ARM));
  const Bytes f3 = hltest::seal(p.ground, HL_MSG_COMMAND, cmd_payload());
  ASSERT_EQ(feed(p.vehicle, concat(f1, f3)), (V{HL_RX_OK, HL_RX_OK}));
  // f2 arrives late (older than last): a replay, never accepted
  EXPECT_EQ(feed(p.vehicle, f2), V{HL_RX_REPLAY});
  // exact duplicates (an XBee retry that lost its ack) are replays too
  EXPECT_EQ(feed(p.vehicle, f3), V{HL_RX_REPLAY});
  EXPECT_EQ(feed(p.vehicle, f1), V{HL_RX_REPLAY});
  EXPECT_EQ(p.vehicle.counters.replays, 3u);
  EXPECT_EQ(p.vehicle.counters.auth_failures, 0u);

  const std::uint32_t sv = p.vehicle.session_v, sg = p.vehicle.session_g;
  // forged: a fresh counter, a wrong tag (CRC made good)
  Craft forged = hltest::session_frame(HL_MSG_COMMAND, sv, sg, 4, cmd_payload(HL_CMD_FLAG_KILL));
  forged.corrupt_tag = true;
  EXPECT_EQ(feed(p.vehicle, hltest::craft(forged)), V{HL_RX_AUTH});
  // altered: a real frame with one payload bit changed and the CRC recomputed
  Bytes inner =
      hltest::craft_inner(hltest::session_frame(HL_MSG_COMMAND, sv, sg, 4, cmd_payload()));
  inner[3] ^= 0x01;
  const std::uint16_t crc = hltest::boost_crc16(Bytes(inner.begin(), inner.end() - 2));
  inner[inner.size() - 2] = static_cast<std::uint8_t>(crc & 0xFF);
  inner[inner.size() - 1] = static_cast<std::uint8_t>(crc >> 8);
  EXPECT_EQ(feed(p.vehicle, hltest::wire_of_inner(inner)), V{HL_RX_AUTH});
  // a forged old frame (past counter, bad tag) is a forgery, not a replay
  Craft old_forged = hltest::session_frame(HL_MSG_COMMAND, sv, sg, 2, cmd_payload());
  old_forged.corrupt_tag = true;
  EXPECT_EQ(feed(p.vehicle, hltest::craft(old_forged)), V{HL_RX_AUTH});
  // seq changed on the wire of an authentic frame (CRC fixed): reconstructs to another counter
  Bytes inner2 =
      hltest::craft_inner(hltest::session_frame(HL_MSG_COMMAND, sv, sg, 5, cmd_payload()));
  inner2[1] = 6;
  const std::uint16_t crc2 = hltest::boost_crc16(Bytes(inner2.begin(), inner2.end() - 2));
  inner2[inner2.size() - 2] = static_cast<std::uint8_t>(crc2 & 0xFF);
  inner2[inner2.size() - 1] = static_cast<std::uint8_t>(crc2 >> 8);
  EXPECT_EQ(feed(p.vehicle, hltest::wire_of_inner(inner2)), V{HL_RX_AUTH});
  EXPECT_EQ(p.vehicle.counters.auth_failures, 4u);
  // MAC failures never moved last: the next real frame is accepted with its true gap
  EXPECT_EQ(p.vehicle.rx_last, 3u);
  hl_rx_frame f{};
  ASSERT_EQ(feed(p.vehicle, hltest::seal(p.ground, HL_MSG_COMMAND, cmd_payload()), &f),
            V{HL_RX_OK});
  EXPECT_EQ(f.counter, 4u);
  EXPECT_EQ(p.vehicle.counters.gaps, 1u);  // f2 was never accepted
}

TEST(ProtocolLink, ReflectedAndCrossDirectionFramesAreRefused) {
  Pair p;
  const std::uint32_t sv = p.ground.session_v, sg = p.ground.session_g;
  // an uplink frame fed back to the ground: the wrong direction for a receiver
  const Bytes up = hltest::seal(p.ground, HL_MSG_COMMAND, cmd_payload());
  EXPECT_EQ(feed(p.ground, up), V{HL_RX_MALFORMED});
  const Bytes down = hltest::seal(p.vehicle, HL_MSG_TELEMETRY, hltest::telemetry_payload(0));
  EXPECT_EQ(feed(p.vehicle, down), V{HL_RX_MALFORMED});
  EXPECT_EQ(feed(p.vehicle, p.sync_frame), V{HL_RX_REPLAY});  // (the SYNC itself, for contrast)
  // a downlink type MAC'd with the uplink direction byte: the MAC's direction refuses it
  Craft c = hltest::session_frame(HL_MSG_TELEMETRY, sv, sg, 1, hltest::telemetry_payload(0));
  c.direction = HL_DIR_UPLINK;
  EXPECT_EQ(feed(p.ground, hltest::craft(c)), V{HL_RX_AUTH});
  c.direction = HL_DIR_DOWNLINK;
  EXPECT_EQ(feed(p.ground, hltest::craft(c)), V{HL_RX_OK});
  EXPECT_EQ(p.ground.counters.malformed, 1u);
  EXPECT_EQ(p.vehicle.counters.malformed, 1u);
}

TEST(ProtocolLink, SyncReplayAfterASecondSyncIsRefused) {
  Pair p;
  const Bytes sync1 = p.sync_frame;
  const std::uint32_t sv1 = p.ground.session_v;
  const Bytes sync2 = p.handshake(0x22222222u);
  ASSERT_FALSE(sync2.empty());
  EXPECT_EQ(p.vehicle.session_g, 0x22222222u);
  EXPECT_EQ(feed(p.vehicle, sync1), V{HL_RX_REPLAY});
  EXPECT_EQ(feed(p.vehicle, sync2), V{HL_RX_REPLAY});
  EXPECT_EQ(p.vehicle.session_g, 0x22222222u);  // the session is untouched
  EXPECT_EQ(p.vehicle.counters.replays, 2u);
  // frames of the first session are now forgeries (other MAC context)
  Craft old = hltest::session_frame(HL_MSG_COMMAND, sv1, hltest::kNonce, 1, cmd_payload());
  EXPECT_EQ(feed(p.vehicle, hltest::craft(old)), V{HL_RX_AUTH});
  // a SYNC with a forged tag for the current challenge: auth, no new session
  Bytes sp(8);
  hl_put_u32(sp.data(), p.vehicle.challenge);
  hl_put_u32(sp.data() + 4, 0x33333333u);
  Craft forged = hltest::session_frame(HL_MSG_SYNC, p.vehicle.challenge, 0x33333333u, 0, sp);
  forged.corrupt_tag = true;
  EXPECT_EQ(feed(p.vehicle, hltest::craft(forged)), V{HL_RX_AUTH});
  EXPECT_EQ(p.vehicle.session_g, 0x22222222u);
  // an authentic SYNC for the current challenge with nonce 0: invalid payload, nothing changes
  const std::uint32_t ch = p.vehicle.challenge;
  hl_put_u32(sp.data() + 4, 0);
  EXPECT_EQ(feed(p.vehicle, hltest::craft(hltest::session_frame(HL_MSG_SYNC, ch, 0, 0, sp))),
            V{HL_RX_INVALID_PAYLOAD});
  EXPECT_EQ(p.vehicle.session_g, 0x22222222u);
  EXPECT_EQ(p.vehicle.challenge, ch);
}

TEST(ProtocolLink, OldSessionFramesAfterANewSessionAreRefused) {
  Pair p;
  const Bytes in_flight = hltest::seal(p.ground, HL_MSG_COMMAND, cmd_payload());
  const Bytes down_in_flight =
      hltest::seal(p.vehicle, HL_MSG_TELEMETRY, hltest::telemetry_payload(0));
  ASSERT_FALSE(p.handshake(0x44444444u).empty());
  EXPECT_EQ(feed(p.vehicle, in_flight), V{HL_RX_AUTH});
  EXPECT_EQ(feed(p.ground, down_in_flight), V{HL_RX_AUTH});
  // the new session starts afresh at both ends
  hl_rx_frame f{};
  ASSERT_EQ(feed(p.vehicle, hltest::seal(p.ground, HL_MSG_COMMAND, cmd_payload()), &f),
            V{HL_RX_OK});
  EXPECT_EQ(f.counter, 1u);
  ASSERT_EQ(
      feed(p.ground, hltest::seal(p.vehicle, HL_MSG_TELEMETRY, hltest::telemetry_payload(0)), &f),
      V{HL_RX_OK});
  EXPECT_EQ(f.counter, 0u);
}

TEST(ProtocolLink, VehicleRebootRefusesTheOldSession) {
  Pair p(1000);
  const Bytes old_sync = p.sync_frame;
  const Bytes old_cmd = hltest::seal(p.ground, HL_MSG_COMMAND, cmd_payload(HL_CMD_FLAG_ARM));
  ASSERT_EQ(feed(p.vehicle, old_cmd), V{HL_RX_OK});
  const Bytes old_cmd2 = hltest::seal(p.ground, HL_MSG_COMMAND, cmd_payload(HL_CMD_FLAG_ARM));
  // reboot with the next boot id
  hl_link_init(&p.vehicle, HL_ROLE_VEHICLE, kKey.data(), 1001);
  EXPECT_EQ(feed(p.vehicle, old_cmd), V{HL_RX_NO_SESSION});
  EXPECT_EQ(feed(p.vehicle, old_cmd2), V{HL_RX_NO_SESSION});
  EXPECT_EQ(feed(p.vehicle, old_sync),
            V{HL_RX_REPLAY});  // authentic, but not this boot's challenge
  EXPECT_FALSE(p.vehicle.in_session);
  // the ground sees a HELLO without its session and re-synchronises
  ASSERT_FALSE(p.handshake(0x55555555u).empty());
  EXPECT_EQ(feed(p.vehicle, old_cmd2), V{HL_RX_AUTH});
  EXPECT_EQ(feed(p.vehicle, old_sync), V{HL_RX_REPLAY});
  EXPECT_EQ(feed(p.vehicle, hltest::seal(p.ground, HL_MSG_COMMAND, cmd_payload())), V{HL_RX_OK});
}

TEST(ProtocolLink, RebootWithARepeatedBootIdWouldAdmitAnOldSync) {
  // Why hl_hal_boot_id must be unique per boot (SPEC §4.3): this documents the hazard.
  Pair p(7);
  const Bytes old_sync = p.sync_frame;
  hl_link_init(&p.vehicle, HL_ROLE_VEHICLE, kKey.data(), 7);
  EXPECT_EQ(feed(p.vehicle, old_sync), V{HL_RX_OK});
}

TEST(ProtocolLink, CounterWindowEdges) {
  Pair p;
  const std::uint32_t sv = p.vehicle.session_v, sg = p.vehicle.session_g;
  auto frame_at = [&](std::uint32_t counter, std::uint8_t flags = 0) {
    return hltest::craft(
        hltest::session_frame(HL_MSG_COMMAND, sv, sg, counter, cmd_payload(flags)));
  };
  const std::uint32_t L = 0x00123456u;
  p.vehicle.rx_last = L;
  hl_rx_frame f{};
  // delta 0: the last frame again
  EXPECT_EQ(feed(p.vehicle, frame_at(L)), V{HL_RX_REPLAY});
  // delta 0x8000: a genuine future frame that far ahead is read as the past, so refused
  EXPECT_EQ(feed(p.vehicle, frame_at(L + 0x8000u)), V{HL_RX_AUTH});
  // the genuine past frame at L - 0x8000 is a replay
  EXPECT_EQ(feed(p.vehicle, frame_at(L - 0x8000u)), V{HL_RX_REPLAY});
  // a replay older than the window reconstructs into the future with the wrong counter: auth
  EXPECT_EQ(feed(p.vehicle, frame_at(L - 0x8001u)), V{HL_RX_AUTH});
  EXPECT_EQ(p.vehicle.rx_last, L);
  // delta 0x7FFF: the farthest future that is bridged
  const std::uint32_t gaps = p.vehicle.counters.gaps;
  ASSERT_EQ(feed(p.vehicle, frame_at(L + 0x7FFFu), &f), V{HL_RX_OK});
  EXPECT_EQ(f.counter, L + 0x7FFFu);
  EXPECT_EQ(p.vehicle.counters.gaps - gaps, 0x7FFEu);
  // wrap of the 16-bit seq: 0x...FFFF -> 0x...0000 (+ 0x10000)
  p.vehicle.rx_last = 0x0004FFFEu;
  ASSERT_EQ(feed(p.vehicle, frame_at(0x0004FFFFu), &f), V{HL_RX_OK});
  EXPECT_EQ(f.seq, 0xFFFFu);
  ASSERT_EQ(feed(p.vehicle, frame_at(0x00050000u), &f), V{HL_RX_OK});
  EXPECT_EQ(f.seq, 0u);
  EXPECT_EQ(f.counter, 0x00050000u);
  ASSERT_EQ(feed(p.vehicle, frame_at(0x00050003u), &f), V{HL_RX_OK});
  EXPECT_EQ(f.counter, 0x00050003u);
  EXPECT_EQ(feed(p.vehicle, frame_at(0x0004FFFFu)), V{HL_RX_REPLAY});  // across the wrap, backwards
  // seq wraps through the real sender as well
  p.ground.tx_counter = 0x0006FFFFu;
  p.vehicle.rx_last = 0x0006FFFEu;
  ASSERT_EQ(feed(p.vehicle, hltest::seal(p.ground, HL_MSG_COMMAND, cmd_payload()), &f),
            V{HL_RX_OK});
  ASSERT_EQ(feed(p.vehicle, hltest::seal(p.ground, HL_MSG_COMMAND, cmd_payload()), &f),
            V{HL_RX_OK});
  EXPECT_EQ(f.counter, 0x00070000u);
}

TEST(ProtocolLink, CounterExhaustion) {
  Pair p;
  const Bytes pl = cmd_payload();
  p.ground.tx_counter = HL_COUNTER_RESYNC_AT - HL_COUNTER_RESYNC_MARGIN - 1u;
  EXPECT_FALSE(hl_link_needs_resync(&p.ground));
  p.ground.tx_counter = HL_COUNTER_RESYNC_AT - HL_COUNTER_RESYNC_MARGIN;
  EXPECT_TRUE(hl_link_needs_resync(&p.ground));
  // the last counter a sender may use, then no more
  p.ground.tx_counter = HL_COUNTER_RESYNC_AT - 1u;
  p.vehicle.rx_last = HL_COUNTER_RESYNC_AT - 2u;
  const Bytes last = hltest::seal(p.ground, HL_MSG_COMMAND, pl);
  ASSERT_EQ(last.size(), 18u);
  EXPECT_EQ(hltest::seal(p.ground, HL_MSG_COMMAND, pl).size(), 0u);
  EXPECT_EQ(p.ground.tx_counter, HL_COUNTER_RESYNC_AT);
  ASSERT_EQ(feed(p.vehicle, last), V{HL_RX_OK});
  // a frame beyond the limit is refused even with a valid MAC
  Craft beyond = hltest::session_frame(HL_MSG_COMMAND, p.vehicle.session_v, p.vehicle.session_g,
                                       HL_COUNTER_RESYNC_AT, pl);
  EXPECT_EQ(feed(p.vehicle, hltest::craft(beyond)), V{HL_RX_AUTH});
  EXPECT_EQ(p.vehicle.rx_last, HL_COUNTER_RESYNC_AT - 1u);
  // the downlink counter is watched too
  Pair q;
  EXPECT_FALSE(hl_link_needs_resync(&q.ground));
  q.ground.rx_any = 1;
  q.ground.rx_last = HL_COUNTER_RESYNC_AT - 100u;
  EXPECT_TRUE(hl_link_needs_resync(&q.ground));
  q.vehicle.tx_counter = HL_COUNTER_RESYNC_AT;
  EXPECT_EQ(hltest::seal(q.vehicle, HL_MSG_TELEMETRY, hltest::telemetry_payload(0)).size(), 0u);
  // a new session resets it
  ASSERT_FALSE(q.handshake(0x77777777u).empty());
  EXPECT_FALSE(hl_link_needs_resync(&q.ground));
  EXPECT_EQ(hltest::seal(q.vehicle, HL_MSG_TELEMETRY, hltest::telemetry_payload(0)).size(), 48u);
}

// ---- the refusal order of SPEC §7 ------------------------------------------------------------

TEST(ProtocolLink, RefusalOrder) {
  Pair p;
  hl_link fresh;  // a vehicle without a session
  hl_link_init(&fresh, HL_ROLE_VEHICLE, kKey.data(), 3);
  const std::uint32_t sv = p.vehicle.session_v, sg = p.vehicle.session_g;
  auto good = [&](std::uint32_t counter) {
    return hltest::session_frame(HL_MSG_COMMAND, sv, sg, counter, cmd_payload());
  };

  // oversize beats everything: 65 bytes without a delimiter, counted once
  Bytes run(300, 0x41);
  EXPECT_EQ(feed(p.vehicle, run), V{HL_RX_OVERSIZE});
  EXPECT_EQ(feed(p.vehicle, Bytes{0}), V{});
  // exactly 64 bytes is judged (here a framing error: the code 0x41 runs past the end)
  EXPECT_EQ(feed(p.vehicle, concat(Bytes(64, 0x41), Bytes{0})), V{HL_RX_FRAMING});
  // framing: malformed COBS; and a well-formed block shorter than a minimal frame
  EXPECT_EQ(feed(p.vehicle, Bytes{0x05, 0x11, 0x22, 0x00}), V{HL_RX_FRAMING});
  EXPECT_EQ(feed(p.vehicle, hltest::wire_of_inner(Bytes{1, 2, 3, 4, 5, 6, 7, 8})),
            V{HL_RX_FRAMING});
  // CRC before version/type/length
  Craft c = good(1);
  c.header = 0x45;  // version 2
  c.corrupt_crc = true;
  EXPECT_EQ(feed(p.vehicle, hltest::craft(c)), V{HL_RX_CRC});
  // malformed: version, unknown type, wrong direction, wrong length — before no_session
  c.corrupt_crc = false;
  EXPECT_EQ(feed(p.vehicle, hltest::craft(c)), V{HL_RX_MALFORMED});
  EXPECT_EQ(feed(fresh, hltest::craft(c)), V{HL_RX_MALFORMED});
  c.header = 0x25;  // version 1, type 5 (unknown)
  EXPECT_EQ(feed(p.vehicle, hltest::craft(c)), V{HL_RX_MALFORMED});
  c.header = 0x20 | HL_MSG_HEARTBEAT;  // a 7-byte payload for a 1-byte type
  EXPECT_EQ(feed(p.vehicle, hltest::craft(c)), V{HL_RX_MALFORMED});
  c.header = 0x20 | HL_MSG_PARAMS_ACK;  // downlink type at the vehicle
  c.payload = {1, 0, 0, 0xFF, 0, 0};
  EXPECT_EQ(feed(p.vehicle, hltest::craft(c)), V{HL_RX_MALFORMED});
  // no_session before the MAC
  Craft bad_tag = good(1);
  bad_tag.corrupt_tag = true;
  EXPECT_EQ(feed(fresh, hltest::craft(bad_tag)), V{HL_RX_NO_SESSION});
  // MAC before freshness: a bad tag on an old counter is auth, not replay
  ASSERT_EQ(feed(p.vehicle, hltest::craft(good(5))), V{HL_RX_OK});
  Craft old_bad = good(3);
  old_bad.corrupt_tag = true;
  EXPECT_EQ(feed(p.vehicle, hltest::craft(old_bad)), V{HL_RX_AUTH});
  // freshness before the payload's domain: an authentic old frame with bad flags is a replay
  Craft old_invalid =
      hltest::session_frame(HL_MSG_COMMAND, sv, sg, 4, Bytes{0, 0, 0, 0, 0, 0, 0x80});
  EXPECT_EQ(feed(p.vehicle, hltest::craft(old_invalid)), V{HL_RX_REPLAY});
  // authentic, fresh, outside its domain: invalid_payload, and the counter advances
  Craft invalid = hltest::session_frame(HL_MSG_COMMAND, sv, sg, 7, Bytes{0, 0, 0, 0x80, 0, 0, 0});
  hl_rx_frame f{};
  EXPECT_EQ(feed(p.vehicle, hltest::craft(invalid), &f), V{HL_RX_INVALID_PAYLOAD});
  EXPECT_EQ(f.counter, 7u);
  EXPECT_EQ(p.vehicle.rx_last, 7u);
  EXPECT_EQ(feed(p.vehicle, hltest::craft(invalid)), V{HL_RX_REPLAY});
  ASSERT_EQ(feed(p.vehicle, hltest::craft(good(8))), V{HL_RX_OK});

  const hl_link_counters& k = p.vehicle.counters;
  EXPECT_EQ(k.oversize, 1u);
  EXPECT_EQ(k.framing_errors, 3u);
  EXPECT_EQ(k.crc_failures, 1u);
  EXPECT_EQ(k.malformed, 4u);
  EXPECT_EQ(k.auth_failures, 1u);
  EXPECT_EQ(k.replays, 2u);
  EXPECT_EQ(k.invalid_payload, 1u);
  EXPECT_EQ(k.frames_accepted, 3u);  // SYNC, 5, 8
  EXPECT_EQ(k.gaps, 4u + 1u + 0u);   // 1..4 before 5, 6 before 7, none before 8
  EXPECT_EQ(fresh.counters.malformed, 1u);
  EXPECT_EQ(fresh.counters.no_session, 1u);
}

TEST(ProtocolLink, OpenTakesCollectedBlocks) {
  Pair p;
  Bytes frame = hltest::seal(p.ground, HL_MSG_COMMAND, cmd_payload());
  frame.pop_back();  // strip the delimiter
  hl_rx_frame f{};
  EXPECT_EQ(hl_link_open(&p.vehicle, frame.data(), frame.size(), &f), HL_RX_OK);
  EXPECT_EQ(hl_link_open(&p.vehicle, frame.data(), frame.size(), nullptr), HL_RX_REPLAY);
  EXPECT_EQ(hl_link_open(&p.vehicle, frame.data(), 0, &f), HL_RX_NONE);  // empty: ignored
  const Bytes big(HL_MAX_WIRE_FRAME + 1, 0x01);
  EXPECT_EQ(hl_link_open(&p.vehicle, big.data(), big.size(), &f), HL_RX_OVERSIZE);
  EXPECT_EQ(p.vehicle.counters.oversize, 1u);
}

// ---- the receiver under damage ---------------------------------------------------------------

namespace {
struct Stream {
  hl_link* sender;
  hl_link* receiver;
  std::uint8_t type;
  Bytes payload;
};

// Feeds `damaged` then a delimiter then a fresh good frame; the damaged part must yield at
// least one verdict and no acceptance, the good frame must be accepted (resync).
void expect_refused_then_resync(const Stream& s, const Bytes& damaged, const std::string& what) {
  Bytes in = damaged;
  in.push_back(0);
  const auto verdicts = feed(*s.receiver, in);
  ASSERT_FALSE(verdicts.empty()) << what;
  for (const auto v : verdicts) {
    ASSERT_NE(v, HL_RX_OK) << what;
  }
  const Bytes next = hltest::seal(*s.sender, s.type, s.payload);
  ASSERT_EQ(feed(*s.receiver, next), V{HL_RX_OK}) << what << ": no resync";
}
}  // namespace

TEST(ProtocolLink, EveryBitFlipTruncationInsertionAndDeletionIsRefused) {
  Pair p;
  Bytes params(HL_PARAMS_PAYLOAD, 0);
  params[0] = 3;
  params[1] = 0x62;
  hl_params_page page{};
  const std::vector<Stream> streams = {
      {&p.ground, &p.vehicle, HL_MSG_COMMAND, cmd_payload(HL_CMD_FLAG_ARM)},
      {&p.ground, &p.vehicle, HL_MSG_HEARTBEAT, Bytes{0}},
      {&p.ground, &p.vehicle, HL_MSG_PARAMS, params},
      {&p.vehicle, &p.ground, HL_MSG_TELEMETRY, hltest::telemetry_payload(0.3f)},
      {&p.vehicle, &p.ground, HL_MSG_PARAMS_ACK, Bytes{3, 2, 0, 0xFF, 7, 0}},
  };
  (void)page;
  std::mt19937 rng(21);
  for (const Stream& s : streams) {
    const Bytes frame = hltest::seal(*s.sender, s.type, s.payload);  // never delivered intact
    ASSERT_FALSE(frame.empty());
    const std::string name = "type " + std::to_string(s.type);
    for (std::size_t i = 0; i < frame.size(); ++i) {
      for (int bit = 0; bit < 8; ++bit) {
        Bytes d = frame;
        d[i] = static_cast<std::uint8_t>(d[i] ^ (1u << bit));
        expect_refused_then_resync(
            s, d, name + " flip byte " + std::to_string(i) + " bit " + std::to_string(bit));
      }
      // double and triple flips within the byte
      Bytes d2 = frame;
      d2[i] = static_cast<std::uint8_t>(d2[i] ^ 0x05u);
      expect_refused_then_resync(s, d2, name + " double flip at " + std::to_string(i));
      Bytes d3 = frame;
      d3[i] = static_cast<std::uint8_t>(d3[i] ^ 0x83u);
      expect_refused_then_resync(s, d3, name + " triple flip at " + std::to_string(i));
    }
    for (std::size_t len = 0; len + 1 < frame.size(); ++len) {
      Bytes t(frame.begin(), frame.begin() + static_cast<std::ptrdiff_t>(len));
      if (t.empty()) {
        t.push_back(0x01);  // an empty truncation is no block at all
      }
      expect_refused_then_resync(s, t, name + " truncated to " + std::to_string(len));
    }
    for (std::size_t i = 0; i < frame.size(); ++i) {
      Bytes d = frame;
      d.erase(d.begin() + static_cast<std::ptrdiff_t>(i));
      expect_refused_then_resync(s, d, name + " deleted byte " + std::to_string(i));
      for (const std::uint8_t ins : {std::uint8_t{0x00}, std::uint8_t{0x01}, frame[i],
                                     static_cast<std::uint8_t>(rng() | 1u)}) {
        // a 0x00 inserted first or just before the delimiter only adds an empty block
        if (ins == 0 && (i == 0 || i == frame.size() - 1)) {
          continue;
        }
        Bytes e = frame;
        e.insert(e.begin() + static_cast<std::ptrdiff_t>(i), ins);
        expect_refused_then_resync(
            s, e, name + " inserted " + std::to_string(ins) + " at " + std::to_string(i));
      }
    }
  }
}

TEST(ProtocolLink, RandomGarbageIsNeverAcceptedAndEveryBlockIsCounted) {
  Pair p;
  std::mt19937 rng(22);
  for (int round = 0; round < 4; ++round) {
    Bytes garbage(250000);
    for (auto& b : garbage) {
      b = static_cast<std::uint8_t>(rng());
      // round 0: uniform; round 1: many delimiters; round 2: few; round 3: frame-like codes
      if (round == 1 && rng() % 8 == 0) {
        b = 0;
      }
      if (round == 2 && b == 0) {
        b = 0x20;
      }
      if (round == 3 && rng() % 4 == 0) {
        b = static_cast<std::uint8_t>(1 + rng() % 12);
      }
    }
    const hl_link_counters before = p.vehicle.counters;
    const auto verdicts = feed(p.vehicle, garbage);
    for (const auto v : verdicts) {
      ASSERT_NE(v, HL_RX_OK);
    }
    EXPECT_EQ(judged(p.vehicle.counters) - judged(before), verdicts.size());
    ASSERT_EQ(feed(p.vehicle, Bytes{0}).size() + verdicts.size(),
              reference_blocks(concat(garbage, Bytes{0})));
    ASSERT_EQ(feed(p.vehicle, hltest::seal(p.ground, HL_MSG_COMMAND, cmd_payload())), V{HL_RX_OK});
  }
  // garbage mixed between good frames: every good frame survives
  for (int i = 0; i < 2000; ++i) {
    Bytes noise(rng() % 100);
    for (auto& b : noise) {
      b = static_cast<std::uint8_t>(rng());
    }
    noise.push_back(0);
    feed(p.vehicle, noise);
    ASSERT_EQ(feed(p.vehicle, hltest::seal(p.ground, HL_MSG_COMMAND, cmd_payload())), V{HL_RX_OK})
        << i;
  }
}
