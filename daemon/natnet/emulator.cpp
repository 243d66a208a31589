#include "natnet/emulator.hpp"

#include <algorithm>
#include <stdexcept>

#include <spdlog/spdlog.h>
#include <boost/asio/ip/multicast.hpp>

#include "natnet/net.hpp"
#include "natnet/parser.hpp"

namespace hoverlink::natnet {

namespace asio = boost::asio;
using std::chrono::steady_clock;

Emulator::Emulator(asio::io_context& io, EmulatorConfig config, TimeSource time,
                   std::shared_ptr<spdlog::logger> logger)
    : config_(std::move(config)),
      time_(std::move(time)),
      log_(logger ? std::move(logger) : spdlog::default_logger()),
      builder_(config_.version, config_.clock_frequency_hz),
      command_socket_(io),
      data_socket_(io),
      stream_timer_(io),
      receive_buffer_(65536) {}

Emulator::~Emulator() {
  *alive_ = false;
  stop();
}

std::chrono::nanoseconds Emulator::now() const {
  if (time_) {
    return time_();
  }
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
      steady_clock::now().time_since_epoch());
}

void Emulator::set_time_source(TimeSource time) {
  time_ = std::move(time);
}

std::uint16_t Emulator::command_port() const {
  boost::system::error_code ec;
  const auto ep = command_socket_.local_endpoint(ec);
  return ec ? 0 : ep.port();
}

void Emulator::start() {
  if (running_) {
    return;
  }
  const auto address = parse_ipv4(config_.address, "emulator address");
  boost::system::error_code ec;
  command_socket_.open(udp::v4());
  command_socket_.set_option(udp::socket::reuse_address(true));
  command_socket_.bind(udp::endpoint(address, config_.command_port), ec);
  if (ec) {
    command_socket_.close();
    throw std::runtime_error("emulator: cannot bind " + config_.address + ":" +
                             std::to_string(config_.command_port) + ": " + ec.message());
  }
  if (config_.multicast) {
    const auto iface = resolve_interface(
        config_.multicast_interface.empty() ? config_.address : config_.multicast_interface);
    group_endpoint_ =
        udp::endpoint(parse_ipv4(config_.multicast_group, "multicast group"), config_.data_port);
    data_socket_.open(udp::v4());
    data_socket_.bind(udp::endpoint(address, 0), ec);
    if (!ec) {
      data_socket_.set_option(asio::ip::multicast::outbound_interface(iface), ec);
    }
    if (!ec) {
      data_socket_.set_option(asio::ip::multicast::enable_loopback(true), ec);
    }
    if (!ec) {
      data_socket_.set_option(asio::ip::multicast::hops(1), ec);
    }
    if (ec) {
      command_socket_.close();
      data_socket_.close();
      throw std::runtime_error("emulator: cannot set up multicast on " + iface.to_string() + ": " +
                               ec.message());
    }
  }
  running_ = true;
  log_->info("emulator: NatNet {} on {}:{}, {} at {} Hz", config_.version.to_string(),
             config_.address, command_port(),
             config_.multicast
                 ? "multicast " + config_.multicast_group + ":" + std::to_string(config_.data_port)
                 : std::string("unicast"),
             config_.rate_hz);
  receive();
  next_frame_at_ = steady_clock::now();
  arm_stream();
}

void Emulator::stop() {
  running_ = false;
  boost::system::error_code ec;
  stream_timer_.cancel();
  command_socket_.close(ec);
  data_socket_.close(ec);
}

void Emulator::set_streaming(bool on) {
  streaming_ = on;
  if (on && running_) {
    next_frame_at_ = steady_clock::now();
    arm_stream();
  }
}

void Emulator::restart(std::int32_t first_frame) {
  builder_.set_next_frame_number(first_frame);
  builder_.mark_models_changed();
  clients_.clear();
}

void Emulator::arm_stream() {
  if (config_.rate_hz <= 0 || !streaming_ || !running_) {
    return;
  }
  std::weak_ptr<bool> alive = alive_;
  stream_timer_.expires_at(next_frame_at_);
  stream_timer_.async_wait([this, alive](const boost::system::error_code& ec) {
    if (alive.expired() || ec || !running_ || !streaming_) {
      return;
    }
    publish_frame();
    const auto period = std::chrono::duration_cast<steady_clock::duration>(
        std::chrono::duration<double>(1.0 / config_.rate_hz));
    next_frame_at_ += period;
    const auto now = steady_clock::now();
    if (next_frame_at_ < now) {
      next_frame_at_ = now;  // fell behind (a loaded machine): skip, do not burst
    }
    arm_stream();
  });
}

