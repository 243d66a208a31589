#include "mocap_sender.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "common/system.hpp"

namespace hoverlink::bench {
namespace {

constexpr const char* kLoopback = "127.0.0.1";  // the emulated Motive's address

sockaddr_in loopback(std::uint16_t port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  ::inet_pton(AF_INET, kLoopback, &a.sin_addr);
  return a;
}

}  // namespace

MocapSender::MocapSender(MocapStreams streams, std::int32_t body_id, const std::string& body_name,
                         natnet::Vec3f position_motive)
    : streams_(streams), daemon_frames_(streams.version), floor_frames_(streams.version) {
  for (auto* builder : {&daemon_frames_, &floor_frames_}) {
    builder->add_rigid_body(body_id, body_name);
    builder->set_rigid_body(body_id, position_motive, natnet::Quatf{0, 0, 0, 1}, true);
  }
  socket_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  const sockaddr_in local = loopback(0);
  if (socket_ < 0 ||
      ::bind(socket_, reinterpret_cast<const sockaddr*>(&local), sizeof local) != 0) {
    throw std::runtime_error(std::string("mocap sender: cannot bind a UDP socket to 127.0.0.1: ") +
                             errno_text(errno));
  }
  daemon_sent_.reserve(streams_.max_frames);
  floor_sent_.reserve(streams_.max_frames);
}

MocapSender::~MocapSender() {
  stop();
  ::close(socket_);
}

void MocapSender::start() {
  running_ = true;
  thread_ = std::thread([this] { run(); });
}

void MocapSender::stop() {
  running_ = false;
  if (thread_.joinable()) {
    thread_.join();
  }
}

std::optional<Clock::time_point> MocapSender::daemon_sent(std::int32_t frame) const {
  const auto i = static_cast<std::size_t>(frame - 1);
  if (frame < 1 || i >= daemon_sent_.size()) return std::nullopt;
  return daemon_sent_[i];
}

std::optional<Clock::time_point> MocapSender::floor_sent(std::int32_t frame) const {
  const auto i = static_cast<std::size_t>(frame - 1);
  if (frame < 1 || i >= floor_sent_.size()) return std::nullopt;
  return floor_sent_[i];
}

bool MocapSender::send(std::uint16_t port, const std::vector<std::uint8_t>& datagram,
                       std::vector<Clock::time_point>& sent) {
  const sockaddr_in to = loopback(port);
  const auto at = Clock::now();  // the last thing before the datagram leaves
  const ssize_t n = ::sendto(socket_, datagram.data(), datagram.size(), 0,
                             reinterpret_cast<const sockaddr*>(&to), sizeof to);
  sent.push_back(at);  // one entry per frame number, sent or not
  if (n != static_cast<ssize_t>(datagram.size())) {
    ++send_errors_;
    return false;
  }
  return true;
}

void MocapSender::run() {
  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(streams_.period_s));
  // The first whole period boundary from now on.
  const auto now = Clock::now();
  auto k = (now - streams_.epoch) / period + 1;
  std::vector<std::uint8_t> datagram;
  while (running_ && daemon_sent_.size() < streams_.max_frames) {
    const auto boundary = streams_.epoch + k * period;
    const auto server_time = [&](Clock::time_point t) {
      return std::chrono::duration_cast<std::chrono::nanoseconds>(t - streams_.epoch);
    };
    // Encoded before the wait: only the send is inside the measurement.
    const auto daemon_at = boundary + period / 2;
    daemon_frames_.encode_next_frame(server_time(daemon_at), datagram);
    sleep_until(daemon_at);
    send(streams_.daemon_port, datagram, daemon_sent_);
    if (streams_.floor_port) {
      const auto floor_at = boundary + period;
      floor_frames_.encode_next_frame(server_time(floor_at), datagram);
      sleep_until(floor_at);
      send(*streams_.floor_port, datagram, floor_sent_);
    }
    ++k;
    // Late by more than a period (a stalled machine): skip ahead rather than burst.
    const auto late = Clock::now() - (streams_.epoch + k * period);
    if (late > period) {
      k += late / period;
    }
  }
}

}  // namespace hoverlink::bench
