#include "pty_far_end.hpp"

#include <fcntl.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "common/system.hpp"

namespace hoverlink::bench {
namespace {

// Room for every frame of a long phase without a reallocation on the reader thread.
constexpr std::size_t kReservedFrames = 1 << 16;
constexpr std::size_t kReadBytes = 4096;

std::runtime_error failure(const std::string& what) {
  return std::runtime_error(what + ": " + errno_text(errno));
}

}  // namespace

PtyFarEnd::PtyFarEnd(std::string link) : link_(std::move(link)) {
  // Blocking master: the reader sleeps in read(2). Close-on-exec: no child may keep it.
  auto pty = open_pty_master(O_RDWR | O_NOCTTY | O_CLOEXEC);
  master_ = pty.fd;
  slave_path_ = std::move(pty.slave_path);
  held_slave_ = ::open(slave_path_.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (held_slave_ < 0) {
    throw failure("cannot open " + slave_path_);
  }
  termios t{};
  ::tcgetattr(held_slave_, &t);
  ::cfmakeraw(&t);
  ::tcsetattr(held_slave_, TCSANOW, &t);
  std::error_code ec;
  std::filesystem::remove(link_, ec);
  std::filesystem::create_symlink(slave_path_, link_);
  frames_.reserve(kReservedFrames);
}

PtyFarEnd::~PtyFarEnd() {
  stop();
  std::error_code ec;
  if (std::filesystem::read_symlink(link_, ec) == slave_path_) {
    std::filesystem::remove(link_, ec);
  }
  ::close(held_slave_);
  ::close(master_);
}

void PtyFarEnd::start(Consumer consumer) {
  consumer_ = std::move(consumer);
  reader_ = std::thread([this] { read_loop(); });
}

void PtyFarEnd::stop() {
  if (!reader_.joinable()) {
    return;
  }
  stopping_ = true;
  // What is written to the slave comes out of the master: the blocked read returns.
  const std::uint8_t wake = 0;
  [[maybe_unused]] const ssize_t n = ::write(held_slave_, &wake, 1);
  reader_.join();
}

void PtyFarEnd::write(std::span<const std::uint8_t> bytes) const {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(master_, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return;  // the slave side is gone: the code under test sees a lost port
    }
    done += static_cast<std::size_t>(n);
  }
}

std::vector<PtyFarEnd::Frame> PtyFarEnd::take_frames() {
  std::lock_guard lock(mutex_);
  std::vector<Frame> out;
  out.reserve(kReservedFrames);
  out.swap(frames_);
  return out;
}

void PtyFarEnd::read_loop() {
  std::uint8_t buffer[kReadBytes];
  for (;;) {
    const ssize_t n = ::read(master_, buffer, sizeof buffer);
    const auto now = Clock::now();  // first thing after read(2) returns
    if (stopping_) {
      return;
    }
    if (n < 0) {
      if (errno == EINTR || errno == EAGAIN) continue;
      // EIO: no slave open at the moment (the daemon reopening its port); wait for it.
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      continue;
    }
    const std::span<const std::uint8_t> chunk(buffer, static_cast<std::size_t>(n));
    {
      std::lock_guard lock(mutex_);
      for (const std::uint8_t b : chunk) {
        if (b == 0) {
          if (!current_.bytes.empty()) {  // empty blocks are idle fill (SPEC §2)
            frames_.push_back(std::move(current_));
          }
          current_ = Frame{};
          continue;
        }
        if (current_.bytes.empty()) {
          current_.first_byte = now;
        }
        current_.bytes.push_back(static_cast<char>(b));
      }
    }
    if (consumer_) {
      consumer_(chunk);
    }
  }
}

}  // namespace hoverlink::bench
