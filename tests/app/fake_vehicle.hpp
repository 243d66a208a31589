// A stand-in for the lab, for the daemon's shell tests without the simulator: the real shim on
// its host HAL behind a pseudo-terminal (the daemon opens the slave through a symlink the test
// can re-point), and the Motive emulator serving a resting rigid body on 127.0.0.1 (unicast,
// any free port). No plant: the vehicle stays where it is; the link, the handshake, the
// parameter upload, arming, KILL and the vehicle's own state machine are all real.
#pragma once

#include <fcntl.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>

#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>
#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <nlohmann/json.hpp>

#include "common/system.hpp"
#include "hoverlink/protocol.hpp"
#include "hoverlink/shim/host_hal.h"
#include "natnet/emulator.hpp"

namespace hoverlink::testing {

inline const protocol::Key kShellTestKey = {0x10, 0x32, 0x54, 0x76, 0x98, 0xba, 0xdc, 0xfe,
                                            0x01, 0x23, 0x45, 0x67, 0x89, 0xab, 0xcd, 0xef};

inline std::string key_hex(const protocol::Key& key) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string text;
  for (const auto b : key) {
    text += kHex[b >> 4];
    text += kHex[b & 0xF];
  }
  return text;
}

// A fresh directory under the temp dir, removed at destruction (kept when the environment has
// HOVERLINK_KEEP_TEST_DIRS).
class TempDir {
 public:
  explicit TempDir(const std::string& stem) {
    std::string pattern = (std::filesystem::temp_directory_path() / (stem + "-XXXXXX")).string();
    if (::mkdtemp(pattern.data()) == nullptr) {
      throw std::runtime_error("mkdtemp failed");
    }
    path_ = pattern;
  }
  ~TempDir() {
    if (environment_variable("HOVERLINK_KEEP_TEST_DIRS")) {
      return;  // for a look at the logs after a run
    }
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  [[nodiscard]] std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

inline void write_key_file(const std::string& path, const protocol::Key& key) {
  {
    std::ofstream out(path);
    out << key_hex(key) << "\n";
  }
  ::chmod(path.c_str(), 0600);
}

inline void write_json(const std::string& path, const nlohmann::json& j) {
  std::ofstream out(path);
  out << j.dump(2) << "\n";
}

// A pty whose slave is set raw at once (before the daemon opens it, the default line
// discipline would echo what the vehicle writes back to it), published under `link`.
class RawPty {
 public:
  explicit RawPty(const std::string& link) : link_(link) {
    // Close-on-exec: a child process (the daemon under test) must not inherit the master, or
    // closing it here would not hang up the slave.
    auto pty = open_pty_master(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    master_ = pty.fd;
    slave_path_ = std::move(pty.slave_path);
    held_slave_ = ::open(slave_path_.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
    termios t{};
    ::tcgetattr(held_slave_, &t);
    ::cfmakeraw(&t);
    ::tcsetattr(held_slave_, TCSANOW, &t);
    std::error_code ec;
    std::filesystem::remove(link_, ec);
    std::filesystem::create_symlink(slave_path_, link_);
  }
  RawPty(const RawPty&) = delete;
  RawPty& operator=(const RawPty&) = delete;
  ~RawPty() {
    std::error_code ec;
    if (std::filesystem::read_symlink(link_, ec) == slave_path_) {
      std::filesystem::remove(link_, ec);
    }
    ::close(held_slave_);
    ::close(master_);
  }
  [[nodiscard]] int master() const { return master_; }
  [[nodiscard]] const std::string& link() const { return link_; }

 private:
  std::string link_;
  std::string slave_path_;
  int master_ = -1;
  int held_slave_ = -1;
};

// The real shim on a pty, ticked every millisecond on `io`, level and at rest.
class PtyVehicle {
 public:
  PtyVehicle(boost::asio::io_context& io, std::string link, const protocol::Key& key,
             std::uint32_t boot_id = 7)
      : timer_(io), link_(std::move(link)) {
    hl_host_init(&vehicle_, key.data(), boot_id, 0);
    hl_host_set_battery(&vehicle_, 11.1f);
    pty_ = std::make_unique<RawPty>(link_);
    start_ = std::chrono::steady_clock::now();
    arm();
  }
  ~PtyVehicle() { timer_.cancel(); }

  [[nodiscard]] const std::string& device() const { return link_; }
  [[nodiscard]] const hl_shim& shim() const { return *hl_host_shim(&vehicle_); }
  // The radio side of the serial port goes away (an unplugged adapter) and comes back.
  void unplug() { pty_.reset(); }
  void plug_in() { pty_ = std::make_unique<RawPty>(link_); }
  // The link is cut: bytes are neither delivered nor sent (the shim keeps running).
  bool connected = true;

 private:
  void arm() {
    timer_.expires_after(std::chrono::milliseconds(1));
    timer_.async_wait([this](const boost::system::error_code& ec) {
      if (!ec) {
        tick();
        arm();
      }
    });
  }
  void tick() {
    const auto elapsed = std::chrono::duration_cast<std::chrono::milliseconds>(
        std::chrono::steady_clock::now() - start_);
    const auto now_ms = static_cast<std::uint32_t>(elapsed.count());
    if (pty_) {
      std::uint8_t buffer[512];
      for (;;) {
        const ssize_t n = ::read(pty_->master(), buffer, sizeof buffer);
        if (n <= 0) break;
        if (connected) hl_host_serial_feed(&vehicle_, buffer, static_cast<std::size_t>(n));
      }
    }
    while (hl_host_now(&vehicle_) < now_ms) {
      hl_imu_sample imu{};
      imu.fz = HL_STANDARD_GRAVITY;
      hl_host_step(&vehicle_, 1, &imu);
    }
    std::uint8_t out[512];
    const std::size_t n = hl_host_serial_take(&vehicle_, out, sizeof out);
    if (n > 0 && pty_ && connected) {
      [[maybe_unused]] const ssize_t written = ::write(pty_->master(), out, n);
    }
  }

  boost::asio::steady_timer timer_;
  std::string link_;
  hl_host_vehicle vehicle_{};
  std::unique_ptr<RawPty> pty_;
  std::chrono::steady_clock::time_point start_;
};

// Motive: one rigid body "quad" (id 1) resting level on the floor, streamed unicast at 100 Hz.
inline std::unique_ptr<natnet::Emulator> make_motive(boost::asio::io_context& io) {
  natnet::EmulatorConfig ec;
  ec.address = "127.0.0.1";
  ec.command_port = 0;
  ec.multicast = false;
  ec.rate_hz = 100;
  auto quiet =
      std::make_shared<spdlog::logger>("motive", std::make_shared<spdlog::sinks::null_sink_mt>());
  auto motive = std::make_unique<natnet::Emulator>(io, ec, natnet::Emulator::TimeSource{}, quiet);
  motive->add_rigid_body(1, "quad");
  // Motive streams Y-up: the project's z (up) is Motive's y.
  motive->set_rigid_body(1, {0.0F, 0.05F, 0.0F}, {0, 0, 0, 1}, true);
  motive->start();
  return motive;
}

// The daemon's config for these tests: the repository's vehicle and control, the fake lab.
inline nlohmann::json shell_config(const TempDir& dir, const std::string& device,
                                   std::uint16_t motive_port) {
  const std::string src = HOVERLINK_SOURCE_DIR;
  return {{"include", {src + "/config/vehicle.json", src + "/config/control.json"}},
          {"link",
           {{"auth", "required"},
            {"key_file", dir.file("link.key")},
            {"serial", {{"device", device}, {"reopen_initial_ms", 20}, {"reopen_max_ms", 100}}}}},
          {"mocap",
           {{"server", "127.0.0.1"},
            {"interface", "127.0.0.1"},
            {"transport", "unicast"},
            {"command_port", motive_port},
            {"rigid_body", "quad"},
            {"handshake_timeout_s", 0.2},
            {"keepalive_interval_s", 0.2}}},
          {"operator", {{"socket", dir.file("run/hoverlink.sock")}}},
          {"recorder", {{"directory", dir.file("logs")}, {"prefix", "test"}}},
          {"logging", {{"level", "warn"}, {"status_line", "off"}}}};
}

}  // namespace hoverlink::testing
