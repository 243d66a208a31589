#include "link/serial_port.hpp"

#include <filesystem>
#include <memory>

#include <gtest/gtest.h>
#include <boost/asio/io_context.hpp>

#include "pty_pair.hpp"

namespace hoverlink::link {
namespace {

using namespace std::chrono_literals;
using hoverlink::testing::PtyPair;

// Runs the io_context until `done` holds; the timeout only bounds a failure.
template <typename Predicate>
bool run_until(boost::asio::io_context& io, Predicate done,
               std::chrono::milliseconds timeout = 5000ms) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done() && std::chrono::steady_clock::now() < deadline) {
    io.restart();
    io.run_for(10ms);
  }
  return done();
}

struct Recorder {
  std::vector<std::uint8_t> bytes;
  int opened = 0;
  int lost = 0;
  std::string last_why;
  SerialPort::Handlers handlers() {
    return {[this](std::span<const std::uint8_t> data, SerialPort::Clock::time_point) {
              bytes.insert(bytes.end(), data.begin(), data.end());
            },
            [this](bool open, const std::string& why) {
              (open ? opened : lost) += 1;
              last_why = why;
            }};
  }
};

// What the far end reads for the first frame after an open: 0x00, then the frame.
std::vector<std::uint8_t> with_leading_delimiter(const std::vector<std::uint8_t>& frame) {
  std::vector<std::uint8_t> bytes{0x00};
  bytes.insert(bytes.end(), frame.begin(), frame.end());
  return bytes;
}

SerialPortConfig config_for(const std::string& device) {
  SerialPortConfig config;
  config.device = device;
  config.reopen_initial = 10ms;
  config.reopen_max = 40ms;
  return config;
}

TEST(SerialPort, OpensReadsAndWritesWholeFrames) {
  boost::asio::io_context io;
  PtyPair pty;
  Recorder recorder;
  SerialPort port(io, config_for(pty.slave_path()), recorder.handlers());
  port.start();
  ASSERT_TRUE(port.is_open());
  EXPECT_EQ(recorder.opened, 1);

  pty.write({0x01, 0x02, 0x00, 0x7E});
  ASSERT_TRUE(run_until(io, [&] { return recorder.bytes.size() == 4; }));
  EXPECT_EQ(recorder.bytes, (std::vector<std::uint8_t>{0x01, 0x02, 0x00, 0x7E}));

  // The first frame after the open goes out behind one delimiter (SPEC §2), in the same write;
  // the next ones as they are.
  const std::vector<std::uint8_t> frame{0x05, 0x11, 0x22, 0x33, 0x00};
  EXPECT_EQ(port.write_frame(frame), WriteResult::written);
  EXPECT_EQ(pty.read(frame.size() + 1, 2000ms), with_leading_delimiter(frame));
  EXPECT_EQ(port.write_frame(frame), WriteResult::written);
  EXPECT_EQ(pty.read(frame.size(), 2000ms), frame);
  EXPECT_EQ(port.stats().frames_out, 2U);
  EXPECT_EQ(port.stats().bytes_out, 2 * frame.size() + 1);
  EXPECT_EQ(port.stats().bytes_in, 4U);
}

