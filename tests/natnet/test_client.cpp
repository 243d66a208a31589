// Client <-> emulator over 127.0.0.1, multicast and unicast: the handshake, samples with names
// and exposure times, models-changed re-requests, silence and reconnection, a restarted
// server, gaps and reordering, datagrams from foreign sources and garbage. Every wait is on
// an observable event with a timeout that only bounds a failure.
#include <gtest/gtest.h>
#include <unistd.h>

#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/udp.hpp>

#include "natnet/client.hpp"
#include "natnet/emulator.hpp"
#include "natnet/encoder.hpp"

namespace hoverlink::natnet {
namespace {

namespace asio = boost::asio;
using namespace std::chrono_literals;
using udp = asio::ip::udp;

// A data port of our own, so that parallel tests (and other modules' tests) do not share one.
std::uint16_t unique_port() {
  static int n = 0;
  return static_cast<std::uint16_t>(20000 + (getpid() % 2000) * 16 + (n++ % 16));
}

std::shared_ptr<spdlog::logger> quiet() {
  return std::make_shared<spdlog::logger>("test", std::make_shared<spdlog::sinks::null_sink_mt>());
}

class Loopback : public ::testing::Test {
 protected:
  // Runs the io_context until `done` holds or `timeout` passes; returns done().
  template <class Pred>
  bool run_until(Pred done, std::chrono::milliseconds timeout = 3000ms) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (!done()) {
      if (std::chrono::steady_clock::now() > deadline) {
        return false;
      }
      io.run_for(2ms);
    }
    return true;
  }

  void start(bool multicast, Version version, double rate_hz = 200,
             std::chrono::milliseconds silence = 500ms) {
    EmulatorConfig ec;
    ec.address = "127.0.0.1";
    ec.command_port = 0;
    ec.data_port = unique_port();
    ec.multicast = multicast;
    ec.multicast_interface = "127.0.0.1";  // loopback multicast: out of lo, looped back
    ec.version = version;
    ec.rate_hz = rate_hz;
    emulator = std::make_unique<Emulator>(io, ec, Emulator::TimeSource{}, quiet());
    emulator->add_rigid_body(1, "quad");
    emulator->add_rigid_body(2, "box");
    emulator->set_rigid_body(1, {0.1F, 0.5F, -0.2F}, {0, 0, 0, 1}, true);
    emulator->set_rigid_body(2, {1, 1, 1}, {0, 0, 0, 1}, false);
    emulator->start();
    config.server_address = "127.0.0.1";
    config.local_interface = "127.0.0.1";
    config.multicast = multicast;
    config.command_port = emulator->command_port();
    config.data_port = ec.data_port;
    config.handshake_timeout = 200ms;
    config.silence_timeout = silence;
    config.keepalive_interval = 50ms;
    config.reconnect_backoff_max = 400ms;
    client = std::make_unique<Client>(
        io, config, [this](const RigidBodySample& s) { on_sample(s); }, quiet());
    client->start();
  }

  void on_sample(const RigidBodySample& s) {
    samples.push_back(s);
    names.emplace_back(s.name);
  }

