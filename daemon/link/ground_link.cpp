#include "link/ground_link.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace hoverlink::link {
namespace {

constexpr double kNever = -1e300;

// Adds the difference of two modular counters (16 or 8 bits) to a 64-bit total.
template <typename T>
void accumulate(std::uint64_t& total, T previous, T current) {
  total += static_cast<T>(current - previous);
}

double loss_ratio(std::uint64_t accepted, std::uint64_t lost) {
  const std::uint64_t all = accepted + lost;
  return all == 0 ? 0.0 : static_cast<double>(lost) / static_cast<double>(all);
}

}  // namespace

protocol::Key load_key_file(const std::string& path) {
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0) {
    throw std::runtime_error("link key file " + path +
                             " does not exist; create one with `hoverlinkd keygen " + path +
                             "` and load the same key into the vehicle, or set link.auth to "
                             "\"insecure-no-key\" to fly without authentication");
  }
  if ((info.st_mode & (S_IRWXG | S_IRWXO)) != 0) {
    throw std::runtime_error("link key file " + path +
                             " is readable by group or others; fix: chmod 600 " + path);
  }
  if (info.st_uid != ::geteuid()) {
    throw std::runtime_error("link key file " + path +
                             " is not owned by the user running the daemon; fix: chown it");
  }
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  const auto key = protocol::parse_key(text.str());
  if (!key) {
    throw std::runtime_error("link key file " + path +
                             " must hold exactly 32 hexadecimal digits (128 bits)");
  }
  return *key;
}

GroundLinkConfig parse_ground_link_config(ConfigReader& reader, double baud) {
  GroundLinkConfig config;
  config.baud = baud;
  const std::string auth = reader.choice_or("auth", "required", {"required", "insecure-no-key"});
  if (auth == "required") {
    const std::string key_file = reader.string_or("key_file", "");
    if (key_file.empty()) {
      throw reader.error_at("key_file",
                            "required when auth is \"required\" (the default); or set auth to "
                            "\"insecure-no-key\" to opt out of authentication explicitly");
    }
    try {
      config.key = load_key_file(key_file);
    } catch (const std::runtime_error& e) {
      throw reader.error_at("key_file", e.what());
    }
  } else {
    if (reader.has("key_file")) {
      throw reader.error_at("key_file", "given with auth \"insecure-no-key\": remove one of them");
    }
    config.key = protocol::insecure_key();
    config.insecure = true;
  }
  auto timings = reader.child_or_empty("timings");
  config.heartbeat_period_s =
      timings.number_or("heartbeat_period_s", config.heartbeat_period_s, {0.02, 1.0, "s"});
  config.params_retry_s =
      timings.number_or("params_retry_s", config.params_retry_s, {0.05, 5.0, "s"});
  config.sync_retry_s = timings.number_or("sync_retry_s", config.sync_retry_s, {0.05, 5.0, "s"});
  config.downlink_timeout_s =
      timings.number_or("downlink_timeout_s", config.downlink_timeout_s, {0.1, 10.0, "s"});
  config.max_backlog_s = timings.number_or("max_backlog_s", config.max_backlog_s, {0.0, 0.5, "s"});
  timings.finish();
  return config;
}

GroundLink::GroundLink(GroundLinkConfig config, std::function<std::uint32_t()> nonce_source)
    : config_(config),
      nonce_source_(std::move(nonce_source)),
      endpoint_(protocol::Role::ground, config_.key),
      budget_(config_.baud) {
  health_.insecure = config_.insecure;
  page_sent_at_.fill(kNever);
  // A random first generation: a vehicle that kept the set of an earlier daemon must not
  // mistake it for ours (only an APPLIED acknowledgement in this session counts anyway).
  health_.params.generation = 0;
}

void GroundLink::event(const std::string& text) {
  if (on_event) {
    on_event(text);
  }
}

