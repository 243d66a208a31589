#include "sim/link_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hoverlink::sim {
namespace {
// "No such event". clang-tidy 14 reads `has ? t : kInf` in an initialiser as a narrowing
// conversion (infinity "out of range" of double); the two uses below say NOLINT for that.
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

LinkDirection::LinkDirection(const LinkConfig& config, const LinkFaults& faults, std::uint64_t seed)
    : config_(config),
      faults_(faults),
      rng_(seed),
      char_s_(config.char_time_s()),
      ro_gap_s_(config.xbee.ro_chars * config.char_time_s()),
      byte_faults_(faults.delete_probability > 0.0 || faults.bit_flip_probability > 0.0 ||
                   faults.insert_probability > 0.0) {}

void LinkDirection::write(double t, std::span<const std::uint8_t> bytes) {
  run_until(t);  // every earlier event first: random draws stay in time order
  ++stats_.writes;
  stats_.bytes_written += bytes.size();
  if (bytes.empty()) {
    return;
  }
  if (rng_.bernoulli(faults_.write_loss_probability)) {
    ++stats_.writes_lost;
    return;
  }
  // The sending UART clocks the bytes out back to back; each reaches the module when its stop
  // bit has been sent.
  double t_byte = std::max(t, uart_free_s_);
  for (const std::uint8_t b : bytes) {
    t_byte += char_s_;
    din_.push_back({t_byte, b});
  }
  uart_free_s_ = t_byte;
  next_event_s_ = std::min(next_event_s_, din_.front().t_s);
}

double LinkDirection::flush_time() const {
  return pending_.empty() ? kInf : last_din_s_ + ro_gap_s_;
}

double LinkDirection::rf_start_time() const {
  if (in_flight_ || packets_.empty()) {
    return kInf;
  }
  return std::max(packets_.front().ready_s, radio_free_s_);
}

void LinkDirection::run_until(double t) {
  if (t < now_s_) {
    t = now_s_;  // time never runs backwards
  }
  if (t < next_event_s_) {  // nothing happens before the next event (a function of the state)
    now_s_ = t;
    return;
  }
  for (;;) {
    const bool to_deliver = in_flight_ && !in_flight_->lost && !in_flight_->delivered;
    // NOLINTBEGIN(bugprone-narrowing-conversions,cppcoreguidelines-narrowing-conversions)
    const double t_deliver = to_deliver ? in_flight_->deliver_s : kInf;
    const double t_done = in_flight_ ? in_flight_->done_s : kInf;
    const double t_start = rf_start_time();
    const double t_flush = flush_time();
    const double t_din = din_.empty() ? kInf : din_.front().t_s;
    // NOLINTEND(bugprone-narrowing-conversions,cppcoreguidelines-narrowing-conversions)
    const double t_next = std::min({t_deliver, t_done, t_start, t_flush, t_din});
    if (t_next > t) {
      next_event_s_ = t_next;
      break;
    }
    // Ties: the radio delivers, then finishes (freeing buffer space) before it starts the next
    // packet; a silence timeout closes a packet before a new byte is taken in.
    if (t_deliver == t_next) {
      in_flight_->delivered = true;
      deliver(in_flight_->packet, in_flight_->deliver_s);
    } else if (t_done == t_next) {
      buffer_used_ -= static_cast<int>(in_flight_->packet.bytes.size());
      radio_free_s_ = in_flight_->done_s;
      in_flight_.reset();
    } else if (t_start == t_next) {
      start_rf(t_start);
    } else if (t_flush == t_next) {
      close_packet(t_flush, false);
    } else {
      const TimedByte b = din_.front();
      din_.pop_front();
      if (buffer_used_ >= config_.xbee.input_buffer_bytes) {
        ++stats_.input_overflow_bytes;
        continue;
      }
      pending_.push_back(b.byte);
      ++buffer_used_;
      last_din_s_ = b.t_s;
      if (static_cast<int>(pending_.size()) >= config_.xbee.max_packet_bytes) {
        close_packet(b.t_s, true);
      } else if (config_.xbee.ro_chars == 0) {
        close_packet(b.t_s, false);
      }
    }
  }
  now_s_ = t;
}

void LinkDirection::close_packet(double t, bool full) {
  ++stats_.packets;
  ++(full ? stats_.packets_full : stats_.packets_timeout);
  packets_.push_back({std::move(pending_), t});
  pending_.clear();
}

void LinkDirection::start_rf(double t) {
  const auto& x = config_.xbee;
  InFlight f;
  f.packet = std::move(packets_.front());
  packets_.pop_front();
  const double frame_s =
      static_cast<double>(f.packet.bytes.size() + static_cast<std::size_t>(x.rf_overhead_bytes)) *
      8.0 / x.rf_bit_rate;
  double duration = x.processing_latency_s;
  f.lost = true;
  for (int attempt = 0; attempt <= x.mac_retries; ++attempt) {
    ++stats_.rf_attempts;
    // CSMA-CA: no random backoff on the first attempt (XBee RN = 0), then binary exponential
    // backoff with BE = min(2 + attempt, 5).
    std::uint64_t slots = 0;
    if (attempt > 0) {
      slots = rng_.below(std::uint64_t{1} << std::min(2 + attempt, 5));
    }
    duration += static_cast<double>(slots) * x.backoff_slot_s + x.cca_s + frame_s;
    const bool ok = !rng_.bernoulli(x.attempt_loss_probability);
    if (ok) {
      f.deliver_s = t + duration;
      duration += x.ack_s;
      f.lost = false;
      break;
    }
    duration += x.ack_wait_s;
  }
  if (f.lost) {
    ++stats_.packets_lost;
  }
  f.done_s = t + duration;
  in_flight_ = std::move(f);
}

void LinkDirection::deliver(const Packet& packet, double t) {
  // Bytes still waiting in the receiving module's output buffer.
  const double backlog = std::max(0.0, dout_free_s_ - t) / char_s_;
  int room = config_.xbee.output_buffer_bytes - static_cast<int>(std::ceil(backlog - 1e-9));
  double t_byte = std::max(t, dout_free_s_);
  for (const std::uint8_t raw : packet.bytes) {
    if (room <= 0) {
      ++stats_.output_overflow_bytes;
      continue;
    }
    --room;
    if (!byte_faults_) {  // no byte fault configured: nothing to draw, the byte goes through
      t_byte += char_s_;
      dout_.push_back({t_byte, raw});
      continue;
    }
    // Five draws per byte whatever happens, so the fault streams do not shift each other.
    const double u_delete = rng_.uniform();
    const double u_flip = rng_.uniform();
    const auto bit = static_cast<int>(rng_.below(8));
    const double u_insert = rng_.uniform();
    const auto extra = static_cast<std::uint8_t>(rng_.below(256));
    if (u_delete < faults_.delete_probability) {
      ++stats_.bytes_deleted;
      continue;
    }
    std::uint8_t b = raw;
    if (u_flip < faults_.bit_flip_probability) {
      b = static_cast<std::uint8_t>(b ^ (1u << bit));
      ++stats_.bits_flipped;
    }
    t_byte += char_s_;
    dout_.push_back({t_byte, b});
    if (u_insert < faults_.insert_probability) {
      t_byte += char_s_;
      dout_.push_back({t_byte, extra});
      ++stats_.bytes_inserted;
    }
  }
  dout_free_s_ = std::max(dout_free_s_, t_byte);
}

void LinkDirection::advance_to(double t, std::vector<TimedByte>& out) {
  run_until(t);
  while (!dout_.empty() && dout_.front().t_s <= t) {
    out.push_back(dout_.front());
    dout_.pop_front();
    ++stats_.bytes_delivered;
  }
}

double LinkDirection::next_event_time() const {
  const bool to_deliver = in_flight_ && !in_flight_->lost && !in_flight_->delivered;
  // NOLINTBEGIN(bugprone-narrowing-conversions,cppcoreguidelines-narrowing-conversions)
  return std::min({dout_.empty() ? kInf : dout_.front().t_s,
                   to_deliver ? in_flight_->deliver_s : kInf,
                   in_flight_ ? in_flight_->done_s : kInf, rf_start_time(), flush_time(),
                   din_.empty() ? kInf : din_.front().t_s});
  // NOLINTEND(bugprone-narrowing-conversions,cppcoreguidelines-narrowing-conversions)
}

std::size_t LinkDirection::sending_backlog_bytes(double t) const {
  std::size_t n = 0;
  for (auto it = din_.rbegin(); it != din_.rend() && it->t_s > t; ++it) {
    ++n;
  }
  return n;
}

LinkModel::LinkModel(const LinkConfig& config, std::uint64_t run_seed)
    : uplink_(config, config.uplink, stream_seed(run_seed, Stream::kUplink)),
      downlink_(config, config.downlink, stream_seed(run_seed, Stream::kDownlink)) {}

}  // namespace hoverlink::sim
