// hoverlink::protocol::Endpoint, the daemon's C++ view of the protocol.
#include <gtest/gtest.h>

#include <limits>
#include <vector>

#include "hoverlink/protocol.hpp"

namespace hp = hoverlink::protocol;

namespace {

hp::Key test_key() {
  return *hp::parse_key("000102030405060708090a0b0c0d0e0f");
}

std::vector<hp::Received> feed(hp::Endpoint& e, std::span<const std::uint8_t> bytes) {
  std::vector<hp::Received> out;
  e.feed(bytes, [&](const hp::Received& r) { out.push_back(r); });
  return out;
}

struct Connected {
  hp::Endpoint ground{hp::Role::ground, test_key()};
  hp::Endpoint vehicle{hp::Role::vehicle, test_key(), 42};
  hp::FrameBuffer buf{};
  Connected() {
    const hp::Sent hello = vehicle.send_hello(HL_SHIM_DISARMED, buf);
    const auto r = feed(ground, hello.frame);
    const auto& h = std::get<hp::Hello>(*r.at(0).message);
    EXPECT_EQ(ground.on_hello(h), hp::HelloAction::sync);
    hp::FrameBuffer sync_buf{};
    const hp::Sent sync = ground.send_sync(h.challenge, 0x5EED0001u, sync_buf);
    const auto v = feed(vehicle, sync.frame);
    EXPECT_TRUE(v.at(0).session_started);
  }
};

}  // namespace

TEST(ProtocolCpp, ParseKey) {
  const auto k = hp::parse_key("  00010203 04050607\n08090A0B0c0d0e0f\n");
  ASSERT_TRUE(k.has_value());
  for (std::size_t i = 0; i < hp::key_size; ++i) {
    EXPECT_EQ((*k)[i], i);
  }
  EXPECT_FALSE(hp::parse_key("000102030405060708090a0b0c0d0e0").has_value());    // 31 digits
  EXPECT_FALSE(hp::parse_key("000102030405060708090a0b0c0d0e0f0").has_value());  // 33
  EXPECT_FALSE(hp::parse_key("000102030405060708090a0b0c0d0e0g").has_value());
  EXPECT_FALSE(hp::parse_key("0x0102030405060708090a0b0c0d0e0f").has_value());
  EXPECT_FALSE(hp::parse_key("").has_value());
  for (const std::uint8_t b : hp::insecure_key()) {
    EXPECT_EQ(b, 0u);
  }
}

TEST(ProtocolCpp, WireSizes) {
  EXPECT_EQ(hp::wire_size(hp::MessageType::command), 18u);
  EXPECT_EQ(hp::wire_size(hp::MessageType::telemetry), 48u);
  EXPECT_EQ(hp::wire_size(hp::MessageType::params), 45u);
  EXPECT_LE(hp::wire_size(hp::MessageType::params), hp::max_frame_size);
  EXPECT_EQ(hp::to_string(hp::MessageType::params_ack), "PARAMS_ACK");
  EXPECT_EQ(hp::to_string(hp::RxStatus::no_session), "no_session");
  EXPECT_EQ(hp::to_string(hp::SendStatus::counter_exhausted), "counter_exhausted");
}

