#include "floor_forwarder.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "common/system.hpp"
#include "hoverlink/protocol.hpp"

namespace hoverlink::bench {
namespace {

// The daemon's frame of every control step: the floor writes the same number of bytes.
constexpr std::size_t kFrameBytes = protocol::wire_size(protocol::MessageType::command);
// FRAMEOFDATA: message id (u16), byte count (u16), then the frame number (i32, little-endian).
constexpr std::size_t kFrameNumberOffset = 4;
constexpr std::size_t kReceiveBytes = 65536;  // any UDP datagram
constexpr std::size_t kReservedTraces = 1 << 16;

std::runtime_error failure(const std::string& what) {
  return std::runtime_error("floor forwarder: " + what + ": " + errno_text(errno));
}

// 'F', the frame number in 8 hex digits, filler 'x', the 0x00 delimiter: no 0x00 inside,
// like a COBS frame. Written into `out` without allocating (it is on the measured path).
void format_frame(std::int32_t frame, char (&out)[kFrameBytes]) {
  static constexpr char kHex[] = "0123456789abcdef";
  const auto value = static_cast<std::uint32_t>(frame);
  out[0] = 'F';
  for (std::size_t i = 0; i < 8; ++i) {
    out[1 + i] = kHex[(value >> (28 - 4 * i)) & 0xFU];
  }
  for (std::size_t i = 9; i + 1 < kFrameBytes; ++i) {
    out[i] = 'x';
  }
  out[kFrameBytes - 1] = '\0';
}

}  // namespace

std::string FloorForwarder::frame_for(std::int32_t frame) {
  char wire[kFrameBytes];
  format_frame(frame, wire);
  return std::string(wire, kFrameBytes - 1);
}

FloorForwarder::FloorForwarder(const std::string& device) {
  tty_ = ::open(device.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (tty_ < 0) {
    throw failure("cannot open " + device);
  }
  termios t{};
  ::tcgetattr(tty_, &t);
  ::cfmakeraw(&t);
  ::tcsetattr(tty_, TCSANOW, &t);

  socket_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  sockaddr_in local{};
  local.sin_family = AF_INET;
  ::inet_pton(AF_INET, "127.0.0.1", &local.sin_addr);
  if (socket_ < 0 ||
      ::bind(socket_, reinterpret_cast<const sockaddr*>(&local), sizeof local) != 0) {
    throw failure("cannot bind a UDP socket to 127.0.0.1");
  }
  const int on = 1;
  if (::setsockopt(socket_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) != 0) {
    throw failure("SO_TIMESTAMPNS");
  }
  socklen_t len = sizeof local;
  ::getsockname(socket_, reinterpret_cast<sockaddr*>(&local), &len);
  port_ = ntohs(local.sin_port);
  traces_.reserve(kReservedTraces);
}

FloorForwarder::~FloorForwarder() {
  stop();
  ::close(socket_);
  ::close(tty_);
}

void FloorForwarder::start() {
  running_ = true;
  thread_ = std::thread([this] { run(); });
}

void FloorForwarder::stop() {
  if (!thread_.joinable()) {
    return;
  }
  running_ = false;
  // An empty datagram to itself: the blocked recvmsg returns.
  sockaddr_in self{};
  self.sin_family = AF_INET;
  self.sin_port = htons(port_);
  ::inet_pton(AF_INET, "127.0.0.1", &self.sin_addr);
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  ::sendto(fd, "", 0, 0, reinterpret_cast<const sockaddr*>(&self), sizeof self);
  ::close(fd);
  thread_.join();
}

void FloorForwarder::run() {
  std::vector<std::uint8_t> buffer(kReceiveBytes);
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec))];
  while (running_) {
    iovec iov{buffer.data(), buffer.size()};
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    const ssize_t n = ::recvmsg(socket_, &msg, 0);
    const auto received = Clock::now();
    if (n < 0) {
      if (errno == EINTR) continue;
      return;
    }
    if (!running_) {
      return;
    }
    if (static_cast<std::size_t>(n) < kFrameNumberOffset + 4) {
      continue;  // not a FRAMEOFDATA
    }
    std::int32_t number = 0;
    std::memcpy(&number, buffer.data() + kFrameNumberOffset, sizeof number);  // LE host
    char wire[kFrameBytes];
    format_frame(number, wire);
    const ssize_t written = ::write(tty_, wire, sizeof wire);
    const auto written_at = Clock::now();
    if (written != static_cast<ssize_t>(sizeof wire)) {
      continue;
    }
    // Off the measured path from here.
    Trace trace;
    trace.frame = number;
    trace.received = received;
    trace.written = written_at;
    trace.bytes.assign(wire, kFrameBytes - 1);
    // Kernel receive time: realtime stamp mapped with the realtime - monotonic offset now.
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
        timespec stamp{};
        std::memcpy(&stamp, CMSG_DATA(c), sizeof stamp);
        timespec real_now{};
        ::clock_gettime(CLOCK_REALTIME, &real_now);
        const auto age = std::chrono::seconds(real_now.tv_sec - stamp.tv_sec) +
                         std::chrono::nanoseconds(real_now.tv_nsec - stamp.tv_nsec);
        trace.kernel_rx = Clock::now() - std::chrono::duration_cast<Clock::duration>(age);
      }
    }
    traces_.push_back(std::move(trace));
  }
}

}  // namespace hoverlink::bench
