// The operator's control socket: JSON lines over a Unix-domain stream socket.
//
// Each request is one JSON object on one line, e.g. {"cmd":"arm"} or
// {"cmd":"goto","x":0,"y":0,"z":0.5}; each answer is one JSON object on one line with
// "ok": true/false and, when false, "error": a sentence saying why. The server only carries
// lines; what a command does is the handler's business (the flight manager). The socket file is
// created with mode 0660 (owner and group: the lab's operators), a stale file from a crashed
// daemon is replaced, and a live one (another daemon running) is an error.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <list>
#include <memory>
#include <string>
#include <string_view>

#include <boost/asio/io_context.hpp>
#include <boost/asio/local/stream_protocol.hpp>
#include <nlohmann/json.hpp>

namespace hoverlink::app {

struct OperatorServerStats {
  std::uint64_t connections = 0;
  std::uint64_t requests = 0;
  std::uint64_t bad_requests = 0;    // not JSON, not an object, or no "cmd"
  std::uint64_t oversize_lines = 0;  // longer than kMaxLineBytes: the client is dropped
  std::uint64_t refused_clients = 0;
};

// Longest request line accepted (without its '\n'); operator requests are a few dozen bytes.
inline constexpr std::size_t kOperatorMaxLineBytes = 4096;

// Answers one request (a JSON object with a string "cmd") with a JSON object; must not throw.
using OperatorHandler = std::function<nlohmann::json(const nlohmann::json& request)>;

// The socket-free core of the server: one request line to the reply line written back.
// `line` is the request without its '\n' (trailing '\r's are ignored). The reply is one JSON
// object and a '\n':
//  - longer than kOperatorMaxLineBytes: {"ok": false, "error": ...}, counted in
//    stats.oversize_lines (the server then drops the client);
//  - else counted in stats.requests; not a JSON object with a string "cmd": a refusal saying
//    why, counted in stats.bad_requests;
//  - else the handler's answer with the request's "id" echoed (an exception from the handler,
//    or an answer that is not an object, becomes an "internal error" refusal).
// Never throws. Bytes that are not UTF-8 and that an error message quotes from the request are
// replaced (U+FFFD), so that the reply is always valid JSON.
[[nodiscard]] std::string answer_request_line(std::string_view line, const OperatorHandler& handler,
                                              OperatorServerStats& stats);

class OperatorServer {
 public:
  static constexpr std::size_t kMaxLineBytes = kOperatorMaxLineBytes;
  static constexpr std::size_t kMaxClients = 16;

  using Handler = OperatorHandler;

  OperatorServer(boost::asio::io_context& io, std::string socket_path, Handler handler);
  OperatorServer(const OperatorServer&) = delete;
  OperatorServer& operator=(const OperatorServer&) = delete;
  ~OperatorServer();

  // Binds and listens. Throws std::runtime_error with a sentence saying what to do when the
  // path is in use by a live daemon or cannot be created.
  void start();
  void stop();

  [[nodiscard]] const OperatorServerStats& stats() const { return stats_; }
  [[nodiscard]] const std::string& socket_path() const { return path_; }

 private:
  class Session;
  void accept();

  std::string path_;
  Handler handler_;
  boost::asio::local::stream_protocol::acceptor acceptor_;
  std::list<std::shared_ptr<Session>> sessions_;
  OperatorServerStats stats_;
  bool bound_ = false;
};

// Client side (the `hoverlink` tool and tests): sends one request, returns the answer (a JSON
// object). Throws std::runtime_error with a sentence when the daemon cannot be reached or its
// answer is not a JSON object.
nlohmann::json operator_request(const std::string& socket_path, const nlohmann::json& request);

}  // namespace hoverlink::app