TEST(ProtocolCpp, TypedMessagesBothWays) {
  Connected c;
  hp::FrameBuffer buf{};
  // uplink
  const hp::Command cmd{4.905f, 0.5f, -0.25f, HL_CMD_FLAG_ARM};
  hp::Sent s = c.ground.send(cmd, buf);
  ASSERT_EQ(s.status, hp::SendStatus::ok);
  ASSERT_EQ(s.frame.size(), 18u);
  auto r = feed(c.vehicle, s.frame);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].status, hp::RxStatus::ok);
  EXPECT_EQ(r[0].type, hp::MessageType::command);
  EXPECT_EQ(r[0].counter, 1u);
  const auto& got = std::get<hp::Command>(*r[0].message);
  EXPECT_FLOAT_EQ(got.thrust_n, 4.905f);
  EXPECT_EQ(got.flags, HL_CMD_FLAG_ARM);

  s = c.ground.send(hp::Heartbeat{HL_CMD_FLAG_KILL}, buf);
  r = feed(c.vehicle, s.frame);
  EXPECT_EQ(std::get<hp::Heartbeat>(*r.at(0).message).flags, HL_CMD_FLAG_KILL);

  hp::ParamsPage page{};
  page.generation = 3;
  page.page = 2;
  page.page_count = HL_PARAM_PAGES;
  page.values[0] = 0.3f;
  s = c.ground.send(page, buf);
  ASSERT_TRUE(s.ok());
  r = feed(c.vehicle, s.frame);
  const auto& pg = std::get<hp::ParamsPage>(*r.at(0).message);
  EXPECT_EQ(pg.generation, 3);
  EXPECT_EQ(pg.values[0], 0.3f);

  // downlink
  hp::Telemetry t{};
  t.roll = 0.25f;
  t.battery_v = 11.5f;
  t.state = HL_SHIM_ARMED;
  t.last_command_seq = 1;
  s = c.vehicle.send(t, buf);
  ASSERT_EQ(s.frame.size(), 48u);
  r = feed(c.ground, s.frame);
  ASSERT_EQ(r.at(0).status, hp::RxStatus::ok);
  EXPECT_EQ(r[0].counter, 0u);
  const auto& tel = std::get<hp::Telemetry>(*r[0].message);
  EXPECT_FLOAT_EQ(tel.roll, 0.25f);
  EXPECT_EQ(tel.state, HL_SHIM_ARMED);

  s = c.vehicle.send(hp::ParamsAck{3, 2, HL_ACK_STAGED, HL_ACK_NO_SLOT, 0x04}, buf);
  r = feed(c.ground, s.frame);
  EXPECT_EQ(std::get<hp::ParamsAck>(*r.at(0).message).received_mask, 0x04);

  // a replay, and an empty / framed block through open()
  r = feed(c.ground, s.frame);
  EXPECT_EQ(r.at(0).status, hp::RxStatus::replay);
  EXPECT_FALSE(r[0].message.has_value());
  EXPECT_FALSE(c.ground.open({}).has_value());
  s = c.vehicle.send(t, buf);
  const auto opened = c.ground.open(s.frame.first(s.frame.size() - 1));
  ASSERT_TRUE(opened.has_value());
  EXPECT_EQ(opened->status, hp::RxStatus::ok);
  EXPECT_EQ(c.ground.counters().replays, 1u);
  EXPECT_EQ(hp::blocks_judged(c.ground.counters()), c.ground.counters().frames_accepted + 1u);
}

TEST(ProtocolCpp, SendStatuses) {
  hp::FrameBuffer buf{};
  hp::Endpoint lonely(hp::Role::ground, test_key());
  EXPECT_EQ(lonely.send(hp::Command{1, 0, 0, 0}, buf).status, hp::SendStatus::no_session);
  EXPECT_EQ(lonely.send_hello(HL_SHIM_DISARMED, buf).status, hp::SendStatus::wrong_role);
  Connected c;
  EXPECT_EQ(c.ground.send(hp::Telemetry{}, buf).status, hp::SendStatus::wrong_role);
  EXPECT_EQ(c.vehicle.send(hp::Command{}, buf).status, hp::SendStatus::wrong_role);
  EXPECT_EQ(c.vehicle.send_sync(1, 1, buf).status, hp::SendStatus::wrong_role);
  EXPECT_EQ(c.ground.send(hp::Command{100.0f, 0, 0, 0}, buf).status, hp::SendStatus::saturated);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const hp::Sent bad = c.ground.send(hp::Command{nan, 0, 0, 0}, buf);
  EXPECT_EQ(bad.status, hp::SendStatus::not_finite);
  EXPECT_TRUE(bad.frame.empty());
  EXPECT_FALSE(bad.ok());
  EXPECT_EQ(c.ground.send(hp::Command{1, 0, 0, 0x10}, buf).status,
            hp::SendStatus::invalid_argument);
  EXPECT_EQ(c.ground.send_sync(0, 1, buf).status, hp::SendStatus::invalid_argument);
  std::array<std::uint8_t, 17> small{};
  EXPECT_EQ(c.ground.send(hp::Command{}, small).status, hp::SendStatus::buffer_too_small);
  // 7: not a state, yet inside the enum's value range (0..7), so the cast itself is defined.
  EXPECT_EQ(c.vehicle.send_hello(static_cast<hl_shim_state>(7), buf).status,
            hp::SendStatus::invalid_argument);
  c.ground.raw().tx_counter = HL_COUNTER_RESYNC_AT;
  EXPECT_EQ(c.ground.send(hp::Command{}, buf).status, hp::SendStatus::counter_exhausted);
  EXPECT_TRUE(c.ground.needs_resync());
}

