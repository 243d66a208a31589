// The NatNet client (Boost.Asio): handshake, multicast or unicast reception, reconnection,
// counters and latency statistics. Runs on the caller's io_context and creates no threads.
//
// Every datagram is read into a buffer owned by the client and decoded in place; each
// rigid-body sample goes to the sample handler straight from that buffer, inside the receive
// completion (no queue, no copy of the datagram). Handlers must not block.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/udp.hpp>
#include <boost/asio/steady_timer.hpp>

#include "natnet/config.hpp"
#include "natnet/net.hpp"
#include "natnet/parser.hpp"
#include "natnet/sample.hpp"
#include "natnet/types.hpp"

namespace spdlog {
class logger;
}

namespace hoverlink::natnet {

// Running statistics of a latency, in seconds (Welford's mean and variance).
struct LatencyStats {
  std::uint64_t count = 0;
  double last = 0, min = 0, max = 0, mean = 0, m2 = 0;
  void add(double seconds);
  [[nodiscard]] double stddev() const;
};

struct ClientCounters {
  std::uint64_t datagrams = 0;                                // every datagram read, from anyone
  std::uint64_t frames = 0;                                   // FRAMEOFDATA accepted
  std::uint64_t samples = 0;                                  // samples delivered
  std::uint64_t untracked_samples = 0;                        // of which tracking_valid == false
  std::array<std::uint64_t, kErrorKindCount> parse_errors{};  // by ErrorKind
  std::uint64_t frame_gaps = 0;        // times a frame number jumped forward by more than one
  std::uint64_t frames_missed = 0;     // frame numbers skipped in those jumps
  std::uint64_t frames_reordered = 0;  // older than or equal to the last one: dropped
  std::uint64_t server_restarts = 0;   // frame numbers went far back: new sequence
  std::uint64_t foreign_packets = 0;   // from an address other than the server's: dropped
  std::uint64_t frames_without_server_info = 0;  // before the version was known: dropped
  std::uint64_t unexpected_messages = 0;         // other message ids from the server
  std::uint64_t server_infos = 0;
  std::uint64_t model_defs = 0;
  std::uint64_t connect_requests = 0;
  std::uint64_t model_def_requests = 0;
  std::uint64_t keepalives_sent = 0;
  std::uint64_t silences = 0;  // the server went quiet for silence_timeout: reconnect
  std::uint64_t send_errors = 0;
  [[nodiscard]] std::uint64_t parse_errors_total() const;
};

class Client {
 public:
  // connecting: CONNECT sent, no SERVERINFO yet; requesting_models: SERVERINFO received, no
  // MODELDEF or no frame yet (frames are delivered already, names once MODELDEF came);
  // streaming: both, and frames keep coming (else back to connecting after silence_timeout).
  enum class State : std::uint8_t { stopped, connecting, requesting_models, streaming };
  using SampleHandler = std::function<void(const RigidBodySample&)>;
  // Every accepted frame: the datagram (valid during the call), its summary, receive time.
  using FrameHandler = std::function<void(std::span<const std::uint8_t>, const FrameInfo&,
                                          std::chrono::steady_clock::time_point)>;
  using StateHandler = std::function<void(State)>;

  // Resolves addresses and the interface (throws std::runtime_error on a bad one).
  Client(boost::asio::io_context& io, ClientConfig config, SampleHandler on_sample,
         std::shared_ptr<spdlog::logger> logger = nullptr);
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  void set_frame_handler(FrameHandler h) { on_frame_ = std::move(h); }
  void set_state_handler(StateHandler h) { on_state_ = std::move(h); }

  // Opens the sockets and starts the handshake. Throws std::runtime_error when a socket cannot
  // be opened, bound or joined to the group (startup errors).
  void start();
  void stop();