void GroundLink::set_params(const OnboardParams& values) {
  if (have_params_ && values == params_) {
    return;
  }
  params_ = values;
  have_params_ = true;
  std::uint8_t next = health_.params.generation;
  if (next == 0) {
    next = static_cast<std::uint8_t>(1U + nonce_source_() % 255U);
  } else {
    next = static_cast<std::uint8_t>(next == 255 ? 1 : next + 1);
  }
  health_.params.generation = next;
  restart_params_upload();
}

void GroundLink::restart_params_upload() {
  health_.params.staged_mask = 0;
  health_.params.applied = false;
  health_.params.refused = false;
  health_.params.refusal.clear();
  page_sent_at_.fill(kNever);
}

void GroundLink::on_port_state(bool open, double now_s) {
  health_.port_open = open;
  budget_.reset(LineBudget::Clock::time_point{} +
                std::chrono::duration_cast<LineBudget::Clock::duration>(
                    std::chrono::duration<double>(now_s)));
}

bool GroundLink::write(std::span<const std::uint8_t> frame, double now_s, const FrameSink& sink) {
  if (frame.empty()) {
    ++health_.encode_failures;
    return false;
  }
  if (!sink(frame)) {
    ++health_.send_refused;
    return false;
  }
  health_.bytes_sent += frame.size();
  last_uplink_s_ = now_s;
  budget_.spend(frame.size(), LineBudget::Clock::time_point{} +
                                  std::chrono::duration_cast<LineBudget::Clock::duration>(
                                      std::chrono::duration<double>(now_s)));
  return true;
}

bool GroundLink::send_command(const protocol::Command& command, double now_s,
                              const FrameSink& sink) {
  if (!endpoint_.in_session()) {
    return false;
  }
  protocol::FrameBuffer buffer{};
  const auto sent = endpoint_.send(command, buffer);
  if (!sent.ok()) {
    ++health_.encode_failures;
    event("COMMAND not sent: " + std::string(protocol::to_string(sent.status)));
    return false;
  }
  if (sent.status == protocol::SendStatus::saturated) {
    ++health_.saturated_commands;
  }
  const auto seq = static_cast<std::uint16_t>((endpoint_.tx_counter() - 1U) & 0xFFFFU);
  const bool written = write(sent.frame, now_s, sink);
  if (written) {
    ++health_.commands_sent;
    sent_commands_[seq & 0xFFU] = {seq, now_s, true};
  }
  send_params_pages(now_s, sink);
  return written;
}

void GroundLink::poll(double now_s, const FrameSink& sink) {
  if (!endpoint_.in_session()) {
    return;
  }
  if (now_s - last_uplink_s_ >= config_.heartbeat_period_s) {
    protocol::FrameBuffer buffer{};
    const protocol::Heartbeat heartbeat{static_cast<std::uint8_t>(kill_ ? HL_CMD_FLAG_KILL : 0)};
    const auto sent = endpoint_.send(heartbeat, buffer);
    if (sent.ok() && write(sent.frame, now_s, sink)) {
      ++health_.heartbeats_sent;
    }
  }
  send_params_pages(now_s, sink);
}

void GroundLink::send_params_pages(double now_s, const FrameSink& sink) {
  auto& params = health_.params;
  if (!endpoint_.in_session() || !have_params_ || params.applied || params.refused) {
    return;
  }
  const auto now =
      LineBudget::Clock::time_point{} +
      std::chrono::duration_cast<LineBudget::Clock::duration>(std::chrono::duration<double>(now_s));
  for (std::size_t page = 0; page < HL_PARAM_PAGES; ++page) {
    if ((params.staged_mask & (1U << page)) != 0 ||
        now_s - page_sent_at_[page] < config_.params_retry_s) {
      continue;
    }
    if (budget_.backlog_seconds(now) > config_.max_backlog_s) {
      return;  // the next COMMAND must not wait behind a page: try again later
    }
    protocol::ParamsPage msg{};
    msg.generation = params.generation;
    msg.page = static_cast<std::uint8_t>(page);
    msg.page_count = HL_PARAM_PAGES;
    std::copy_n(params_.begin() + static_cast<std::ptrdiff_t>(page * HL_PARAMS_PER_PAGE),
                HL_PARAMS_PER_PAGE, msg.values);
    protocol::FrameBuffer buffer{};
    const auto sent = endpoint_.send(msg, buffer);
    if (!sent.ok()) {
      params.refused = true;
      params.refusal = "page " + std::to_string(page) +
                       " cannot be encoded: " + std::string(protocol::to_string(sent.status));
      event("parameter upload stopped: " + params.refusal);
      return;
    }
    if (write(sent.frame, now_s, sink)) {
      ++health_.params_sent;
      page_sent_at_[page] = now_s;
    }
  }
}

