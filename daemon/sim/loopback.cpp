#include "sim/loopback.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <stdexcept>

#include <boost/asio/buffer.hpp>

#include "estimation/conventions.hpp"
#include "link/ground_link.hpp"
#include "natnet/version.hpp"
#include "sim/mocap_bridge.hpp"

namespace hoverlink::sim {

namespace asio = boost::asio;

LoopbackConfig parse_loopback_config(ConfigReader& section) {
  LoopbackConfig c;
  c.pty_link = section.string_or("pty_link", c.pty_link);
  if (c.pty_link.empty()) {
    throw section.error_at("pty_link", "must not be empty");
  }
  {
    auto n = section.child_or_empty("natnet");
    auto& e = c.natnet;
    e.address = n.string_or("address", e.address);
    e.command_port =
        static_cast<std::uint16_t>(n.integer_or("command_port", e.command_port, 0, 65535));
    e.data_port = static_cast<std::uint16_t>(n.integer_or("data_port", e.data_port, 1, 65535));
    e.multicast = n.choice_or("transport", "multicast", {"multicast", "unicast"}) == "multicast";
    e.multicast_group = n.string_or("multicast_group", e.multicast_group);
    const std::string version = n.string_or("version", "4.1");
    const auto v = natnet::Version::parse(version);
    if (!v || !v->supported()) {
      throw n.error_at("version",
                       "\"" + version + "\" is not a supported NatNet version (2.5 to 4.x)");
    }
    e.version = *v;
    e.rate_hz = 0;  // paced by the simulation's camera frames
    c.up_axis = n.choice_or("up_axis", "y", {"y", "z"}) == "y" ? estimation::MotiveUpAxis::y
                                                               : estimation::MotiveUpAxis::z;
    n.finish();
  }
  {
    auto b = section.child_or_empty("rigid_body");
    c.rigid_body_id = static_cast<std::int32_t>(b.integer_or("id", c.rigid_body_id, 0, INT32_MAX));
    c.rigid_body_name = b.string_or("name", c.rigid_body_name);
    b.finish();
  }
  const std::string auth = section.choice_or("auth", "required", {"required", "insecure-no-key"});
  if (auth == "required") {
    const std::string file = section.string_or("key_file", "");
    if (file.empty()) {
      throw section.error_at("key_file",
                             "required when auth is \"required\" (the same key file as the "
                             "daemon's link.key_file), or set auth to \"insecure-no-key\"");
    }
    try {
      c.key = link::load_key_file(file);
    } catch (const std::runtime_error& e) {
      throw section.error_at("key_file", e.what());
    }
  } else {
    if (section.has("key_file")) {
      throw section.error_at("key_file", "given with auth \"insecure-no-key\": remove one of them");
    }
    c.key = protocol::insecure_key();
    c.insecure = true;
  }
  c.tick_s = section.number_or("tick_s", c.tick_s, {0.0002, 0.02, "s"});
  section.finish();
  return c;
}

LoopbackConfig load_loopback_config(const std::string& file_path) {
  const nlohmann::json doc = ConfigReader::load_file(file_path);
  ConfigReader root(doc, "");
  auto section = root.child("loopback");
  return parse_loopback_config(section);
}

LoopbackSim::LoopbackSim(asio::io_context& io, const VehicleParams& vehicle, const SimConfig& sim,
                         FaultWindows faults, LoopbackConfig config, std::uint32_t boot_id)
    : io_(io),
      config_(std::move(config)),
      vehicle_(vehicle, sim, std::move(faults), config_.key.data(), boot_id),
      timer_(io),
      read_buffer_(1024) {
  emulator_ = std::make_unique<natnet::Emulator>(io_, config_.natnet,
                                                 [this] { return to_duration(vehicle_.time()); });
  emulator_->add_rigid_body(config_.rigid_body_id, config_.rigid_body_name);
  pending_down_.reserve(4096);
  write_buffer_.reserve(4096);
}

LoopbackSim::~LoopbackSim() {
  *alive_ = false;
  stop();
}

std::uint16_t LoopbackSim::natnet_command_port() const {
  return emulator_->command_port();
}

const std::string& LoopbackSim::pty_slave_path() const {
  static const std::string kNone;
  return pty_ ? pty_->slave_path() : kNone;
}

std::string LoopbackSim::ready_line() const {
  return "ready pty=" + config_.pty_link + " natnet=" + config_.natnet.address + ":" +
         std::to_string(natnet_command_port());
}

void LoopbackSim::start() {
  if (running_) {
    return;
  }
  emulator_->start();
  pty_ = std::make_unique<PseudoTerminal>(config_.pty_link);
  master_ = std::make_unique<asio::posix::stream_descriptor>(io_, pty_->release_master());
  running_ = true;
  start_ = std::chrono::steady_clock::now();
  tick_index_ = 0;
  start_read();
  arm_timer();
}

void LoopbackSim::stop() {
  if (!running_) {
    return;
  }
  running_ = false;
  timer_.cancel();
  boost::system::error_code ec;
  if (master_) {
    master_->cancel(ec);
    master_->close(ec);
    master_.reset();
  }
  pty_.reset();  // closes the slave, removes the symlink
  emulator_->stop();
}

void LoopbackSim::arm_timer() {
  ++tick_index_;
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(config_.tick_s));
  timer_.expires_at(start_ + period * static_cast<std::int64_t>(tick_index_));
  timer_.async_wait([this, alive = alive_](const boost::system::error_code& ec) {
    if (ec || !*alive || !running_) {
      return;
    }
    on_tick();
    arm_timer();
  });
}