  asio::io_context io;
  ClientConfig config;
  std::unique_ptr<Emulator> emulator;
  std::unique_ptr<Client> client;
  std::vector<RigidBodySample> samples;
  std::vector<std::string> names;
};

TEST_F(Loopback, MulticastHandshakeDeliversNamedSamplesWithExposureTime) {
  config.rigid_body_name = "quad";
  start(true, {4, 1, 0, 0});
  ASSERT_TRUE(run_until([&] { return samples.size() >= 20 && !names.back().empty(); }))
      << "samples " << samples.size() << ", state " << to_string(client->state());
  EXPECT_EQ(client->state(), Client::State::streaming);
  ASSERT_TRUE(client->server_info());
  EXPECT_EQ(client->server_info()->app_name, "Motive");
  EXPECT_EQ(client->version(), (Version{4, 1, 0, 0}));
  EXPECT_EQ(client->tracked_id(), 1);
  const RigidBodySample& s = samples.back();
  EXPECT_EQ(s.id, 1);
  EXPECT_EQ(names.back(), "quad");
  EXPECT_EQ(s.position, (Vec3f{0.1F, 0.5F, -0.2F}));
  EXPECT_EQ(s.orientation, (Quatf{0, 0, 0, 1}));
  EXPECT_TRUE(s.tracking_valid);
  EXPECT_EQ(s.latency_source, LatencySource::high_res_ticks);
  EXPECT_EQ(s.system_latency, 4000us);  // the emulator's 2.5 ms + 1.5 ms
  EXPECT_EQ(s.mid_exposure, s.received - 4000us);
  for (const auto& x : samples) {
    EXPECT_EQ(x.id, 1);  // only the tracked body
  }
  const auto& c = client->counters();
  EXPECT_EQ(c.parse_errors_total(), 0U);
  EXPECT_EQ(c.foreign_packets, 0U);
  EXPECT_GE(c.model_defs, 1U);
  EXPECT_GE(client->system_latency().count, 20U);
  EXPECT_NEAR(client->system_latency().mean, 0.004, 1e-6);
  EXPECT_NEAR(client->software_latency().mean, 0.0015, 1e-6);
}

// The emulator's clock is steady_clock, so the exposure time the server stamped is known here:
// the client's mapped mid-exposure must come after it by no more than the loopback transit.
TEST_F(Loopback, MappedExposureTimeMatchesTheServerClock) {
  start(true, {3, 0, 0, 0});
  std::vector<
      std::pair<std::chrono::steady_clock::time_point, std::chrono::steady_clock::time_point>>
      pairs;
  client->set_frame_handler([&](std::span<const std::uint8_t>, const FrameInfo& info,
                                std::chrono::steady_clock::time_point rx) {
    const auto exposure = std::chrono::steady_clock::time_point(
        std::chrono::duration_cast<std::chrono::steady_clock::duration>(ticks_to_duration(
            info.suffix.camera_mid_exposure, emulator->config().clock_frequency_hz)));
    const ExposureTime t =
        map_exposure_time(info.suffix, info.version, emulator->config().clock_frequency_hz, rx);
    pairs.emplace_back(exposure, t.mid_exposure);
  });
  ASSERT_TRUE(run_until([&] { return pairs.size() >= 20; }));
  for (const auto& [truth, mapped] : pairs) {
    EXPECT_GE(mapped - truth, -1us);   // tick rounding only
    EXPECT_LT(mapped - truth, 100ms);  // loopback transit plus scheduling on a busy machine
  }
}

TEST_F(Loopback, EveryVersionStreamsOverMulticast) {
  for (const Version v :
       {Version{2, 5, 0, 0}, Version{2, 6, 0, 0}, Version{2, 9, 0, 0}, Version{3, 0, 0, 0},
        Version{3, 1, 0, 0}, Version{4, 0, 0, 0}, Version{4, 1, 0, 0}, Version{4, 2, 0, 0}}) {
    SCOPED_TRACE(v.to_string());
    samples.clear();
    names.clear();
    client.reset();
    emulator.reset();
    start(true, v);
    ASSERT_TRUE(run_until([&] { return samples.size() >= 10 && !names.back().empty(); }));
    EXPECT_EQ(client->counters().parse_errors_total(), 0U);
    bool saw_valid = false;
    bool saw_lost = false;
    for (const auto& s : samples) {
      (s.id == 1 ? saw_valid : saw_lost) = true;
      EXPECT_EQ(s.tracking_valid, s.id == 1);
    }
    EXPECT_TRUE(saw_valid && saw_lost);
    EXPECT_EQ(samples.back().latency_source,
              v.at_least(3, 0) ? LatencySource::high_res_ticks : LatencySource::latency_field);
  }
}

TEST_F(Loopback, UnicastWithKeepAlives) {
  config.rigid_body_id = 1;
  start(false, {4, 1, 0, 0});
  ASSERT_TRUE(run_until([&] {
    return samples.size() >= 20 && emulator->counters().keepalives >= 3;
  })) << samples.size()
      << " samples, " << emulator->counters().keepalives << " keep-alives";
  EXPECT_EQ(client->state(), Client::State::streaming);
  EXPECT_EQ(emulator->unicast_clients(), 1U);
  EXPECT_GE(client->counters().keepalives_sent, 3U);
  EXPECT_EQ(samples.back().name, "quad");
  EXPECT_EQ(client->counters().parse_errors_total(), 0U);
}

TEST_F(Loopback, ModelsChangedMakesTheClientAskAgain) {
  start(true, {4, 1, 0, 0});
  ASSERT_TRUE(
      run_until([&] { return client->state() == Client::State::streaming && samples.size() > 5; }));
  const auto before = emulator->counters().model_def_requests;
  emulator->add_rigid_body(7, "newcomer");
  emulator->set_rigid_body(7, {0, 0, 0}, {0, 0, 0, 1}, true);
  ASSERT_TRUE(run_until([&] { return client->model_def().rigid_body(7) != nullptr; }));
  EXPECT_GT(emulator->counters().model_def_requests, before);
  samples.clear();
  names.clear();
  ASSERT_TRUE(run_until([&] { return !samples.empty() && samples.back().id == 7; }));
  EXPECT_EQ(names.back(), "newcomer");
}

TEST_F(Loopback, SilentServerIsNoticedAndReconnected) {
  start(true, {3, 1, 0, 0});
  ASSERT_TRUE(run_until([&] { return client->state() == Client::State::streaming; }));
  std::vector<Client::State> states;
  client->set_state_handler([&](Client::State s) { states.push_back(s); });
  emulator->set_streaming(false);
  ASSERT_TRUE(run_until([&] { return client->counters().silences >= 1; }));
  // The server still answers the handshake, but without frames the client is not streaming,
  // and it notices the silence again.
  EXPECT_FALSE(run_until([&] { return client->state() == Client::State::streaming; }, 300ms));
  ASSERT_TRUE(run_until([&] { return client->counters().silences >= 2; }));
  EXPECT_NE(client->state(), Client::State::streaming);
  const auto connects = emulator->counters().connects;
  emulator->set_streaming(true);
  ASSERT_TRUE(run_until([&] { return client->state() == Client::State::streaming; }));
  EXPECT_GT(emulator->counters().connects, connects - 1);
  ASSERT_GE(states.size(), 2U);
  EXPECT_EQ(states.front(), Client::State::connecting);
  EXPECT_EQ(states.back(), Client::State::streaming);
}

TEST_F(Loopback, ServerThatIsDownAtFirstIsReachedWithBackoff) {
  // The client starts first; the server appears later on the port the client knows.
  EmulatorConfig ec;
  ec.command_port = 0;
  ec.data_port = unique_port();
  ec.multicast_interface = "127.0.0.1";
  ec.rate_hz = 200;
  // Reserve a command port by binding and releasing it.
  std::uint16_t port = 0;
  {
    udp::socket probe(io, udp::endpoint(asio::ip::make_address_v4("127.0.0.1"), 0));
    port = probe.local_endpoint().port();
  }
  config.server_address = "127.0.0.1";
  config.local_interface = "127.0.0.1";
  config.command_port = port;
  config.data_port = ec.data_port;
  config.handshake_timeout = 50ms;
  config.reconnect_backoff_max = 200ms;
  client = std::make_unique<Client>(
      io, config, [this](const RigidBodySample& s) { on_sample(s); }, quiet());
  client->start();
  ASSERT_TRUE(run_until([&] { return client->counters().connect_requests >= 3; }));
  EXPECT_EQ(client->state(), Client::State::connecting);
  ec.command_port = port;
  emulator = std::make_unique<Emulator>(io, ec, Emulator::TimeSource{}, quiet());
  emulator->add_rigid_body(1, "quad");
  emulator->start();
  ASSERT_TRUE(run_until([&] { return !samples.empty(); }));
  EXPECT_EQ(client->state(), Client::State::streaming);
}

TEST_F(Loopback, RestartedServerGapsAndReorderingAreCounted) {
  start(true, {4, 1, 0, 0}, /*rate_hz=*/0, /*silence=*/10s);  // frames only when published here
  ASSERT_TRUE(run_until([&] { return client->state() == Client::State::requesting_models; }));
  auto publish = [&](std::int32_t n) {
    const auto frames = client->counters().frames + client->counters().frames_reordered;
    emulator->scene().set_next_frame_number(n);
    emulator->publish_frame();
    return run_until(
        [&] { return client->counters().frames + client->counters().frames_reordered > frames; });
  };
  ASSERT_TRUE(publish(5000));
  ASSERT_TRUE(publish(5001));
  ASSERT_TRUE(publish(5005));  // 3 missed
  EXPECT_EQ(client->counters().frame_gaps, 1U);
  EXPECT_EQ(client->counters().frames_missed, 3U);
  ASSERT_TRUE(publish(5003));  // late: dropped
  ASSERT_TRUE(publish(5005));  // duplicate: dropped
  EXPECT_EQ(client->counters().frames_reordered, 2U);
  const auto delivered = samples.size();
  emulator->restart(1);
  ASSERT_TRUE(publish(1));
  EXPECT_EQ(client->counters().server_restarts, 1U);
  EXPECT_GT(samples.size(), delivered);  // the new sequence is delivered
  ASSERT_TRUE(publish(2));
  EXPECT_EQ(client->counters().frames_reordered, 2U);
}

TEST_F(Loopback, ForeignSourcesAndGarbageAreCountedAndDropped) {
  start(false, {4, 1, 0, 0});
  ASSERT_TRUE(run_until([&] { return client->state() == Client::State::streaming; }));
  const udp::endpoint to(asio::ip::make_address_v4("127.0.0.1"), client->command_local_port());
  // A well-formed frame with a body id the emulator does not have, from 127.0.0.2.
  FrameBuilder intruder({4, 1, 0, 0});
  intruder.add_rigid_body(99, "intruder");
  std::vector<std::uint8_t> frame;
  ASSERT_EQ(intruder.encode_next_frame(1s, frame), EncodeStatus::ok);
  udp::socket foreign(io, udp::endpoint(asio::ip::make_address_v4("127.0.0.2"), 0));
  foreign.send_to(asio::buffer(frame), to);
  ASSERT_TRUE(run_until([&] { return client->counters().foreign_packets >= 1; }));
  // Garbage from the server's own address: a parse error, counted by kind.
  udp::socket local(io, udp::endpoint(asio::ip::make_address_v4("127.0.0.1"), 0));
  const std::vector<std::uint8_t> junk = {7, 0, 200, 0, 1, 2, 3};
  local.send_to(asio::buffer(junk), to);
  std::vector<std::uint8_t> truncated(frame.begin(), frame.begin() + 30);
  truncated[2] = 26;
  truncated[3] = 0;
  local.send_to(asio::buffer(truncated), to);
  ASSERT_TRUE(run_until([&] { return client->counters().parse_errors_total() >= 2; }));
  EXPECT_EQ(client->counters().parse_errors[static_cast<std::size_t>(ErrorKind::bad_header)], 1U);
  for (const auto& s : samples) {
    EXPECT_NE(s.id, 99);
  }
  // Still streaming from the real server.
  const auto n = samples.size();
  ASSERT_TRUE(run_until([&] { return samples.size() > n + 5; }));
}

TEST_F(Loopback, EmulatorAnswersEchoAndUnknownRequests) {
  start(true, {4, 1, 0, 0});
  udp::socket s(io, udp::endpoint(asio::ip::make_address_v4("127.0.0.1"), 0));
  const udp::endpoint server(asio::ip::make_address_v4("127.0.0.1"), emulator->command_port());
  std::vector<std::uint8_t> req;
  const std::uint8_t stamp[8] = {1, 2, 3, 4, 5, 6, 7, 8};
  encode_message(MessageId::echo_request, stamp, req);
  s.send_to(asio::buffer(req), server);
  std::vector<std::uint8_t> buf(2048);
  udp::endpoint from;
  std::size_t got = 0;
  s.async_receive_from(
      asio::buffer(buf), from,
      [&](const boost::system::error_code& ec, std::size_t n) { got = ec ? 0 : n; });
  ASSERT_TRUE(run_until([&] { return got > 0; }));
  ASSERT_EQ(got, 4U + 16U);
  EXPECT_EQ(buf[0], static_cast<std::uint8_t>(MessageId::echo_response));
  EXPECT_TRUE(std::equal(stamp, stamp + 8, buf.begin() + 4));
  encode_message(static_cast<MessageId>(77), {}, req);
  s.send_to(asio::buffer(req), server);
  got = 0;
  s.async_receive_from(
      asio::buffer(buf), from,
      [&](const boost::system::error_code& ec, std::size_t n) { got = ec ? 0 : n; });
  ASSERT_TRUE(run_until([&] { return got > 0; }));
  EXPECT_EQ(buf[0], static_cast<std::uint8_t>(MessageId::unrecognized_request));
  EXPECT_EQ(emulator->counters().echoes, 1U);
  EXPECT_EQ(emulator->counters().unrecognized, 1U);
}

TEST_F(Loopback, InjectedTimeSourceStampsFrames) {
  // A virtual clock: the frames' ticks follow it, not the wall.
  std::chrono::nanoseconds virtual_now = 3600s;
  start(true, {4, 1, 0, 0}, 0, 10s);
  emulator->set_time_source([&] { return virtual_now; });
  std::vector<std::uint64_t> transmits;
  client->set_frame_handler([&](std::span<const std::uint8_t>, const FrameInfo& info, auto) {
    transmits.push_back(info.suffix.transmit);
  });
  ASSERT_TRUE(run_until([&] { return client->version().has_value(); }));
  emulator->publish_frame();
  virtual_now += 10ms;
  emulator->publish_frame();
  ASSERT_TRUE(run_until([&] { return transmits.size() >= 2; }));
  EXPECT_EQ(transmits[0], 3600ULL * 10'000'000ULL);
  EXPECT_EQ(transmits[1] - transmits[0], 100'000U);
}

}  // namespace
}  // namespace hoverlink::natnet
