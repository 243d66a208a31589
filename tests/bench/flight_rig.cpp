#include "flight_rig.hpp"

#include <stdlib.h>
#include <sys/stat.h>

#include <fstream>
#include <stdexcept>

#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>
#include <boost/asio/executor_work_guard.hpp>

#include "app/config.hpp"

namespace hoverlink::bench {
namespace {

// A key made for the benchmark (never a lab's): the MAC costs the same whatever its value.
constexpr protocol::Key kBenchKey = {0x62, 0x65, 0x6e, 0x63, 0x68, 0x2d, 0x6b, 0x65,
                                     0x79, 0x2d, 0x6f, 0x6e, 0x6c, 0x79, 0x21, 0x21};
constexpr std::uint32_t kBootId = 7;
constexpr std::int32_t kBodyId = 1;
constexpr const char* kBodyName = "quad";
// Resting on its feet, level: Motive streams Y-up, so the project's z (up) is Motive's y.
constexpr natnet::Vec3f kRestingPoseMotive{0.0F, 0.05F, 0.0F};
// Bounds on each stage of the take-off; they only bound a failure.
constexpr auto kStageTimeout = std::chrono::seconds(15);
constexpr auto kPollInterval = std::chrono::milliseconds(20);

void write_key_file(const std::filesystem::path& path, const protocol::Key& key) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string text;
  for (const auto b : key) {
    text += kHex[b >> 4];
    text += kHex[b & 0xF];
  }
  {
    std::ofstream out(path);
    out << text << "\n";
  }
  ::chmod(path.c_str(), 0600);
}

}  // namespace

FlightRig::TempDir::TempDir() {
  std::string pattern =
      (std::filesystem::temp_directory_path() / "hoverlink-bench-XXXXXX").string();
  if (::mkdtemp(pattern.data()) == nullptr) {
    throw std::runtime_error("cannot make a temporary directory under " +
                             std::filesystem::temp_directory_path().string());
  }
  path = pattern;
}

FlightRig::TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path, ec);
}

FlightRig::FlightRig(RigOptions options) : options_(std::move(options)) {
  write_key_file(dir_ / "link.key", kBenchKey);

  natnet::EmulatorConfig motive;
  motive.address = "127.0.0.1";
  motive.command_port = 0;  // any free port
  motive.multicast = false;
  motive.rate_hz = 0;  // frames come from the MocapSender
  auto quiet =
      std::make_shared<spdlog::logger>("motive", std::make_shared<spdlog::sinks::null_sink_mt>());
  motive_ = std::make_unique<natnet::Emulator>(service_io_, motive, natnet::Emulator::TimeSource{},
                                               quiet);
  motive_->add_rigid_body(kBodyId, kBodyName);
  motive_->set_rigid_body(kBodyId, kRestingPoseMotive, {0, 0, 0, 1}, true);
  motive_->start();

  vehicle_end_ = std::make_unique<PtyFarEnd>((dir_ / "xbee").string());
  vehicle_ = std::make_unique<ShimVehicle>(*vehicle_end_, kBenchKey, kBootId);
  if (options_.with_floor) {
    floor_end_ = std::make_unique<PtyFarEnd>((dir_ / "floor").string());
    floor_end_->start();
    forwarder_ = std::make_unique<FloorForwarder>(floor_end_->device());
    forwarder_->start();
  }

  const nlohmann::json document = daemon_config();
  app::DaemonOptions daemon_options;
  daemon_options.config_path = "(benchmark rig)";
  daemon_options.config_document = document;
  daemon_options.handle_signals = false;
  daemon_ =
      std::make_unique<app::Daemon>(daemon_io_, app::parse_daemon_config(document), daemon_options);
  traces_.resize(options_.max_frames);
  daemon_->on_command_written = [this](const app::Daemon::CommandTrace& t) {
    const std::size_t i = traced_.load(std::memory_order_relaxed);
    if (i >= traces_.size()) {
      return;
    }
    CommandTrace& out = traces_[i];
    out.mocap_frame = t.mocap_frame;
    out.received = t.sample_received;
    out.written = t.written;
    // Without the delimiter, as the far end reports frames.
    out.size = std::min(out.bytes.size(), t.frame.empty() ? 0 : t.frame.size() - 1);
    std::copy_n(t.frame.begin(), out.size, out.bytes.begin());
    traced_.store(i + 1, std::memory_order_release);
  };
  daemon_->start();

  MocapStreams streams;
  streams.version = motive.version;
  streams.period_s = options_.mocap_period_s;
  streams.epoch = daemon_->start_time();
  streams.daemon_port = daemon_->mocap().command_local_port();
  if (forwarder_) {
    streams.floor_port = forwarder_->port();
  }
  streams.max_frames = options_.max_frames;
  sender_ = std::make_unique<MocapSender>(streams, kBodyId, kBodyName, kRestingPoseMotive);

  service_thread_ = std::thread([this] {
    auto guard = boost::asio::make_work_guard(service_io_);
    service_io_.run();
  });
  daemon_thread_ = std::thread([this] {
    auto guard = boost::asio::make_work_guard(daemon_io_);
    daemon_io_.run();
  });
  sender_->start();
}