  [[nodiscard]] State state() const { return state_; }
  [[nodiscard]] const ClientCounters& counters() const { return counters_; }
  [[nodiscard]] const LatencyStats& system_latency() const { return system_latency_; }
  [[nodiscard]] const LatencyStats& software_latency() const { return software_latency_; }
  [[nodiscard]] const std::optional<ServerInfo>& server_info() const { return server_info_; }
  [[nodiscard]] const ModelDef& model_def() const { return model_def_; }
  [[nodiscard]] std::optional<Version> version() const { return version_; }
  [[nodiscard]] const ClientConfig& config() const { return config_; }
  [[nodiscard]] std::uint16_t command_local_port() const;
  // The id being tracked (from rigid_body_id, or rigid_body resolved through MODELDEF).
  [[nodiscard]] std::optional<std::int32_t> tracked_id() const { return tracked_id_; }

 private:
  using udp = boost::asio::ip::udp;
  void set_state(State s);
  void open_data_socket(const boost::asio::ip::address_v4& group, std::uint16_t port);
  void receive_command();
  void receive_data();
  void on_datagram(std::span<const std::uint8_t> d, const udp::endpoint& from,
                   std::chrono::steady_clock::time_point received);
  void on_server_info(std::span<const std::uint8_t> d);
  void on_model_def(std::span<const std::uint8_t> d);
  void on_frame(std::span<const std::uint8_t> d, std::chrono::steady_clock::time_point received);
  void parse_error(const ParseError& e, const char* what);
  void send(MessageId id, std::span<const std::uint8_t> payload = {});
  void send_connect();
  void request_model_def();
  void tick();
  void arm_tick();
  void resolve_tracked();

  ClientConfig config_;
  SampleHandler on_sample_;
  FrameHandler on_frame_;
  StateHandler on_state_;
  std::shared_ptr<spdlog::logger> log_;
  boost::asio::ip::address_v4 server_address_;
  boost::asio::ip::address_v4 interface_address_;
  udp::endpoint server_command_;
  udp::socket command_socket_;
  udp::socket data_socket_;
  boost::asio::steady_timer tick_timer_;
  std::chrono::steady_clock::duration tick_period_{};  // set by the constructor from the timeouts
  udp::endpoint command_from_;
  udp::endpoint data_from_;
  std::vector<std::uint8_t> command_buffer_;  // 64 KiB each: any UDP datagram fits
  std::vector<std::uint8_t> data_buffer_;
  std::vector<std::uint8_t> send_buffer_;
  boost::asio::ip::address_v4 joined_group_;
  std::uint16_t data_port_open_ = 0;

  State state_ = State::stopped;
  ClientCounters counters_;
  LatencyStats system_latency_;
  LatencyStats software_latency_;
  std::optional<ServerInfo> server_info_;
  std::optional<Version> version_;
  std::uint64_t clock_hz_ = 0;
  ModelDef model_def_;
  std::vector<std::pair<std::int32_t, std::string>> names_;  // rigid body id -> name
  std::optional<std::int32_t> tracked_id_;
  bool warned_missing_body_ = false;
  bool have_models_ = false;          // a MODELDEF since the last (re)connect
  bool frame_since_connect_ = false;  // a frame since the last (re)connect

  std::optional<std::int32_t> last_frame_number_;
  std::chrono::steady_clock::time_point last_frame_at_{};
  std::chrono::steady_clock::time_point next_connect_at_{};
  std::chrono::steady_clock::duration backoff_{};
  std::chrono::steady_clock::time_point model_request_at_{};
  bool model_request_pending_ = false;
  std::chrono::steady_clock::time_point last_keepalive_at_{};
  RateLimit foreign_log_{std::chrono::seconds(5)};
  RateLimit parse_log_{std::chrono::seconds(2)};
  RateLimit sequence_log_{std::chrono::seconds(5)};
  std::shared_ptr<bool> alive_ = std::make_shared<bool>(true);
};

const char* to_string(Client::State s);

}  // namespace hoverlink::natnet