TEST(SerialPort, RawModePassesEveryByteValueUnchanged) {
  boost::asio::io_context io;
  PtyPair pty;
  Recorder recorder;
  SerialPort port(io, config_for(pty.slave_path()), recorder.handlers());
  port.start();
  std::vector<std::uint8_t> all(256);
  for (int i = 0; i < 256; ++i) {
    all[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(i);
  }
  // Raw mode matters here: CR/LF translation, XON/XOFF or a line discipline would alter these.
  EXPECT_EQ(port.write_frame(all), WriteResult::written);
  EXPECT_EQ(pty.read(all.size() + 1, 2000ms), with_leading_delimiter(all));
}

TEST(SerialPort, MissingDeviceIsRetriedWithBackoffAndOpensWhenItAppears) {
  boost::asio::io_context io;
  const auto link = std::filesystem::path(::testing::TempDir()) / "hoverlink-test-serial-late";
  std::filesystem::remove(link);
  Recorder recorder;
  SerialPort port(io, config_for(link.string()), recorder.handlers());
  port.start();
  EXPECT_FALSE(port.is_open());
  EXPECT_EQ(recorder.lost, 1);  // said once, not on every retry
  EXPECT_EQ(port.write_frame(std::vector<std::uint8_t>{1, 0}), WriteResult::not_open);
  ASSERT_TRUE(run_until(io, [&] { return port.stats().open_failures >= 3; }));
  EXPECT_EQ(recorder.lost, 1);

  PtyPair pty;
  std::filesystem::create_symlink(pty.slave_path(), link);
  ASSERT_TRUE(run_until(io, [&] { return port.is_open(); }));
  EXPECT_EQ(recorder.opened, 1);
  std::filesystem::remove(link);
}

TEST(SerialPort, PeerClosedIsNoticedAndTheNewPeerIsReopened) {
  boost::asio::io_context io;
  const auto link = std::filesystem::path(::testing::TempDir()) / "hoverlink-test-serial-reopen";
  std::filesystem::remove(link);
  auto first = std::make_unique<PtyPair>();
  std::filesystem::create_symlink(first->slave_path(), link);
  Recorder recorder;
  SerialPort port(io, config_for(link.string()), recorder.handlers());
  port.start();
  ASSERT_TRUE(port.is_open());

  // The simulator (or a USB adapter) goes away: the pending read fails.
  first.reset();
  ASSERT_TRUE(run_until(io, [&] { return recorder.lost == 1; }));
  EXPECT_FALSE(port.is_open());
  EXPECT_NE(recorder.last_why.find("lost"), std::string::npos) << recorder.last_why;
  EXPECT_EQ(port.stats().losses, 1U);

  // It comes back under the same name: the port reopens by itself and works.
  PtyPair second;
  std::filesystem::remove(link);
  std::filesystem::create_symlink(second.slave_path(), link);
  ASSERT_TRUE(run_until(io, [&] { return port.is_open(); }));
  EXPECT_EQ(recorder.opened, 2);
  second.write({0x42, 0x00});
  ASSERT_TRUE(run_until(io, [&] { return recorder.bytes.size() == 2; }));
  const std::vector<std::uint8_t> frame{0x09, 0x08, 0x00};
  EXPECT_EQ(port.write_frame(frame), WriteResult::written);
  EXPECT_EQ(second.read(frame.size() + 1, 2000ms), with_leading_delimiter(frame))
      << "a reopened port starts with a delimiter again";
  std::filesystem::remove(link);
}

TEST(SerialPort, StopCancelsEverything) {
  boost::asio::io_context io;
  PtyPair pty;
  Recorder recorder;
  SerialPort port(io, config_for(pty.slave_path()), recorder.handlers());
  port.start();
  port.stop();
  port.stop();
  EXPECT_FALSE(port.is_open());
  io.restart();
  io.run_for(50ms);  // nothing pending may fire after stop(): the handlers stay silent
  EXPECT_EQ(recorder.lost, 0);
  EXPECT_EQ(port.write_frame(std::vector<std::uint8_t>{1, 0}), WriteResult::not_open);
}

TEST(SerialConfig, ValidatesAndNamesTheKey) {
  const auto doc = nlohmann::json::parse(R"({"device": "/dev/ttyUSB0", "baud": 12})");
  ConfigReader reader(doc, "/link/serial");
  try {
    parse_serial_config(reader);
    FAIL() << "baud 12 accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), "/link/serial/baud");
  }
  const auto good = nlohmann::json::parse(R"({"device": "/dev/ttyUSB0"})");
  ConfigReader good_reader(good, "/link/serial");
  const auto config = parse_serial_config(good_reader);
  EXPECT_EQ(config.baud, 38400U);
  EXPECT_TRUE(config.low_latency);
}

}  // namespace
}  // namespace hoverlink::link
