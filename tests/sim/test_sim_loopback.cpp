// Loopback mode in real time (integration): a tiny client reads NatNet from the emulator and
// speaks the link over the pseudo-terminal (HELLO -> SYNC, one COMMAND), all on one io_context;
// the pty symlink is replaced at start and removed at stop. The daemon's own loopback tests
// (daemon/app) drive the whole daemon against the same program.
#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <thread>

#include <gtest/gtest.h>
#include <boost/asio/io_context.hpp>
#include <boost/asio/posix/stream_descriptor.hpp>
#include <boost/asio/steady_timer.hpp>

#include "batch_util.hpp"
#include "estimation/estimator.hpp"
#include "link/ground_link.hpp"
#include "natnet/client.hpp"
#include "sim/loopback.hpp"

namespace hoverlink::sim {
namespace {

namespace asio = boost::asio;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Runs the io_context until `done` or the timeout (which only bounds a failure).
bool run_until(asio::io_context& io, const std::function<bool()>& done, double timeout_s) {
  const auto t0 = Clock::now();
  while (!done()) {
    if (seconds_since(t0) > timeout_s) {
      return false;
    }
    io.run_for(std::chrono::milliseconds(5));
  }
  return true;
}

struct Rig {
  fs::path dir = fs::temp_directory_path() / ("hoverlink-loopback-" + std::to_string(::getpid()));
  LoopbackConfig config;
  BatchSetup setup = testing::setup_of("demo");