void GroundLink::on_bytes(std::span<const std::uint8_t> bytes, double now_s,
                          const FrameSink& sink) {
  endpoint_.feed(bytes, [&](const protocol::Received& received) { handle(received, now_s, sink); });
  health_.ground_rx = endpoint_.counters();
}

void GroundLink::handle(const protocol::Received& received, double now_s, const FrameSink& sink) {
  if (received.status != protocol::RxStatus::ok || !received.message) {
    return;  // counted by the endpoint under its reason
  }
  const auto& message = *received.message;
  if (const auto* hello = std::get_if<protocol::Hello>(&message)) {
    ++health_.hellos_received;
    health_.vehicle_state = hello->state;
    handle_hello(*hello, now_s, sink);
    return;
  }
  health_.last_downlink_s = now_s;
  session_downlink_s_ = now_s;
  if (const auto* telemetry = std::get_if<protocol::Telemetry>(&message)) {
    handle_telemetry(*telemetry, now_s);
  } else if (const auto* ack = std::get_if<protocol::ParamsAck>(&message)) {
    ++health_.acks_received;
    handle_ack(*ack);
    send_params_pages(now_s, sink);  // the next page right behind the acknowledgement
  }
}

void GroundLink::handle_hello(const protocol::Hello& hello, double now_s, const FrameSink& sink) {
  switch (endpoint_.on_hello(hello)) {
    case protocol::HelloAction::none:
      return;
    case protocol::HelloAction::resend_sync:
      if (now_s - last_sync_s_ >= config_.sync_retry_s) {
        if (write(endpoint_.last_sync_frame(), now_s, sink)) {
          ++health_.syncs_sent;
          last_sync_s_ = now_s;
        }
      }
      return;
    case protocol::HelloAction::sync:
      if (endpoint_.in_session() && session_downlink_s_ &&
          now_s - *session_downlink_s_ <= config_.downlink_timeout_s) {
        ++health_.hellos_ignored;
        if (!hello_ignored_said_) {
          hello_ignored_said_ = true;
          event(
              "a HELLO for another session while the vehicle's frames in ours still arrive: "
              "ignored (a replayed HELLO, SPEC §4.3)");
        }
        return;
      }
      if (endpoint_.in_session() && hello.session_g == 0) {
        event("the vehicle has no session (it rebooted): starting a new one");
      } else if (endpoint_.in_session()) {
        event(
            "the vehicle is in another session (another ground station, or ours expired): "
            "starting a new one");
      }
      start_session(hello.challenge, now_s, sink);
      return;
  }
}

void GroundLink::start_session(std::uint32_t challenge, double now_s, const FrameSink& sink) {
  std::uint32_t nonce = 0;
  while (nonce == 0) {
    nonce = nonce_source_();
  }
  protocol::FrameBuffer buffer{};
  const auto sent = endpoint_.send_sync(challenge, nonce, buffer);
  if (!sent.ok()) {
    event("SYNC not sent: " + std::string(protocol::to_string(sent.status)));
    return;
  }
  ++health_.sessions;
  health_.session_g = nonce;
  session_downlink_s_.reset();
  hello_ignored_said_ = false;
  previous_telemetry_.reset();
  sent_commands_.fill({});
  restart_params_upload();
  if (write(sent.frame, now_s, sink)) {
    ++health_.syncs_sent;
  }
  last_sync_s_ = now_s;
  event("session " + std::to_string(health_.sessions) + " started (SYNC sent)");
}