TEST(ProtocolCpp, HelloDecisions) {
  Connected c;
  hp::FrameBuffer buf{};
  // in session: a HELLO with our session_g needs nothing
  auto r = feed(c.ground, c.vehicle.send_hello(HL_SHIM_ARMED, buf).frame);
  const hp::Hello in_session = std::get<hp::Hello>(*r.at(0).message);
  EXPECT_EQ(in_session.session_g, c.ground.session_g());
  EXPECT_EQ(c.ground.on_hello(in_session), hp::HelloAction::none);
  // a vehicle reboot: a new challenge, no session -> a new SYNC
  hp::Endpoint rebooted(hp::Role::vehicle, test_key(), 43);
  r = feed(c.ground, rebooted.send_hello(HL_SHIM_DISARMED, buf).frame);
  const hp::Hello fresh = std::get<hp::Hello>(*r.at(0).message);
  EXPECT_EQ(c.ground.on_hello(fresh), hp::HelloAction::sync);
  hp::FrameBuffer sync_buf{};
  const hp::Sent sync = c.ground.send_sync(fresh.challenge, 0x77u, sync_buf);
  ASSERT_TRUE(sync.ok());
  // the SYNC is lost; the vehicle's next HELLO still offers the same challenge -> resend
  r = feed(c.ground, rebooted.send_hello(HL_SHIM_DISARMED, buf).frame);
  EXPECT_EQ(c.ground.on_hello(std::get<hp::Hello>(*r.at(0).message)), hp::HelloAction::resend_sync);
  const auto resend = c.ground.last_sync_frame();
  ASSERT_EQ(resend.size(), sync.frame.size());
  EXPECT_TRUE(std::equal(resend.begin(), resend.end(), sync.frame.begin()));
  // commands sealed meanwhile are not lost to the resend: counters keep running
  const hp::Sent cmd = c.ground.send(hp::Command{1, 0, 0, 0}, buf);
  hp::FrameBuffer cmd_copy{};
  std::copy(cmd.frame.begin(), cmd.frame.end(), cmd_copy.begin());
  const std::size_t cmd_len = cmd.frame.size();
  auto v = feed(rebooted, resend);
  EXPECT_TRUE(v.at(0).session_started);
  v = feed(rebooted, std::span<const std::uint8_t>(cmd_copy.data(), cmd_len));
  EXPECT_EQ(v.at(0).status, hp::RxStatus::ok);
  // a duplicate of the SYNC arriving late changes nothing
  v = feed(rebooted, resend);
  EXPECT_EQ(v.at(0).status, hp::RxStatus::replay);
  EXPECT_EQ(rebooted.session_g(), 0x77u);
  // renewal: our own session but the counters are nearly used up -> sync
  r = feed(c.ground, rebooted.send_hello(HL_SHIM_DISARMED, buf).frame);
  const hp::Hello own = std::get<hp::Hello>(*r.at(0).message);
  EXPECT_EQ(c.ground.on_hello(own), hp::HelloAction::none);
  c.ground.raw().tx_counter = HL_COUNTER_RESYNC_AT - 10;
  EXPECT_EQ(c.ground.on_hello(own), hp::HelloAction::sync);
}

TEST(ProtocolCpp, VerdictsMapToCounters) {
  Connected c;
  hp::FrameBuffer buf{};
  const hp::Sent s = c.ground.send(hp::Command{1, 0, 0, 0}, buf);
  std::vector<std::uint8_t> bad(s.frame.begin(), s.frame.end());
  bad[4] ^= 0x01;
  EXPECT_EQ(feed(c.vehicle, bad).at(0).status, hp::RxStatus::crc);
  const std::vector<std::uint8_t> junk{0x05, 0x01, 0x00};
  EXPECT_EQ(feed(c.vehicle, junk).at(0).status, hp::RxStatus::framing);
  const std::vector<std::uint8_t> run(70, 0x33);
  EXPECT_EQ(feed(c.vehicle, run).at(0).status, hp::RxStatus::oversize);
  EXPECT_EQ(c.vehicle.counters().crc_failures, 1u);
  EXPECT_EQ(c.vehicle.counters().framing_errors, 1u);
  EXPECT_EQ(c.vehicle.counters().oversize, 1u);
}