void Emulator::publish_frame() {
  if (!running_) {
    return;
  }
  builder_.set_version(config_.version);
  if (builder_.encode_next_frame(now(), frame_buffer_) != EncodeStatus::ok) {
    ++counters_.send_errors;
    return;
  }
  if (config_.multicast) {
    boost::system::error_code ec;
    data_socket_.send_to(asio::buffer(frame_buffer_), group_endpoint_, 0, ec);
    if (ec) {
      ++counters_.send_errors;
    } else {
      ++counters_.frames_sent;
    }
    return;
  }
  const auto t = steady_clock::now();
  std::erase_if(clients_, [&](const UnicastClient& c) {
    return t - c.last_seen > config_.unicast_client_timeout;
  });
  for (const auto& c : clients_) {
    send_to(frame_buffer_, c.endpoint);
  }
}

void Emulator::send_to(const std::vector<std::uint8_t>& d, const udp::endpoint& to) {
  boost::system::error_code ec;
  command_socket_.send_to(asio::buffer(d), to, 0, ec);
  if (ec) {
    ++counters_.send_errors;
  } else if (d.size() >= 2 && d[0] == static_cast<std::uint8_t>(MessageId::frame_of_data) &&
             d[1] == 0) {
    ++counters_.frames_sent;
  }
}

void Emulator::reply(MessageId id, std::span<const std::uint8_t> payload) {
  encode_message(id, payload, send_buffer_);
  send_to(send_buffer_, from_);
}

void Emulator::touch_client(const udp::endpoint& ep) {
  const auto t = steady_clock::now();
  for (auto& c : clients_) {
    if (c.endpoint == ep) {
      c.last_seen = t;
      return;
    }
  }
  if (clients_.size() < 64) {
    clients_.push_back(UnicastClient{ep, t});
  }
}

void Emulator::receive() {
  std::weak_ptr<bool> alive = alive_;
  command_socket_.async_receive_from(
      asio::buffer(receive_buffer_), from_,
      [this, alive](const boost::system::error_code& ec, std::size_t n) {
        if (alive.expired() || !running_ || ec == asio::error::operation_aborted) {
          return;
        }
        if (!ec) {
          on_request(n);
        }
        if (running_) {
          receive();
        }
      });
}

void Emulator::on_request(std::size_t n) {
  const std::span<const std::uint8_t> d(receive_buffer_.data(), n);
  // Requests are read leniently (the SDK's CONNECT carries a payload of varying length).
  auto h = decode_header(d, DecodeOptions{.strict = false});
  if (!h) {
    ++counters_.bad_requests;
    return;
  }
  switch (h->id()) {
    case MessageId::connect: {
      ++counters_.connects;
      touch_client(from_);
      const auto g = asio::ip::make_address_v4(config_.multicast_group).to_bytes();
      const ServerInfo info =
          builder_.server_info(config_.data_port, config_.multicast, {g[0], g[1], g[2], g[3]},
                               config_.app_name, config_.app_version);
      builder_.set_version(config_.version);
      encode_server_info(info, send_buffer_);
      send_to(send_buffer_, from_);
      break;
    }
    case MessageId::request_model_def: {
      ++counters_.model_def_requests;
      builder_.set_version(config_.version);
      if (encode_model_def(builder_.model_def(), config_.version, send_buffer_) ==
          EncodeStatus::ok) {
        send_to(send_buffer_, from_);
      }
      break;
    }
    case MessageId::request_frame_of_data: {
      ++counters_.frame_requests;
      builder_.set_version(config_.version);
      if (builder_.encode_next_frame(now(), frame_buffer_) == EncodeStatus::ok) {
        send_to(frame_buffer_, from_);
      }
      break;
    }
    case MessageId::keep_alive:
      ++counters_.keepalives;
      touch_client(from_);
      break;
    case MessageId::echo_request: {
      // ECHORESPONSE: the request's payload (the client's timestamp) and the server's tick count.
      ++counters_.echoes;
      std::vector<std::uint8_t> payload(d.begin() + 4, d.begin() + 4 + h->payload_bytes);
      const std::uint64_t ticks = builder_.ticks(now());
      const auto* p = reinterpret_cast<const std::uint8_t*>(&ticks);
      payload.insert(payload.end(), p, p + sizeof ticks);
      reply(MessageId::echo_response, payload);
      break;
    }
    case MessageId::disconnect:
      ++counters_.disconnects;
      std::erase_if(clients_, [&](const UnicastClient& c) { return c.endpoint == from_; });
      break;
    default:
      ++counters_.unrecognized;
      reply(MessageId::unrecognized_request, {});
      break;
  }
}

}  // namespace hoverlink::natnet
