#include "natnet/client.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <spdlog/spdlog.h>
#include <boost/asio/ip/multicast.hpp>

#include "natnet/encoder.hpp"

namespace hoverlink::natnet {

namespace asio = boost::asio;
using std::chrono::steady_clock;

namespace {
constexpr std::size_t kReceiveBytes = 65536;
// A frame number this far below the last one is a restarted server, not a late datagram.
constexpr std::int64_t kRestartFrames = 100;
}  // namespace

void LatencyStats::add(double s) {
  ++count;
  last = s;
  if (count == 1) {
    min = max = mean = s;
    m2 = 0;
    return;
  }
  min = std::min(min, s);
  max = std::max(max, s);
  const double d = s - mean;
  mean += d / static_cast<double>(count);
  m2 += d * (s - mean);
}

double LatencyStats::stddev() const {
  return count > 1 ? std::sqrt(m2 / static_cast<double>(count - 1)) : 0.0;
}

std::uint64_t ClientCounters::parse_errors_total() const {
  std::uint64_t n = 0;
  for (auto e : parse_errors) {
    n += e;
  }
  return n;
}

const char* to_string(Client::State s) {
  switch (s) {
    case Client::State::stopped:
      return "stopped";
    case Client::State::connecting:
      return "connecting";
    case Client::State::requesting_models:
      return "requesting_models";
    case Client::State::streaming:
      return "streaming";
  }
  return "unknown";
}

Client::Client(asio::io_context& io, ClientConfig config, SampleHandler on_sample,
               std::shared_ptr<spdlog::logger> logger)
    : config_(std::move(config)),
      on_sample_(std::move(on_sample)),
      log_(logger ? std::move(logger) : spdlog::default_logger()),
      server_address_(parse_ipv4(config_.server_address, "mocap server")),
      interface_address_(resolve_interface(config_.local_interface)),
      server_command_(server_address_, config_.command_port),
      command_socket_(io),
      data_socket_(io),
      tick_timer_(io),
      command_buffer_(kReceiveBytes),
      data_buffer_(kReceiveBytes) {
  const auto shortest =
      std::min({config_.silence_timeout, config_.handshake_timeout, config_.keepalive_interval});
  tick_period_ = std::clamp<steady_clock::duration>(shortest / 4, std::chrono::milliseconds(5),
                                                    std::chrono::milliseconds(100));
  if (config_.rigid_body_id) {
    tracked_id_ = config_.rigid_body_id;
  }
}

Client::~Client() {
  *alive_ = false;
  on_state_ = nullptr;  // handlers may refer to things already destroyed
  on_frame_ = nullptr;
  on_sample_ = nullptr;
  stop();
}

std::uint16_t Client::command_local_port() const {
  boost::system::error_code ec;
  const auto ep = command_socket_.local_endpoint(ec);
  return ec ? 0 : ep.port();
}

void Client::start() {
  if (state_ != State::stopped) {
    return;
  }
  command_socket_.open(udp::v4());
  command_socket_.set_option(udp::socket::reuse_address(true));
  // Bound to the chosen interface: CONNECT and keep-alives leave from it, and unicast frames
  // come back to it.
  boost::system::error_code ec;
  command_socket_.bind(udp::endpoint(interface_address_, 0), ec);
  if (ec) {
    command_socket_.close();
    throw std::runtime_error("natnet: cannot bind the command socket to " +
                             interface_address_.to_string() + ": " + ec.message());
  }
  command_socket_.set_option(asio::socket_base::receive_buffer_size(1 << 20), ec);
  if (config_.multicast) {
    open_data_socket(parse_ipv4(config_.multicast_group, "multicast group"), config_.data_port);
  }
  log_->info("natnet: connecting to {}:{} ({}, interface {})", config_.server_address,
             config_.command_port,
             config_.multicast ? "multicast " + config_.multicast_group : std::string("unicast"),
             config_.local_interface.empty() ? std::string("any") : config_.local_interface);
  backoff_ = config_.handshake_timeout;
  next_connect_at_ = steady_clock::now();
  set_state(State::connecting);
  receive_command();
  send_connect();
  arm_tick();
}

void Client::stop() {
  boost::system::error_code ec;
  tick_timer_.cancel();
  if (command_socket_.is_open() && state_ != State::stopped) {
    send(MessageId::disconnect);
  }
  command_socket_.close(ec);
  data_socket_.close(ec);
  data_port_open_ = 0;
  if (state_ != State::stopped) {
    set_state(State::stopped);
  }
}

void Client::set_state(State s) {
  if (s == state_) {
    return;
  }
  state_ = s;
  log_->debug("natnet: state {}", to_string(s));
  if (on_state_) {
    on_state_(s);
  }
}

void Client::open_data_socket(const asio::ip::address_v4& group, std::uint16_t port) {
  if (data_socket_.is_open() && joined_group_ == group && data_port_open_ == port) {
    return;
  }
  boost::system::error_code ec;
  data_socket_.close(ec);
  data_socket_.open(udp::v4());
  data_socket_.set_option(udp::socket::reuse_address(true));
  data_socket_.set_option(asio::socket_base::receive_buffer_size(1 << 20), ec);
  data_socket_.bind(udp::endpoint(asio::ip::address_v4::any(), port), ec);
  if (ec) {
    data_socket_.close();
    throw std::runtime_error("natnet: cannot bind the data socket to port " + std::to_string(port) +
                             ": " + ec.message());
  }
  // Join on the configured interface: joining on the wrong one of several is the commonest
  // cause of "no data".
  data_socket_.set_option(asio::ip::multicast::join_group(group, interface_address_), ec);
  if (ec) {
    data_socket_.close();
    throw std::runtime_error("natnet: cannot join " + group.to_string() + " on interface " +
                             interface_address_.to_string() + ": " + ec.message());
  }
  joined_group_ = group;
  data_port_open_ = port;
  log_->info("natnet: joined {} port {} on {}", group.to_string(), port,
             interface_address_.to_string());
  receive_data();
}

void Client::receive_command() {
  std::weak_ptr<bool> alive = alive_;
  command_socket_.async_receive_from(
      asio::buffer(command_buffer_), command_from_,
      [this, alive](const boost::system::error_code& ec, std::size_t n) {
        if (alive.expired() || ec == asio::error::operation_aborted || !command_socket_.is_open()) {
          return;
        }
        if (!ec) {
          on_datagram(std::span<const std::uint8_t>(command_buffer_.data(), n), command_from_,
                      steady_clock::now());
        }
        if (command_socket_.is_open()) {
          receive_command();
        }
      });
}

void Client::receive_data() {
  std::weak_ptr<bool> alive = alive_;
  data_socket_.async_receive_from(
      asio::buffer(data_buffer_), data_from_,
      [this, alive](const boost::system::error_code& ec, std::size_t n) {
        if (alive.expired() || ec == asio::error::operation_aborted || !data_socket_.is_open()) {
          return;
        }
        if (!ec) {
          on_datagram(std::span<const std::uint8_t>(data_buffer_.data(), n), data_from_,
                      steady_clock::now());
        }
        if (data_socket_.is_open()) {
          receive_data();
        }
      });
}

void Client::on_datagram(std::span<const std::uint8_t> d, const udp::endpoint& from,
                         steady_clock::time_point received) {
  ++counters_.datagrams;
  if (state_ == State::stopped) {
    return;
  }
  if (from.address() != asio::ip::address(server_address_)) {
    ++counters_.foreign_packets;
    std::uint64_t held = 0;
    if (foreign_log_.allow(received, held)) {
      log_->warn(
          "natnet: dropped a datagram from {}:{} (only {} is accepted; {} more dropped since the "
          "last report)",
          from.address().to_string(), from.port(), config_.server_address, held);
    }
    return;
  }
  const DecodeOptions options{config_.strict};
  auto header = decode_header(d, options);
  if (!header) {
    parse_error(header.error(), "header");
    return;
  }
  switch (header->id()) {
    case MessageId::frame_of_data:
      on_frame(d, received);
      break;
    case MessageId::server_info:
      on_server_info(d);
      break;
    case MessageId::model_def:
      on_model_def(d);
      break;
    default:
      ++counters_.unexpected_messages;
      log_->debug("natnet: ignored message {} ({}) from the server", header->message_id,
                  to_string(header->id()));
      break;
  }
}

void Client::parse_error(const ParseError& e, const char* what) {
  ++counters_.parse_errors[static_cast<std::size_t>(e.kind)];
  std::uint64_t held = 0;
  if (parse_log_.allow(steady_clock::now(), held)) {
    log_->warn("natnet: rejected {}: {} ({} more rejected since the last report)", what,
               e.message(), held);
  }
}

void Client::on_server_info(std::span<const std::uint8_t> d) {
  auto info = decode_server_info(d, DecodeOptions{config_.strict});
  if (!info) {
    parse_error(info.error(), "SERVERINFO");
    return;
  }
  ++counters_.server_infos;
  const Version v = config_.natnet_version.value_or(info->natnet_version);
  if (!v.supported()) {
    ++counters_.parse_errors[static_cast<std::size_t>(ErrorKind::unsupported_version)];
    log_->error("natnet: server {} speaks NatNet {}, which is not supported (2.5 to 4.x)",
                info->app_name, info->natnet_version.to_string());
    return;
  }
  const bool first = !server_info_.has_value();
  const bool changed = !first && (server_info_->natnet_version != info->natnet_version ||
                                  server_info_->clock_frequency_hz != info->clock_frequency_hz);
  if (first || changed) {
    log_->info("natnet: server {} {}.{}.{}.{}, NatNet {}{}", info->app_name, info->app_version[0],
               info->app_version[1], info->app_version[2], info->app_version[3],
               info->natnet_version.to_string(),
               config_.natnet_version ? " (decoding as " + v.to_string() + ")" : std::string());
  }
  version_ = v;
  clock_hz_ = info->clock_frequency_hz;
  if (info->has_connection_info && config_.multicast != info->is_multicast) {
    log_->warn("natnet: the server streams {}, the configuration says {}",
               info->is_multicast ? "multicast" : "unicast",
               config_.multicast ? "multicast" : "unicast");
  }
  if (config_.multicast && info->has_connection_info && info->is_multicast) {
    const asio::ip::address_v4 group(
        asio::ip::address_v4::bytes_type{info->multicast_group[0], info->multicast_group[1],
                                         info->multicast_group[2], info->multicast_group[3]});
    try {
      open_data_socket(group, info->data_port != 0 ? info->data_port : config_.data_port);
    } catch (const std::exception& e) {
      log_->error("{}", e.what());
    }
  }
  server_info_ = std::move(*info);
  if (state_ == State::connecting) {
    backoff_ = config_.handshake_timeout;
    last_frame_at_ = steady_clock::now();  // the silence clock starts with the handshake
    set_state(State::requesting_models);
    request_model_def();
  }
}

void Client::on_model_def(std::span<const std::uint8_t> d) {
  if (!version_) {
    ++counters_.frames_without_server_info;
    return;
  }
  auto def = decode_model_def(d, *version_, DecodeOptions{config_.strict});
  if (!def) {
    parse_error(def.error(), "MODELDEF");
    return;
  }
  ++counters_.model_defs;
  model_request_pending_ = false;
  model_def_ = std::move(*def);
  names_.clear();
  for (const auto& ds : model_def_.datasets) {
    if (const auto* rb = std::get_if<RigidBodyDescription>(&ds)) {
      names_.emplace_back(rb->id, rb->name);
    }
  }
  resolve_tracked();
  log_->info("natnet: {} rigid bodies described{}", names_.size(),
             tracked_id_ ? ", tracking id " + std::to_string(*tracked_id_) : std::string());
  have_models_ = true;
  if (state_ == State::requesting_models && frame_since_connect_) {
    set_state(State::streaming);
  }
}

void Client::resolve_tracked() {
  if (config_.rigid_body_name.empty()) {
    return;
  }
  tracked_id_.reset();
  for (const auto& [id, name] : names_) {
    if (name == config_.rigid_body_name) {
      tracked_id_ = id;
      warned_missing_body_ = false;
      return;
    }
  }
  if (!warned_missing_body_) {
    std::string have;
    for (const auto& [id, name] : names_) {
      have += (have.empty() ? "" : ", ") + ("\"" + name + "\" (" + std::to_string(id) + ")");
    }
    log_->warn("natnet: rigid body \"{}\" is not in the server's MODELDEF (it has: {})",
               config_.rigid_body_name, have.empty() ? std::string("none") : have);
    warned_missing_body_ = true;
  }
}

void Client::on_frame(std::span<const std::uint8_t> d, steady_clock::time_point received) {
  if (!version_) {
    ++counters_.frames_without_server_info;
    return;
  }
  auto info = scan_frame(d, *version_, DecodeOptions{config_.strict});
  if (!info) {
    parse_error(info.error(), "FRAMEOFDATA");
    return;
  }
  last_frame_at_ = received;
  // Frame-number sequence: gaps are counted, late or repeated frames dropped, a big step back
  // is a restarted server.
  const std::int32_t n = info->frame_number;
  if (last_frame_number_) {
    const std::int64_t step = static_cast<std::int64_t>(n) - *last_frame_number_;
    if (step <= 0 && step > -kRestartFrames) {
      ++counters_.frames_reordered;
      std::uint64_t held = 0;
      if (sequence_log_.allow(received, held)) {
        log_->warn("natnet: dropped frame {} (already had {})", n, *last_frame_number_);
      }
      return;
    }
    if (step <= -kRestartFrames) {
      ++counters_.server_restarts;
      log_->warn("natnet: frame numbers went back from {} to {}: server restarted",
                 *last_frame_number_, n);
      request_model_def();
    } else if (step > 1) {
      ++counters_.frame_gaps;
      counters_.frames_missed += static_cast<std::uint64_t>(step - 1);
    }
  }
  last_frame_number_ = n;
  ++counters_.frames;
  frame_since_connect_ = true;
  if (state_ == State::requesting_models && have_models_) {
    set_state(State::streaming);
  }
  if (info->suffix.models_changed() && !model_request_pending_) {
    request_model_def();  // once per change: the bit may stay set for several frames
  }
  const ExposureTime t = map_exposure_time(info->suffix, *version_, clock_hz_, received);
  if (t.source != LatencySource::none) {
    system_latency_.add(std::chrono::duration<double>(t.system_latency).count());
    if (t.source == LatencySource::high_res_ticks) {
      software_latency_.add(std::chrono::duration<double>(t.software_latency).count());
    }
  }
  if (on_frame_) {
    on_frame_(d, *info, received);
  }
  if (!on_sample_) {
    return;
  }
  const bool filter = tracked_id_.has_value() || !config_.rigid_body_name.empty();
  for_each_rigid_body(d, *info, [&](const RigidBodyView& rb) {
    if (filter && (!tracked_id_ || rb.id != *tracked_id_)) {
      return;
    }
    std::string_view name;
    for (const auto& [id, nm] : names_) {
      if (id == rb.id) {
        name = nm;
        break;
      }
    }
    const RigidBodySample s = make_sample(rb, *info, name, t, received);
    ++counters_.samples;
    if (!s.tracking_valid) {
      ++counters_.untracked_samples;
    }
    on_sample_(s);
  });
}

void Client::send(MessageId id, std::span<const std::uint8_t> payload) {
  encode_message(id, payload, send_buffer_);
  boost::system::error_code ec;
  command_socket_.send_to(asio::buffer(send_buffer_), server_command_, 0, ec);
  if (ec) {
    ++counters_.send_errors;
    log_->debug("natnet: send {} failed: {}", to_string(id), ec.message());
  }
}

void Client::send_connect() {
  ++counters_.connect_requests;
  encode_connect("hoverlink", Version{4, 1, 0, 0}, send_buffer_);
  boost::system::error_code ec;
  command_socket_.send_to(asio::buffer(send_buffer_), server_command_, 0, ec);
  if (ec) {
    ++counters_.send_errors;
  }
  const auto now = steady_clock::now();
  next_connect_at_ = now + backoff_;
  backoff_ = std::min<steady_clock::duration>(backoff_ * 2, config_.reconnect_backoff_max);
}

void Client::request_model_def() {
  ++counters_.model_def_requests;
  model_request_pending_ = true;
  model_request_at_ = steady_clock::now();
  send(MessageId::request_model_def);
}

void Client::arm_tick() {
  std::weak_ptr<bool> alive = alive_;
  tick_timer_.expires_after(tick_period_);
  tick_timer_.async_wait([this, alive](const boost::system::error_code& ec) {
    if (alive.expired() || ec || state_ == State::stopped) {
      return;
    }
    tick();
    arm_tick();
  });
}

void Client::tick() {
  const auto now = steady_clock::now();
  switch (state_) {
    case State::stopped:
      return;
    case State::connecting:
      if (now >= next_connect_at_) {
        log_->debug("natnet: no SERVERINFO yet, CONNECT again");
        send_connect();
      }
      break;
    case State::requesting_models:
    case State::streaming:
      if (now - last_frame_at_ > config_.silence_timeout) {
        ++counters_.silences;
        log_->warn(
            "natnet: no frame from {} for {} ms: reconnecting", config_.server_address,
            std::chrono::duration_cast<std::chrono::milliseconds>(now - last_frame_at_).count());
        last_frame_number_.reset();
        frame_since_connect_ = false;
        have_models_ = false;
        backoff_ = config_.handshake_timeout;
        set_state(State::connecting);
        send_connect();
        break;
      }
      if (model_request_pending_ && now - model_request_at_ > config_.handshake_timeout) {
        request_model_def();
      }
      break;
  }
  if (!config_.multicast && now - last_keepalive_at_ >= config_.keepalive_interval) {
    last_keepalive_at_ = now;
    ++counters_.keepalives_sent;
    send(MessageId::keep_alive);
  }
}

}  // namespace hoverlink::natnet