  Rig() {
    fs::create_directories(dir);
    config.pty_link = (dir / "pty").string();
    config.natnet.command_port = 0;  // any free port
    config.natnet.multicast = false;
    config.natnet.rate_hz = 0;
    config.key = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16};
  }
  ~Rig() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

TEST(Loopback, NatNetFromTheEmulatorAndACommandOverThePty) {
  Rig rig;
  asio::io_context io;
  LoopbackSim sim(io, rig.setup.vehicle, rig.setup.sim, {}, rig.config, 77);
  sim.start();
  EXPECT_EQ(sim.ready_line(), "ready pty=" + rig.config.pty_link +
                                  " natnet=127.0.0.1:" + std::to_string(sim.natnet_command_port()));
  ASSERT_TRUE(fs::is_symlink(rig.config.pty_link));
  EXPECT_EQ(fs::read_symlink(rig.config.pty_link).string(), sim.pty_slave_path());

  // NatNet: the emulator's frames, the vehicle resting on the floor.
  natnet::ClientConfig nc;
  nc.server_address = "127.0.0.1";
  nc.command_port = sim.natnet_command_port();
  nc.multicast = false;
  nc.rigid_body_name = "quad";
  int samples = 0;
  estimation::PoseSample last;
  natnet::Client client(io, nc, [&](const natnet::RigidBodySample& s) {
    ++samples;
    last = estimation::PoseSample::from_motive(
        estimation::MotiveUpAxis::y, 0.0, Eigen::Vector3d(s.position.x, s.position.y, s.position.z),
        Eigen::Quaterniond(s.orientation.qw, s.orientation.qx, s.orientation.qy, s.orientation.qz),
        s.tracking_valid);
  });
  client.start();

  // The link: open the slave as the daemon would, and run the ground's link logic on it.
  const int fd = ::open(rig.config.pty_link.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
  ASSERT_GE(fd, 0);
  asio::posix::stream_descriptor port(io, fd);
  link::GroundLinkConfig lc;
  lc.key = rig.config.key;
  std::mt19937 rng(5);
  link::GroundLink ground(lc, [&] { return static_cast<std::uint32_t>(rng()); });
  const auto t0 = Clock::now();
  const link::FrameSink sink = [&](std::span<const std::uint8_t> frame) {
    return ::write(fd, frame.data(), frame.size()) == static_cast<ssize_t>(frame.size());
  };
  ground.on_port_state(true, 0.0);
  std::vector<std::uint8_t> buffer(512);
  std::size_t bytes_in = 0;
  std::function<void()> read;
  read = [&] {
    port.async_read_some(asio::buffer(buffer),
                         [&](const boost::system::error_code& ec, std::size_t n) {
                           if (ec) {
                             return;
                           }
                           bytes_in += n;
                           ground.on_bytes({buffer.data(), n}, seconds_since(t0), sink);
                           read();
                         });
  };
  read();

  ASSERT_TRUE(run_until(
      io, [&] { return samples >= 20 && ground.health(seconds_since(t0)).in_session; }, 10.0))
      << samples << " NatNet samples, " << bytes_in << " bytes from the vehicle";
  EXPECT_TRUE(last.tracking_valid);
  EXPECT_NEAR(last.position_m.z(), 0.0, 0.005);  // the pivot on the floor, Y-up mapped to z up

  protocol::Command command{};  // thrust 0, no ARM: a valid COMMAND the vehicle accepts
  ASSERT_TRUE(ground.send_command(command, seconds_since(t0), sink));
  ASSERT_TRUE(run_until(
      io, [&] { return sim.vehicle().shim().counters.commands >= 1; }, 5.0));
  // ... and its telemetry comes back with the round trip through the paced line.
  ASSERT_TRUE(run_until(
      io, [&] { return ground.health(seconds_since(t0)).rtt.samples >= 1; }, 5.0));
  const auto& health = ground.health(seconds_since(t0));
  EXPECT_GT(health.rtt.last_s, 0.015);  // ~30 bytes each way at 38,400 baud plus the XBee
  EXPECT_LT(health.rtt.last_s, 0.5);
  EXPECT_EQ(health.ground_rx.crc_failures + health.ground_rx.auth_failures, 0U);
  EXPECT_EQ(sim.vehicle().shim().state, HL_SHIM_DISARMED);

  // Virtual time keeps up with the wall clock.
  EXPECT_NEAR(sim.virtual_time(), seconds_since(t0), 0.2);
  EXPECT_GT(sim.stats().mocap_frames_published, 20U);

  client.stop();
  port.close();
  sim.stop();
  EXPECT_FALSE(fs::exists(fs::symlink_status(rig.config.pty_link)));
}

TEST(Loopback, AStaleSymlinkIsReplacedAndAFileIsRefused) {
  Rig rig;
  fs::create_symlink("/dev/null", rig.config.pty_link);  // a previous run's link
  {
    asio::io_context io;
    LoopbackSim sim(io, rig.setup.vehicle, rig.setup.sim, {}, rig.config, 1);
    sim.start();
    EXPECT_EQ(fs::read_symlink(rig.config.pty_link).string(), sim.pty_slave_path());
    EXPECT_NE(sim.pty_slave_path(), "/dev/null");
    io.run_for(std::chrono::milliseconds(50));
    EXPECT_GT(sim.virtual_time(), 0.02);
  }  // destroyed: stopped, symlink gone
  EXPECT_FALSE(fs::exists(fs::symlink_status(rig.config.pty_link)));
  { std::ofstream(rig.config.pty_link) << "not a link"; }
  asio::io_context io;
  LoopbackSim sim(io, rig.setup.vehicle, rig.setup.sim, {}, rig.config, 1);
  EXPECT_THROW(sim.start(), std::runtime_error);
}

TEST(Loopback, CatchesUpWhenLateWithoutDrifting) {
  Rig rig;
  asio::io_context io;
  LoopbackSim sim(io, rig.setup.vehicle, rig.setup.sim, {}, rig.config, 1);
  const auto t_start = Clock::now();
  sim.start();
  io.run_for(std::chrono::milliseconds(100));
  // The process is late (here: it does not run its io_context for 150 ms).
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  const double before = sim.virtual_time();
  const auto t_late = Clock::now();
  ASSERT_TRUE(run_until(
      io, [&] { return sim.virtual_time() > before + 0.14; }, 2.0));
  EXPECT_LT(seconds_since(t_late), 0.05);  // caught up at the next tick, many steps at once
  EXPECT_GE(sim.stats().max_catch_up_steps, 100U);
  io.run_for(std::chrono::milliseconds(100));
  // No drift: virtual time is the wall time since start, to within a tick or two.
  EXPECT_NEAR(sim.virtual_time(), seconds_since(t_start), 0.01);
  EXPECT_LE(sim.virtual_time(), seconds_since(t_start));
  sim.stop();
}

}  // namespace
}  // namespace hoverlink::sim
