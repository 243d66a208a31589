// The serial port to the XBee modem (or, in loopback, the simulator's pseudo-terminal).
//
// One Boost.Asio serial_port on the daemon's io_context. It opens the device raw at the
// configured baud, 8N1, no flow control, exclusive (TIOCEXCL), with input flushed; asks for
// low latency where the device supports it (ASYNC_LOW_LATENCY on UARTs, latency_timer = 1 ms
// on FTDI USB adapters); and when the device goes away (EOF, I/O error, unplug) it closes,
// says so, and reopens with exponential backoff, for as long as the daemon runs. Unlike
// mavlink-router, a lost port is never a reason to exit.
//
// Each frame is written with one write(2), so that the XBee sends it in one RF packet
// (facts/link.md); a short write is completed asynchronously and counted.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/serial_port.hpp>
#include <boost/asio/steady_timer.hpp>

#include "common/config_reader.hpp"

namespace hoverlink::link {

struct SerialPortConfig {
  std::string device;  // e.g. /dev/ttyUSB0, /dev/serial/by-id/..., or a pty symlink
  unsigned baud = 38400;
  std::chrono::milliseconds reopen_initial{100};
  std::chrono::milliseconds reopen_max{5000};
  bool low_latency = true;
};

// Reads the "serial" section: {"device", "baud", "reopen_initial_ms", "reopen_max_ms",
// "low_latency"}.
SerialPortConfig parse_serial_config(ConfigReader& reader);

struct SerialPortStats {
  std::uint64_t opens = 0;
  std::uint64_t open_failures = 0;
  std::uint64_t losses = 0;  // open port lost (EOF or error)
  std::uint64_t bytes_in = 0;
  std::uint64_t bytes_out = 0;
  std::uint64_t frames_out = 0;
  std::uint64_t short_writes = 0;    // a frame that needed more than one write(2)
  std::uint64_t frames_refused = 0;  // write_frame while closed, or queue over its bound
};

enum class WriteResult { written, queued, not_open, queue_full };

class SerialPort {
 public:
  using Clock = std::chrono::steady_clock;
  struct Handlers {
    // Bytes read, with the time the read completed.
    std::function<void(std::span<const std::uint8_t>, Clock::time_point)> on_bytes;
    // The port opened (open = true) or was lost/failed to open (open = false), and why.
    std::function<void(bool open, const std::string& why)> on_state;
  };

  SerialPort(boost::asio::io_context& io, SerialPortConfig config, Handlers handlers);
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;
  ~SerialPort();

  // Opens the port now, or schedules the next attempt.
  void start();
  // Closes the port and cancels every pending operation and timer. Safe to call twice.
  void stop();

  // Writes one frame in one write(2). Must be called on the io_context's thread.
  WriteResult write_frame(std::span<const std::uint8_t> frame);

  [[nodiscard]] bool is_open() const { return port_.is_open(); }
  [[nodiscard]] const SerialPortStats& stats() const { return stats_; }
  [[nodiscard]] const SerialPortConfig& config() const { return config_; }

 private:
  void try_open();
  void schedule_reopen(const std::string& why);
  void configure_low_latency();
  void start_read();
  void lose(const std::string& why);
  void write_pending();
  WriteResult write_bytes(std::span<const std::uint8_t> bytes);  // one frame, as it goes out

  SerialPortConfig config_;
  Handlers handlers_;
  boost::asio::serial_port port_;
  boost::asio::steady_timer reopen_timer_;
  std::chrono::milliseconds backoff_;
  std::vector<std::uint8_t> read_buffer_;
  std::deque<std::uint8_t> pending_;  // tail of a short write, written asynchronously
  bool writing_ = false;
  bool stopped_ = true;
  std::string last_failure_;  // so a failing reopen is said once, not every attempt
  bool reported_down_ = false;
  bool delimiter_due_ = false;  // one 0x00 goes before the first frame after each open
  SerialPortStats stats_;
};

}  // namespace hoverlink::link