void GroundLink::handle_ack(const protocol::ParamsAck& ack) {
  auto& params = health_.params;
  if (ack.generation != params.generation || params.applied || params.refused) {
    return;  // an acknowledgement of an older generation, or a duplicate
  }
  switch (ack.status) {
    case HL_ACK_STAGED:
      params.staged_mask = ack.received_mask;
      return;
    case HL_ACK_APPLIED:
      params.staged_mask = ack.received_mask;
      params.applied = true;
      event("onboard parameters applied (generation " + std::to_string(ack.generation) + ")");
      return;
    default: {
      const hl_param_info* info = hl_param_info_of(ack.bad_slot);
      const std::string name = info != nullptr ? info->name : "(no parameter named)";
      const std::string what = ack.status == HL_ACK_OUT_OF_RANGE   ? "out of range"
                               : ack.status == HL_ACK_INCONSISTENT ? "inconsistent with the set"
                               : ack.status == HL_ACK_BAD_PAGE     ? "bad page"
                                                                   : "refused";
      params.refused = true;
      params.refusal = "the vehicle refused parameter " + name + " (page " +
                       std::to_string(ack.page) + "): " + what;
      if (info != nullptr) {
        params.refusal += "; allowed " + std::to_string(info->min) + " to " +
                          std::to_string(info->max) + " " + info->unit;
      }
      event(params.refusal);
      return;
    }
  }
}

void GroundLink::handle_telemetry(const protocol::Telemetry& telemetry, double now_s) {
  ++health_.telemetry_received;
  health_.telemetry = telemetry;
  health_.telemetry_time_s = now_s;
  health_.vehicle_state = telemetry.state;
  if (previous_telemetry_) {
    const auto& before = *previous_telemetry_;
    auto& totals = health_.vehicle_rx;
    accumulate(totals.accepted, before.frames_accepted, telemetry.frames_accepted);
    accumulate(totals.crc_failures, before.crc_failures, telemetry.crc_failures);
    accumulate(totals.auth_failures, before.auth_failures, telemetry.auth_failures);
    accumulate(totals.replays, before.replays, telemetry.replays);
    accumulate(totals.gaps, before.gaps, telemetry.gaps);
    accumulate(totals.malformed, before.malformed, telemetry.malformed);
  }
  previous_telemetry_ = telemetry;

  auto& sent = sent_commands_[telemetry.last_command_seq & 0xFFU];
  if (sent.valid && sent.seq == telemetry.last_command_seq) {
    const double rtt = now_s - sent.time_s;
    sent.valid = false;  // the first echo is the round trip; later echoes are older news
    auto& stats = health_.rtt;
    stats.last_s = rtt;
    stats.min_s = stats.samples == 0 ? rtt : std::min(stats.min_s, rtt);
    stats.max_s = stats.samples == 0 ? rtt : std::max(stats.max_s, rtt);
    ++stats.samples;
    rtt_sum_s_ += rtt;
    stats.mean_s = rtt_sum_s_ / static_cast<double>(stats.samples);
  }
  if (on_telemetry) {
    on_telemetry(telemetry, now_s);
  }
}

const LinkHealth& GroundLink::health(double now_s) {
  health_.in_session = endpoint_.in_session();
  health_.downlink_age_s = now_s - health_.last_downlink_s;
  health_.alive = health_.in_session && health_.telemetry_received + health_.acks_received > 0 &&
                  health_.downlink_age_s <= config_.downlink_timeout_s;
  health_.ground_rx = endpoint_.counters();
  health_.uplink_loss = loss_ratio(health_.vehicle_rx.accepted, health_.vehicle_rx.gaps);
  health_.downlink_loss = loss_ratio(health_.ground_rx.frames_accepted, health_.ground_rx.gaps);
  return health_;
}

}  // namespace hoverlink::link
