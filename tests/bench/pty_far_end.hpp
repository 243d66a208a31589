// The far end of a pseudo-terminal, as a radio modem would see the daemon's serial port: the
// code under test opens the slave through a symlink (the daemon's serial.device); this side
// holds the master, with a thread blocked in read(2) on it that stamps every chunk the moment
// read returns (std::chrono::steady_clock, i.e. CLOCK_MONOTONIC) and cuts the byte stream into
// frames at the 0x00 delimiter (SPEC §2), each with the time its first byte arrived.
//
// The pty is raw and not paced (facts/link.md: a pty accepts a baud setting but does not pace
// bytes), so a first-byte time is the kernel's pty transfer plus the reader's wake-up, without
// the 260 us per byte of a real 38,400 baud line.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <mutex>
#include <span>
#include <string>
#include <thread>
#include <vector>

namespace hoverlink::bench {

class PtyFarEnd {
 public:
  using Clock = std::chrono::steady_clock;
  struct Frame {
    Clock::time_point first_byte;  // read(2) returned with the frame's first byte
    std::string bytes;             // the frame without its delimiter
  };
  // Bytes as they arrive, on the reader thread, after they were stamped.
  using Consumer = std::function<void(std::span<const std::uint8_t>)>;

  // Creates the pty, sets the slave raw (no echo before the daemon opens it) and publishes the
  // slave under `link` (a symlink, replaced if present). Throws std::runtime_error.
  explicit PtyFarEnd(std::string link);
  ~PtyFarEnd();
  PtyFarEnd(const PtyFarEnd&) = delete;
  PtyFarEnd& operator=(const PtyFarEnd&) = delete;

  // Starts the reader thread; `consumer` (may be empty) gets every chunk after it was stamped.
  void start(Consumer consumer = {});
  // Stops the reader (wakes it with a byte written to the slave side) and joins it.
  void stop();

  // Writes to the master: what the code under test reads from its serial port.
  void write(std::span<const std::uint8_t> bytes) const;

  // The frames completed so far (moved out).
  std::vector<Frame> take_frames();

  [[nodiscard]] const std::string& device() const { return link_; }

 private:
  void read_loop();

  std::string link_;
  std::string slave_path_;
  int master_ = -1;
  int held_slave_ = -1;  // keeps the pty up while the code under test reopens its side
  Consumer consumer_;
  std::thread reader_;
  std::atomic<bool> stopping_{false};

  std::mutex mutex_;
  std::vector<Frame> frames_;
  Frame current_;
};

}  // namespace hoverlink::bench
