#include "link/serial_port.hpp"

#include <fcntl.h>
#include <linux/serial.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <spdlog/spdlog.h>
#include <boost/asio/write.hpp>

#include "common/system.hpp"

namespace hoverlink::link {
namespace {

// Bound on bytes waiting behind a short write: about 130 ms of line time at 38,400 baud. More
// than that means the port is not draining, and stale commands must not pile up behind it.
constexpr std::size_t kMaxPendingBytes = 512;
constexpr std::size_t kReadBufferBytes = 512;
// Latency timer (ms) we ask of FTDI adapters: their default of 16 ms would add up to 16 ms to
// every telemetry frame (facts/link.md).
constexpr int kFtdiLatencyTimerMs = 1;
// The frame delimiter (protocol/SPEC.md §2). One goes out before the first frame after each open:
// a partial frame that the vehicle's decoder holds from before a loss ends there, so the first
// frame decodes instead of being lost with it (an empty block is ignored and not counted).
constexpr std::uint8_t kFrameDelimiter = 0x00;

// FTDI USB adapters expose their receive latency timer in sysfs. Lower it to 1 ms if we may;
// otherwise say how.
void tune_ftdi_latency_timer(const std::string& device) {
  std::error_code ec;
  const auto real = std::filesystem::canonical(device, ec);
  if (ec) {
    return;
  }
  const auto timer =
      std::filesystem::path("/sys/bus/usb-serial/devices") / real.filename() / "latency_timer";
  std::ifstream in(timer);
  int current = 0;
  if (!(in >> current) || current <= kFtdiLatencyTimerMs) {
    return;
  }
  std::ofstream out(timer);
  out << kFtdiLatencyTimerMs << '\n';
  out.flush();
  if (out) {
    spdlog::info("serial {}: FTDI latency_timer lowered from {} ms to {} ms", device, current,
                 kFtdiLatencyTimerMs);
  } else {
    spdlog::warn(
        "serial {}: FTDI latency_timer is {} ms and adds that much latency to every frame; "
        "fix: echo {} | sudo tee {} (or a udev rule, see config/README.md)",
        device, current, kFtdiLatencyTimerMs, timer.string());
  }
}

}  // namespace

SerialPortConfig parse_serial_config(ConfigReader& reader) {
  SerialPortConfig config;
  config.device = reader.string("device");
  if (config.device.empty()) {
    throw reader.error_at("device", "must name a serial device, e.g. /dev/ttyUSB0");
  }
  config.baud = static_cast<unsigned>(reader.integer_or("baud", 38400, 1200, 4000000));
  config.reopen_initial =
      std::chrono::milliseconds(reader.integer_or("reopen_initial_ms", 100, 10, 60000));
  config.reopen_max =
      std::chrono::milliseconds(reader.integer_or("reopen_max_ms", 5000, 10, 600000));
  if (config.reopen_max < config.reopen_initial) {
    throw reader.error_at("reopen_max_ms", "must be at least reopen_initial_ms");
  }
  config.low_latency = reader.boolean_or("low_latency", true);
  reader.finish();
  return config;
}

SerialPort::SerialPort(boost::asio::io_context& io, SerialPortConfig config, Handlers handlers)
    : config_(std::move(config)),
      handlers_(std::move(handlers)),
      port_(io),
      reopen_timer_(io),
      backoff_(config_.reopen_initial),
      read_buffer_(kReadBufferBytes) {}

SerialPort::~SerialPort() {
  stop();
}

void SerialPort::start() {
  stopped_ = false;
  try_open();
}

void SerialPort::stop() {
  stopped_ = true;
  reopen_timer_.cancel();
  boost::system::error_code ignored;
  port_.close(ignored);
  pending_.clear();
  writing_ = false;
}

void SerialPort::try_open() {
  if (stopped_) {
    return;
  }
  boost::system::error_code ec;
  port_.open(config_.device, ec);
  if (!ec) {
    using boost::asio::serial_port_base;
    port_.set_option(serial_port_base::baud_rate(config_.baud), ec);
    if (!ec) port_.set_option(serial_port_base::character_size(8), ec);
    if (!ec) port_.set_option(serial_port_base::parity(serial_port_base::parity::none), ec);
    if (!ec) port_.set_option(serial_port_base::stop_bits(serial_port_base::stop_bits::one), ec);
    if (!ec) {
      port_.set_option(serial_port_base::flow_control(serial_port_base::flow_control::none), ec);
    }
  }
  if (ec) {
    boost::system::error_code ignored;
    port_.close(ignored);
    ++stats_.open_failures;
    schedule_reopen("cannot open " + config_.device + ": " + ec.message());
    return;
  }
  const int fd = port_.native_handle();
  // Exclusive: a second opener (ModemManager, a forgotten terminal) would steal bytes.
  if (::ioctl(fd, TIOCEXCL) != 0) {
    spdlog::debug("serial {}: TIOCEXCL: {}", config_.device, errno_text(errno));
  }
  ::tcflush(fd, TCIOFLUSH);  // bytes from before we opened belong to nobody
  if (config_.low_latency) {
    configure_low_latency();
  }
  ++stats_.opens;
  delimiter_due_ = true;
  backoff_ = config_.reopen_initial;
  last_failure_.clear();
  reported_down_ = false;
  spdlog::info("serial {}: open at {} baud 8N1", config_.device, config_.baud);
  if (handlers_.on_state) {
    handlers_.on_state(true, "opened " + config_.device);
  }
  start_read();
}

void SerialPort::configure_low_latency() {
  const int fd = port_.native_handle();
  serial_struct serial{};
  if (::ioctl(fd, TIOCGSERIAL, &serial) == 0) {
    serial.flags |= ASYNC_LOW_LATENCY;
    if (::ioctl(fd, TIOCSSERIAL, &serial) != 0) {
      spdlog::debug("serial {}: ASYNC_LOW_LATENCY refused: {}", config_.device, errno_text(errno));
    }
  } else {
    // A pty answers ENOTTY: nothing to tune (facts/link.md).
    spdlog::debug("serial {}: no TIOCGSERIAL ({}), low-latency flag not applicable", config_.device,
                  errno_text(errno));
  }
  tune_ftdi_latency_timer(config_.device);
}

void SerialPort::schedule_reopen(const std::string& why) {
  if (stopped_) {
    return;
  }
  if (why != last_failure_) {
    spdlog::warn("serial {}: {}; retrying every {} ms at most", config_.device, why,
                 config_.reopen_max.count());
    last_failure_ = why;
  }
  // The handler hears of transitions only: one "down" per loss (or per failed first open),
  // however many attempts follow.
  if (!reported_down_) {
    reported_down_ = true;
    if (handlers_.on_state) {
      handlers_.on_state(false, why);
    }
  }
  reopen_timer_.expires_after(backoff_);
  backoff_ = std::min(backoff_ * 2, config_.reopen_max);
  reopen_timer_.async_wait([this](const boost::system::error_code& ec) {
    if (!ec) {
      try_open();
    }
  });
}

void SerialPort::start_read() {
  port_.async_read_some(
      boost::asio::buffer(read_buffer_),
      [this](const boost::system::error_code& ec, std::size_t n) {
        const auto now = Clock::now();
        if (ec) {
          if (ec != boost::asio::error::operation_aborted && !stopped_) {
            lose(ec == boost::asio::error::eof ? "end of file (peer closed or device unplugged)"
                                               : "read error: " + ec.message());
          }
          return;
        }
        stats_.bytes_in += n;
        if (handlers_.on_bytes) {
          handlers_.on_bytes(std::span<const std::uint8_t>(read_buffer_.data(), n), now);
        }
        if (port_.is_open()) {
          start_read();
        }
      });
}

void SerialPort::lose(const std::string& why) {
  ++stats_.losses;
  boost::system::error_code ignored;
  port_.close(ignored);
  pending_.clear();
  writing_ = false;
  last_failure_.clear();  // a loss is always said
  schedule_reopen("lost " + config_.device + ": " + why);
}

WriteResult SerialPort::write_frame(std::span<const std::uint8_t> frame) {
  if (!port_.is_open()) {
    ++stats_.frames_refused;
    return WriteResult::not_open;
  }
  if (delimiter_due_) {
    // Once per open, so a copy here costs nothing: the delimiter and the frame in one write(2).
    delimiter_due_ = false;
    std::vector<std::uint8_t> first;
    first.reserve(frame.size() + 1);
    first.push_back(kFrameDelimiter);
    first.insert(first.end(), frame.begin(), frame.end());
    return write_bytes(first);
  }
  return write_bytes(frame);
}

WriteResult SerialPort::write_bytes(std::span<const std::uint8_t> bytes) {
  if (!pending_.empty() || writing_) {
    if (pending_.size() + bytes.size() > kMaxPendingBytes) {
      ++stats_.frames_refused;
      return WriteResult::queue_full;
    }
    pending_.insert(pending_.end(), bytes.begin(), bytes.end());
    ++stats_.frames_out;
    return WriteResult::queued;
  }
  // One write(2) for the whole frame. The descriptor is non-blocking (Asio opens it so):
  // a full kernel buffer answers EAGAIN, and the rest goes out asynchronously.
  const ssize_t written = ::write(port_.native_handle(), bytes.data(), bytes.size());
  if (written < 0 && errno != EAGAIN && errno != EWOULDBLOCK) {
    const int error = errno;
    ++stats_.frames_refused;
    lose("write error: " + errno_text(error));
    return WriteResult::not_open;
  }
  const auto done = static_cast<std::size_t>(std::max<ssize_t>(written, 0));
  stats_.bytes_out += done;
  ++stats_.frames_out;
  if (done == bytes.size()) {
    return WriteResult::written;
  }
  ++stats_.short_writes;
  pending_.insert(pending_.end(), bytes.begin() + static_cast<std::ptrdiff_t>(done), bytes.end());
  write_pending();
  return WriteResult::queued;
}

void SerialPort::write_pending() {
  if (writing_ || pending_.empty() || !port_.is_open()) {
    return;
  }
  writing_ = true;
  auto chunk = std::make_shared<std::vector<std::uint8_t>>(pending_.begin(), pending_.end());
  pending_.clear();
  boost::asio::async_write(port_, boost::asio::buffer(*chunk),
                           [this, chunk](const boost::system::error_code& ec, std::size_t n) {
                             writing_ = false;
                             if (ec) {
                               if (ec != boost::asio::error::operation_aborted && !stopped_) {
                                 lose("write error: " + ec.message());
                               }
                               return;
                             }
                             stats_.bytes_out += n;
                             write_pending();
                           });
}

}  // namespace hoverlink::link
