#include "app/daemon.hpp"

#include <sys/random.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "app/version.hpp"
#include "common/system.hpp"
#include "estimation/estimator.hpp"
#include "hoverlink/protocol.hpp"

namespace hoverlink::app {
namespace {

using namespace std::chrono_literals;

constexpr auto kTickPeriod = 10ms;
// After the core says the shutdown is complete, wait this long at most for the vehicle to
// report DISARMED (the ARM flag is already dropped) before exiting.
constexpr double kDisarmConfirmS = 1.0;

nlohmann::json ok(const std::string& message) {
  return {{"ok", true}, {"message", message}};
}
nlohmann::json refused(const std::string& why) {
  return {{"ok", false}, {"error", why}};
}

nlohmann::json from_result(const ground::OperatorResult& r) {
  return r.ok ? ok(r.message) : refused(r.message);
}

bool is_warning_event(const std::string& event) {
  for (const char* word :
       {"lost", "failsafe", "refused", "fence", "KILL", "did not", "disarmed itself"}) {
    if (event.find(word) != std::string::npos) {
      return true;
    }
  }
  return false;
}

const char* vehicle_state_name(const std::optional<std::uint8_t>& state) {
  return state ? protocol::vehicle_state_name(*state) : "?";
}

}  // namespace

std::uint32_t system_random_u32() {
  std::uint32_t value = 0;
  for (;;) {
    const ssize_t n = ::getrandom(&value, sizeof value, 0);
    if (n == static_cast<ssize_t>(sizeof value)) {
      return value;
    }
    if (n < 0 && errno != EINTR) {
      throw std::runtime_error(std::string("getrandom failed: ") + errno_text(errno));
    }
  }
}

Daemon::Daemon(boost::asio::io_context& io, DaemonConfig config, DaemonOptions options)
    : io_(io),
      config_(std::move(config)),
      options_(std::move(options)),
      start_(Clock::now()),
      core_(config_.flight),
      link_(config_.link.ground, options_.nonce_source
                                     ? options_.nonce_source
                                     : std::function<std::uint32_t()>(system_random_u32)),
      serial_(io, config_.link.serial,
              {[this](std::span<const std::uint8_t> bytes, Clock::time_point at) {
                 link_.on_bytes(bytes, to_seconds(at), sink_);
               },
               [this](bool open, const std::string&) { link_.on_port_state(open, now_s()); }}),
      sink_([this](std::span<const std::uint8_t> frame) { return write_frame(frame); }),
      operator_(io, config_.operator_socket.socket,
                [this](const nlohmann::json& request) { return handle_operator(request); }),
      timer_(io),
      mocap_warning_(std::chrono::duration_cast<Clock::duration>(
          std::chrono::duration<double>(config_.logging.repeat_interval_s))),
      link_warning_(mocap_warning_),
      write_warning_(mocap_warning_),
      counter_warning_(mocap_warning_) {
  link_.on_event = [](const std::string& event) { spdlog::info("link: {}", event); };
}

Daemon::~Daemon() {
  if (!finished_) {
    finish(exit_code_, "destroyed");
  }
}

bool Daemon::write_frame(std::span<const std::uint8_t> frame) {
  const auto result = serial_.write_frame(frame);
  if (on_command_written && step_sample_ != nullptr) {
    if (result == link::WriteResult::written) {
      on_command_written({step_sample_->frame_number, step_sample_->received, Clock::now(), frame});
    }
    step_sample_ = nullptr;  // only the step's first frame, its COMMAND
  }
  if (result == link::WriteResult::written || result == link::WriteResult::queued) {
    return true;
  }
  ++write_failures_;
  return false;
}

void Daemon::warn_limited(natnet::RateLimit& limit, const std::string& text) {
  std::uint64_t held = 0;
  if (limit.allow(Clock::now(), held)) {
    if (held > 0) {
      spdlog::warn("{} ({} similar held back)", text, held);
    } else {
      spdlog::warn("{}", text);
    }
  }
}

void Daemon::start() {
  const double now = now_s();
  if (config_.link.ground.insecure) {
    spdlog::warn(
        "link authentication is OFF (link.auth = \"insecure-no-key\"): anyone in radio "
        "range can command the vehicle");
  }
  // The operator socket's directory (the systemd unit's RuntimeDirectory makes it; a developer
  // running by hand may not have it).
  {
    namespace fs = std::filesystem;
    const fs::path parent = fs::path(config_.operator_socket.socket).parent_path();
    std::error_code ec;
    if (!parent.empty() && !fs::exists(parent, ec)) {
      fs::create_directories(parent, ec);
      if (!ec) {
        fs::permissions(parent,
                        fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec, ec);
      }
    }
  }
  if (config_.recorder.enabled) {
    // The same layout as hoverlink-sim batch's sidecar: one plot script reads both.
    nlohmann::json sidecar;
    sidecar["generator"] = "hoverlinkd";
    sidecar["ground"] = core_.log_sidecar();
    sidecar["version"] = kVersion;
    sidecar["config_file"] = options_.config_path;
    sidecar["config"] = options_.config_document;
    char host[256] = {};
    if (::gethostname(host, sizeof host - 1) == 0) {
      sidecar["host"] = host;
    }
    sidecar["time_axis"] = "seconds on the daemon's steady clock since its start";
    merge_into(sidecar, options_.extra_sidecar);
    recorder_ = std::make_unique<Recorder>(config_.recorder, ground::GroundCore::log_columns(),
                                           std::move(sidecar));
    spdlog::info("recording to {}", recorder_->csv_path());
  }
  operator_.start();

  link_.set_params(core_.onboard_params());
  serial_.start();

  mocap_ = std::make_unique<natnet::Client>(
      io_, config_.mocap, [this](const natnet::RigidBodySample& s) { on_sample(s); });
  mocap_->set_state_handler(
      [](natnet::Client::State state) { spdlog::info("mocap: {}", natnet::to_string(state)); });
  mocap_->start();

  if (options_.handle_signals) {
    signals_.emplace(io_, SIGINT, SIGTERM);
    wait_signal();
  }

  spdlog::info(
      "hoverlinkd {} started: controller {}, period {} s, serial {} at {} baud, mocap "
      "{} ({})",
      kVersion, control::to_string(config_.flight.control.controller),
      config_.flight.control.period_s, config_.link.serial.device, config_.link.serial.baud,
      config_.mocap.server_address, config_.mocap.multicast ? "multicast" : "unicast");
  use_window_start_s_ = now;
  last_flush_s_ = now;
  next_tick_ = Clock::now() + kTickPeriod;
  arm_timer();
}

void Daemon::wait_signal() {
  signals_->async_wait([this](const boost::system::error_code& ec, int signal) {
    if (ec || finished_) {
      return;
    }
    on_signal(signal == SIGINT ? "SIGINT" : "SIGTERM");
    if (!finished_) {
      wait_signal();
    }
  });
}

void Daemon::arm_timer() {
  timer_.expires_at(next_tick_);
  timer_.async_wait([this](const boost::system::error_code& ec) {
    if (ec || finished_) {
      return;
    }
    const auto now = Clock::now();
    next_tick_ += kTickPeriod;
    if (next_tick_ < now) {
      next_tick_ = now + kTickPeriod;  // fell behind (a stall): no burst of catch-up ticks
    }
    on_tick();
    if (!finished_) {
      arm_timer();
    }
  });
}

void Daemon::on_sample(const natnet::RigidBodySample& s) {
  if (finished_) {
    return;
  }
  ++mocap_samples_;
  const double now = now_s();
  const auto pose = estimation::PoseSample::from_motive(
      config_.flight.estimation.motive_up, to_seconds(s.mid_exposure),
      Eigen::Vector3d(s.position.x, s.position.y, s.position.z),
      Eigen::Quaterniond(s.orientation.qw, s.orientation.qx, s.orientation.qy, s.orientation.qz),
      s.tracking_valid);
  if (core_.on_pose(pose, now)) {
    step_sample_ = &s;
    run_step(now);
    step_sample_ = nullptr;
  }
}

void Daemon::run_step(double now) {
  const auto& health = link_.health(now);
  const auto result = core_.step(now, health);
  link_.set_kill(result.kill);
  bool written = false;
  if (result.command) {
    written = link_.send_command(*result.command, now, sink_);
    if (!written && health.in_session) {
      warn_limited(write_warning_, fmt::format("COMMAND not written: serial port {} is {}",
                                               config_.link.serial.device,
                                               serial_.is_open() ? "not taking bytes" : "closed"));
    }
  }
  ++steps_;
  state_age_.add(result.state_age_s);
  spdlog::debug("step {:.3f} s: {} state age {:.1f} ms, command {}", now,
                ground::to_string(core_.mode()), result.state_age_s * 1e3,
                result.command ? (written ? "written" : "not written") : "none");
  use_recorder([&](Recorder& r) { r.row(now, core_.last_row()); });
  drain_events();
}

void Daemon::use_recorder(const std::function<void(Recorder&)>& action) {
  if (!recorder_ || recorder_failed_) {
    return;
  }
  try {
    action(*recorder_);
  } catch (const std::exception& e) {
    // Flying matters more than the log: say so once, keep flying.
    recorder_failed_ = true;
    spdlog::error("flight log {} stopped: {}", recorder_->csv_path(), e.what());
  }
}

void Daemon::drain_events() {
  for (const auto& event : core_.drain_events()) {
    if (is_warning_event(event)) {
      spdlog::warn("{}", event);
    } else {
      spdlog::info("{}", event);
    }
  }
}

void Daemon::on_tick() {
  const double now = now_s();
  link_.poll(now, sink_);
  if (core_.step_overdue(now)) {
    run_step(now);
  }
  const auto& health = link_.health(now);
  check_warnings(now, health);
  update_link_use(now);
  if (recorder_ && now - last_flush_s_ >= config_.recorder.flush_interval_s) {
    use_recorder([](Recorder& r) { r.flush(); });
    last_flush_s_ = now;
  }
  update_status_line(now);
  if (on_tick_hook) {
    on_tick_hook(now);
  }
  check_shutdown(now);
}

void Daemon::check_warnings(double now, const link::LinkHealth& health) {
  const auto mocap = core_.estimator().health(now);
  const double timeout = config_.flight.safety.mocap_timeout_s;
  if (!mocap.initialised || mocap.sample_age_s > timeout) {
    // Throttled from the first: mocap is expected within the first second of a start.
    if (now > 1.0) {
      warn_limited(
          mocap_warning_,
          mocap.initialised
              ? fmt::format("no fresh mocap: last valid sample {:.1f} s ago (mocap {}, {} "
                            "samples received)",
                            mocap.sample_age_s, natnet::to_string(mocap_->state()), mocap_samples_)
              : fmt::format("no valid mocap sample yet (mocap {}, {} samples received; "
                            "is Motive streaming rigid body \"{}\"?)",
                            natnet::to_string(mocap_->state()), mocap_samples_,
                            config_.mocap.rigid_body_name));
    }
  }
  if (!health.alive && now > 2.0) {
    warn_limited(link_warning_,
                 !serial_.is_open() ? fmt::format("no link: serial port {} is not open",
                                                  config_.link.serial.device)
                 : !health.in_session
                     ? std::string("no link: no session with the vehicle (nothing valid heard; is "
                                   "it powered, the baud right, the key the same?)")
                     : fmt::format("link down: nothing heard from the vehicle for {:.1f} s",
                                   health.downlink_age_s));
  }
  // Counters that should stay at zero: say when they grow.
  const auto report = [&](const char* what, std::uint64_t current, std::uint64_t& warned) {
    if (current > warned) {
      std::uint64_t held = 0;
      if (counter_warning_.allow(Clock::now(), held)) {
        spdlog::warn("{}: +{} (total {})", what, current - warned, current);
        warned = current;
      }
    }
  };
  report("downlink CRC failures", health.ground_rx.crc_failures, warned_crc_);
  report("downlink authentication failures", health.ground_rx.auth_failures, warned_auth_);
  report("uplink CRC failures at the vehicle", health.vehicle_rx.crc_failures, warned_vehicle_crc_);
  report("uplink authentication failures at the vehicle", health.vehicle_rx.auth_failures,
         warned_vehicle_auth_);
  report("mocap samples rejected by the estimator", mocap.rejected_total(), warned_rejected_);
  report("NatNet packets that failed to parse", mocap_->counters().parse_errors_total(),
         warned_parse_);
}

void Daemon::update_link_use(double now) {
  const double dt = now - use_window_start_s_;
  if (dt < 1.0) {
    return;
  }
  const double capacity = config_.link.serial.baud / link::kBitsPerByte8N1;
  const auto& stats = serial_.stats();
  uplink_use_ = static_cast<double>(stats.bytes_out - use_bytes_out_) / dt / capacity;
  downlink_use_ = static_cast<double>(stats.bytes_in - use_bytes_in_) / dt / capacity;
  use_bytes_out_ = stats.bytes_out;
  use_bytes_in_ = stats.bytes_in;
  use_window_start_s_ = now;
}

void Daemon::update_status_line(double now) {
  if (!options_.status_line || !options_.status_line->enabled() ||
      now - last_status_s_ < config_.logging.status_interval_s) {
    return;
  }
  last_status_s_ = now;
  const auto& health = link_.health();
  const auto mocap = core_.estimator().health(now);
  const auto estimate = core_.estimator().estimate(now);
  const auto& row = core_.last_row();
  const double z_ref = row[6];
  std::string text = fmt::format(
      "{:7.1f}s {}/{} z {:.3f} (ref {:.3f}) m | mocap {:.0f} Hz age {:.1f} ms | link {} rtt {} "
      "up {:.0f}% dn {:.0f}% | vehicle {}",
      now, ground::to_string(core_.mode()), control::to_string(core_.phase(now)),
      estimate.position.z(), std::isfinite(z_ref) ? z_ref : 0.0, mocap.rate_hz,
      mocap.initialised ? mocap.sample_age_s * 1e3 : -1.0, health.alive ? "up" : "DOWN",
      health.rtt.samples > 0 ? fmt::format("{:.0f} ms", health.rtt.last_s * 1e3) : "-",
      uplink_use_ * 100.0, downlink_use_ * 100.0, vehicle_state_name(health.vehicle_state));
  if (health.telemetry) {
    text += fmt::format(" {:.1f} V", health.telemetry->battery_v);
  }
  if (shutting_down_) {
    text += " | shutting down";
  }
  options_.status_line->show(text);
}

void Daemon::on_signal(const std::string& name) {
  if (finished_) {
    return;
  }
  if (shutting_down_) {
    spdlog::error(
        "{} again: exiting at once in mode {}; if the vehicle is in the air its "
        "failsafe takes over (it levels and descends after {} s without commands)",
        name, ground::to_string(core_.mode()), config_.flight.onboard.link_timeout_s);
    finish(1, name + " twice: exited at once");
    return;
  }
  request_shutdown(name);
}

void Daemon::request_shutdown(const std::string& why) {
  if (finished_ || shutting_down_) {
    return;
  }
  const double now = now_s();
  shutting_down_ = true;
  shutdown_at_s_ = now;
  const auto result = core_.request_shutdown(now);
  spdlog::info("{}: shutting down ({}; mode {}); a second signal exits at once", why,
               result.message, ground::to_string(core_.mode()));
  drain_events();
  check_shutdown(now);
}

void Daemon::check_shutdown(double now) {
  if (!shutting_down_ || finished_) {
    return;
  }
  if (core_.shutdown_complete(now)) {
    if (shutdown_complete_at_s_ < 0) {
      shutdown_complete_at_s_ = now;
    }
    const auto& health = link_.health();
    const bool disarmed = health.vehicle_state && *health.vehicle_state == HL_SHIM_DISARMED;
    if (disarmed || !health.alive || now - shutdown_complete_at_s_ >= kDisarmConfirmS) {
      // One last step, so that the log's last row is the state the daemon leaves in.
      run_step(now);
      if (!disarmed && health.alive) {
        spdlog::warn("the vehicle did not confirm DISARMED within {} s (it reports {})",
                     kDisarmConfirmS, vehicle_state_name(health.vehicle_state));
      }
      finish(0, "shutdown: " + std::string(ground::to_string(core_.mode())) + ", vehicle " +
                    vehicle_state_name(health.vehicle_state));
    }
    return;
  }
  if (now - shutdown_at_s_ > config_.flight.safety.shutdown_timeout_s) {
    spdlog::error(
        "the vehicle did not land within safety.shutdown_timeout_s = {} s (mode {}); "
        "exiting: the vehicle's failsafe takes over",
        config_.flight.safety.shutdown_timeout_s, ground::to_string(core_.mode()));
    finish(1, "shutdown timed out in mode " + std::string(ground::to_string(core_.mode())));
  }
}

nlohmann::json Daemon::summary(double now) {
  const auto& health = link_.health(now);
  const auto& stats = serial_.stats();
  const double capacity = config_.link.serial.baud / link::kBitsPerByte8N1;
  const double elapsed = std::max(now, 1e-9);
  const auto mocap = core_.estimator().health(now);
  return {{"duration_s", now},
          {"end_reason", end_reason_},
          {"exit_code", exit_code_},
          {"steps", steps_},
          {"state_age_ms", state_age_.json_ms()},
          {"rtt_ms",
           {{"samples", health.rtt.samples},
            {"mean", health.rtt.mean_s * 1e3},
            {"min", health.rtt.min_s * 1e3},
            {"max", health.rtt.max_s * 1e3}}},
          {"link",
           {{"sessions", health.sessions},
            {"commands_sent", health.commands_sent},
            {"heartbeats_sent", health.heartbeats_sent},
            {"params_sent", health.params_sent},
            {"telemetry_received", health.telemetry_received},
            {"uplink_loss", health.uplink_loss},
            {"downlink_loss", health.downlink_loss},
            {"crc_failures", health.ground_rx.crc_failures},
            {"auth_failures", health.ground_rx.auth_failures},
            {"vehicle_crc_failures", health.vehicle_rx.crc_failures},
            {"vehicle_auth_failures", health.vehicle_rx.auth_failures},
            {"bytes_out", stats.bytes_out},
            {"bytes_in", stats.bytes_in},
            {"uplink_use", static_cast<double>(stats.bytes_out) / elapsed / capacity},
            {"downlink_use", static_cast<double>(stats.bytes_in) / elapsed / capacity},
            {"port_opens", stats.opens},
            {"port_losses", stats.losses},
            {"short_writes", stats.short_writes},
            {"frames_refused", stats.frames_refused}}},
          {"mocap",
           {{"samples", mocap_samples_},
            {"accepted", mocap.accepted},
            {"rejected", mocap.rejected_total()},
            {"parse_errors", mocap_ ? mocap_->counters().parse_errors_total() : 0},
            {"frame_gaps", mocap_ ? mocap_->counters().frame_gaps : 0}}}};
}

void Daemon::spdlog_error(const std::string& text) {
  spdlog::error("{}", text);
}

void Daemon::finish(int code, const std::string& why) {
  if (finished_) {
    return;
  }
  finished_ = true;
  exit_code_ = code;
  end_reason_ = why;
  const double now = now_s();
  boost::system::error_code ignored;
  timer_.cancel();
  if (signals_) {
    signals_->cancel(ignored);
  }
  if (mocap_) {
    mocap_->stop();
  }
  operator_.stop();
  serial_.stop();
  use_recorder([&](Recorder& r) {
    r.annotate("summary", summary(now));
    r.close();
    spdlog::info("flight log complete: {} ({} rows)", r.csv_path(), r.rows());
  });
  if (options_.status_line) {
    options_.status_line->finish();
  }
  spdlog::info("hoverlinkd stopped ({}), exit code {}", why, code);
  spdlog::default_logger()->flush();
  if (on_finished) {
    on_finished();
  }
}

nlohmann::json Daemon::kill(double now) {
  const auto result = core_.kill(now);
  link_.set_kill(true);
  bool written = false;
  if (result.command) {
    written = link_.send_command(*result.command, now, sink_);
  }
  drain_events();
  if (written) {
    spdlog::warn("operator: KILL written to the vehicle");
    return ok("KILL sent: motors off (disarm to clear)");
  }
  spdlog::warn("operator: KILL latched but not written now (no session or port closed)");
  return ok(
      "KILL latched, but not written now (no link session or the port is closed): every "
      "frame carries it once the link is back; disarm to clear");
}

nlohmann::json Daemon::handle_operator(const nlohmann::json& request) {
  if (finished_) {
    return refused("the daemon is stopping");
  }
  const std::string cmd = request.value("cmd", "");
  const double now = now_s();
  nlohmann::json reply;
  if (cmd == "status") {
    return status();
  }
  if (cmd == "kill") {
    reply = kill(now);
  } else if (shutting_down_ && cmd != "land" && cmd != "disarm") {
    reply = refused(cmd + " refused: the daemon is shutting down (landing and disarming)");
  } else if (cmd == "arm") {
    reply = from_result(core_.arm(now, link_.health(now)));
  } else if (cmd == "takeoff") {
    reply = from_result(core_.takeoff(now));
  } else if (cmd == "land") {
    reply = from_result(core_.land(now));
  } else if (cmd == "disarm") {
    reply = from_result(core_.disarm(now));
  } else if (cmd == "goto") {
    Eigen::Vector3d target;
    bool good = true;
    for (int i = 0; i < 3; ++i) {
      const char* key = i == 0 ? "x" : i == 1 ? "y" : "z";
      if (!request.contains(key) || !request[key].is_number()) {
        good = false;
        break;
      }
      target[i] = request[key].get<double>();
    }
    reply = good ? from_result(core_.go_to(now, target))
                 : refused("goto needs numbers \"x\", \"y\", \"z\" (m, world frame)");
  } else {
    reply = refused("unknown command \"" + cmd +
                    "\"; commands: arm, takeoff, land, disarm, kill, goto, status");
  }
  if (reply.value("ok", false)) {
    spdlog::info("operator: {}: {}", cmd, reply.value("message", ""));
  } else {
    spdlog::warn("operator: {}", reply.value("error", ""));
  }
  drain_events();
  return reply;
}

nlohmann::json Daemon::status() {
  const double now = now_s();
  const auto& health = link_.health(now);
  nlohmann::json s = core_.status(now, health);
  s["ok"] = true;
  const auto& stats = serial_.stats();
  s["daemon"] = {{"version", kVersion},
                 {"uptime_s", now},
                 {"shutting_down", shutting_down_},
                 {"steps", steps_},
                 {"log", recorder_ ? recorder_->csv_path() : ""},
                 {"log_rows", recorder_ ? recorder_->rows() : 0},
                 {"state_age_ms", state_age_.json_ms()}};
  s["link"]["rtt_min_ms"] = health.rtt.min_s * 1e3;
  s["link"]["rtt_max_ms"] = health.rtt.max_s * 1e3;
  s["link"]["rtt_samples"] = health.rtt.samples;
  s["link"]["sessions"] = health.sessions;
  s["link"]["uplink_use"] = uplink_use_;
  s["link"]["downlink_use"] = downlink_use_;
  s["link"]["telemetry_received"] = health.telemetry_received;
  s["link"]["hellos_ignored"] = health.hellos_ignored;
  s["link"]["write_failures"] = write_failures_;
  s["serial"] = {{"device", config_.link.serial.device},
                 {"baud", config_.link.serial.baud},
                 {"open", serial_.is_open()},
                 {"opens", stats.opens},
                 {"open_failures", stats.open_failures},
                 {"losses", stats.losses},
                 {"bytes_in", stats.bytes_in},
                 {"bytes_out", stats.bytes_out},
                 {"frames_out", stats.frames_out},
                 {"short_writes", stats.short_writes},
                 {"frames_refused", stats.frames_refused}};
  if (mocap_) {
    const auto& c = mocap_->counters();
    s["mocap"]["client"] = {{"state", natnet::to_string(mocap_->state())},
                            {"server", config_.mocap.server_address},
                            {"frames", c.frames},
                            {"samples", c.samples},
                            {"untracked_samples", c.untracked_samples},
                            {"parse_errors", c.parse_errors_total()},
                            {"frame_gaps", c.frame_gaps},
                            {"frames_missed", c.frames_missed},
                            {"silences", c.silences},
                            {"system_latency_ms", mocap_->system_latency().mean * 1e3}};
  }
  return s;
}

}  // namespace hoverlink::app