void LoopbackSim::on_tick() {
  ++stats_.ticks;
  const double target =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  stats_.max_lag_s = std::max(stats_.max_lag_s, target - vehicle_.time());
  const double dt = vehicle_.step_s();
  std::uint64_t steps = 0;
  while (vehicle_.time() + 0.5 * dt <= target) {
    vehicle_.advance();
    for (const auto& frame : vehicle_.mocap_delivered()) {
      publish(frame);
    }
    const auto& bytes = vehicle_.downlink_delivered();
    pending_down_.insert(pending_down_.end(), bytes.begin(), bytes.end());
    vehicle_.run_vehicle();
    ++steps;
  }
  if (steps > 1) {
    ++stats_.late_ticks;
  }
  stats_.max_catch_up_steps = std::max(stats_.max_catch_up_steps, steps);
  flush_downlink();
}

void LoopbackSim::publish(const MocapSample& frame) {
  const MotivePose m = to_motive(config_.up_axis, frame.position_m, frame.attitude);
  auto& scene = emulator_->scene();
  emulator_->set_rigid_body(config_.rigid_body_id, m.position, m.orientation, frame.tracking_valid);
  scene.set_next_frame_number(static_cast<std::int32_t>(frame.frame + 1));
  // Transmitted now (the emulator's clock is the virtual time): exposure-to-transmit is the
  // model's latency plus the time since delivery.
  set_frame_latencies(scene, frame.exposure_s, vehicle_.time());
  emulator_->publish_frame();
  ++stats_.mocap_frames_published;
}

void LoopbackSim::flush_downlink() {
  if (!master_) {
    return;
  }
  const double now = vehicle_.time();
  write_buffer_.clear();
  std::size_t i = pending_head_;
  while (i < pending_down_.size() && pending_down_[i].t_s <= now) {
    write_buffer_.push_back(pending_down_[i].byte);
    ++i;
  }
  if (!write_buffer_.empty()) {
    const ssize_t n = ::write(master_->native_handle(), write_buffer_.data(), write_buffer_.size());
    std::size_t written = n > 0 ? static_cast<std::size_t>(n) : 0;
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) {
      ++stats_.pty_errors;
    }
    stats_.downlink_bytes += written;
    pending_head_ += written;
  }
  // The daemon is not reading (not started, or stalled): keep a bounded backlog, like the
  // serial driver's buffer, and drop the oldest.
  const std::size_t backlog = pending_down_.size() - pending_head_;
  if (backlog > config_.max_downlink_backlog_bytes) {
    const std::size_t drop = backlog - config_.max_downlink_backlog_bytes;
    pending_head_ += drop;
    stats_.downlink_bytes_dropped += drop;
  }
  if (pending_head_ > 0 && pending_head_ * 2 >= pending_down_.size()) {
    pending_down_.erase(pending_down_.begin(),
                        pending_down_.begin() + static_cast<std::ptrdiff_t>(pending_head_));
    pending_head_ = 0;
  }
}

void LoopbackSim::start_read() {
  if (!master_) {
    return;
  }
  master_->async_read_some(
      asio::buffer(read_buffer_),
      [this, alive = alive_](const boost::system::error_code& ec, std::size_t n) {
        if (!*alive || !running_) {
          return;
        }
        if (ec == asio::error::operation_aborted) {
          return;
        }
        if (ec) {
          // EIO while no slave is open cannot happen (we hold one); anything else: retry soon.
          ++stats_.pty_errors;
          auto retry = std::make_shared<asio::steady_timer>(io_, std::chrono::milliseconds(10));
          retry->async_wait([this, retry, alive](const boost::system::error_code& e) {
            if (!e && *alive && running_) {
              start_read();
            }
          });
          return;
        }
        stats_.uplink_bytes += n;
        vehicle_.uplink_write(vehicle_.time(), {read_buffer_.data(), n});
        start_read();
      });
}

}  // namespace hoverlink::sim