FlightRig::~FlightRig() {
  stop();
  daemon_.reset();  // closes its port, sockets and log
  forwarder_.reset();
  floor_end_.reset();
  vehicle_.reset();
  vehicle_end_.reset();
  motive_.reset();
}

nlohmann::json FlightRig::daemon_config() const {
  const std::string src = HOVERLINK_SOURCE_DIR;
  nlohmann::json include = {src + "/config/vehicle.json", src + "/config/control.json"};
  nlohmann::json document = {
      {"control", {{"period_s", options_.control_period_s}}},
      {"link",
       {{"auth", "required"},
        {"key_file", (dir_ / "link.key").string()},
        {"serial",
         {{"device", vehicle_end_->device()},
          {"baud", options_.baud},
          {"reopen_initial_ms", 20},
          {"reopen_max_ms", 100}}}}},
      {"mocap",
       {{"server", "127.0.0.1"},
        {"interface", "127.0.0.1"},
        {"transport", "unicast"},
        {"command_port", motive_->command_port()},
        {"rigid_body", kBodyName},
        {"handshake_timeout_s", 0.2},
        {"keepalive_interval_s", 0.5}}},
      {"operator", {{"socket", (dir_ / "run" / "hoverlink.sock").string()}}},
      {"recorder", {{"directory", (dir_ / "logs").string()}, {"prefix", "bench"}}},
      {"logging", {{"level", "warn"}, {"status_line", "off"}}}};
  // The includes as the daemon's loader merges them: the document's own keys win.
  const auto path = dir_ / "daemon.json";
  {
    nlohmann::json on_disk = document;
    on_disk["include"] = include;
    std::ofstream out(path);
    out << on_disk.dump(2) << "\n";
  }
  nlohmann::json merged = app::load_config_document(path.string());
  app::merge_into(merged, options_.overrides);
  return merged;
}

template <class Pred>
void FlightRig::wait_for(const char* stage, Pred done) {
  const auto deadline = Clock::now() + kStageTimeout;
  while (!done()) {
    if (Clock::now() > deadline) {
      const auto status = on_daemon([](app::Daemon& d) { return d.status(); });
      throw std::runtime_error(std::string("benchmark rig: ") + stage + " did not happen within " +
                               std::to_string(kStageTimeout.count()) + " s; daemon status:\n" +
                               status.dump(2));
    }
    std::this_thread::sleep_for(kPollInterval);
  }
}

void FlightRig::take_off() {
  wait_for("handshake, PARAMS and mocap", [&] {
    return on_daemon([](app::Daemon& d) {
      const auto s = d.status();
      return s["link"]["alive"].get<bool>() && s["link"]["params_applied"].get<bool>() &&
             s["mocap"]["valid"].get<bool>();
    });
  });
  // A struct, not a structured binding: clang 14 cannot capture bindings in the lambdas below.
  struct Step {
    const char* command;
    ground::Mode mode;
  };
  for (const Step step :
       {Step{"arm", ground::Mode::armed}, Step{"takeoff", ground::Mode::flying}}) {
    const char* const command = step.command;
    const ground::Mode mode = step.mode;
    const auto reply = on_daemon([&](app::Daemon& d) {
      return d.handle_operator({{"cmd", command}});
    });
    if (!reply.value("ok", false)) {
      throw std::runtime_error(std::string("benchmark rig: ") + command +
                               " refused: " + reply.dump());
    }
    wait_for(command,
             [&] { return on_daemon([&](app::Daemon& d) { return d.core().mode() == mode; }); });
  }
}

void FlightRig::stop() {
  if (stopped_) {
    return;
  }
  stopped_ = true;
  sender_->stop();
  daemon_io_.stop();
  daemon_thread_.join();
  service_io_.stop();
  service_thread_.join();
  if (forwarder_) {
    forwarder_->stop();
  }
}

}  // namespace hoverlink::bench
