#include "app/operator_server.hpp"

#include <sys/stat.h>

#include <filesystem>
#include <stdexcept>

#include <spdlog/spdlog.h>
#include <boost/asio/connect.hpp>
#include <boost/asio/read_until.hpp>
#include <boost/asio/streambuf.hpp>
#include <boost/asio/write.hpp>

namespace hoverlink::app {

using boost::asio::local::stream_protocol;

namespace {
// rw for owner and group (the lab's operators), nothing for others.
constexpr mode_t kSocketMode = 0660;

nlohmann::json refusal(const std::string& why) {
  return {{"ok", false}, {"error", why}};
}

// One JSON line. An error message may quote bytes of the request that are not UTF-8 (nlohmann's
// parse errors do): replaced, as dump() would otherwise throw.
std::string reply_line(const nlohmann::json& reply) {
  return reply.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}
}  // namespace

class OperatorServer::Session : public std::enable_shared_from_this<Session> {
 public:
  Session(OperatorServer& server, stream_protocol::socket socket)
      : server_(server), socket_(std::move(socket)), input_(kMaxLineBytes + 1) {}

  void start() { read(); }
  void close() {
    boost::system::error_code ignored;
    socket_.close(ignored);
  }

 private:
  void read() {
    boost::asio::async_read_until(
        socket_, input_, '\n',
        [self = shared_from_this()](const boost::system::error_code& ec, std::size_t n) {
          self->on_line(ec, n);
        });
  }

  void on_line(const boost::system::error_code& ec, std::size_t n) {
    if (ec == boost::asio::error::not_found) {  // the streambuf's bound: a line too long
      spdlog::warn("operator socket: a request longer than {} bytes; client dropped",
                   kMaxLineBytes);
      const std::string held(boost::asio::buffers_begin(input_.data()),
                             boost::asio::buffers_end(input_.data()));
      write_and_close(answer_request_line(held, server_.handler_, server_.stats_));
      return;
    }
    if (ec) {
      finish();
      return;
    }
    // n includes the '\n'.
    const std::string line(
        boost::asio::buffers_begin(input_.data()),
        boost::asio::buffers_begin(input_.data()) + static_cast<std::ptrdiff_t>(n - 1));
    input_.consume(n);
    auto reply =
        std::make_shared<std::string>(answer_request_line(line, server_.handler_, server_.stats_));
    boost::asio::async_write(
        socket_, boost::asio::buffer(*reply),
        [self = shared_from_this(), reply](const boost::system::error_code& e, std::size_t) {
          if (e) {
            self->finish();
          } else {
            self->read();
          }
        });
  }

  void write_and_close(std::string line) {
    auto reply = std::make_shared<std::string>(std::move(line));
    boost::asio::async_write(socket_, boost::asio::buffer(*reply),
                             [self = shared_from_this(), reply](const boost::system::error_code&,
                                                                std::size_t) { self->finish(); });
  }

  void finish() {
    close();
    server_.sessions_.remove(shared_from_this());
  }

  OperatorServer& server_;
  stream_protocol::socket socket_;
  boost::asio::streambuf input_;
};

OperatorServer::OperatorServer(boost::asio::io_context& io, std::string socket_path,
                               Handler handler)
    : path_(std::move(socket_path)), handler_(std::move(handler)), acceptor_(io) {}

OperatorServer::~OperatorServer() {
  stop();
}

void OperatorServer::start() {
  namespace fs = std::filesystem;
  std::error_code exists_error;
  if (fs::exists(fs::symlink_status(path_, exists_error))) {
    // A daemon that crashed leaves its socket file behind; a live one answers.
    boost::asio::io_context probe_io;
    stream_protocol::socket probe(probe_io);
    boost::system::error_code ec;
    probe.connect(stream_protocol::endpoint(path_), ec);
    if (!ec) {
      throw std::runtime_error("operator socket " + path_ +
                               " is in use by a running daemon; stop it first (or set "
                               "operator.socket to another path)");
    }
    fs::remove(path_, exists_error);
  }
  const fs::path parent = fs::path(path_).parent_path();
  if (!parent.empty() && !fs::exists(parent)) {
    throw std::runtime_error("operator socket directory " + parent.string() +
                             " does not exist; create it (the systemd unit's RuntimeDirectory "
                             "does) or set operator.socket");
  }
  const mode_t old_mask = ::umask(0777 & ~kSocketMode);  // no window with wider permissions
  boost::system::error_code ec;
  acceptor_.open(stream_protocol(), ec);
  if (!ec) acceptor_.bind(stream_protocol::endpoint(path_), ec);
  ::umask(old_mask);
  if (!ec) acceptor_.listen(boost::asio::socket_base::max_listen_connections, ec);
  if (ec) {
    throw std::runtime_error("cannot listen on operator socket " + path_ + ": " + ec.message());
  }
  ::chmod(path_.c_str(), kSocketMode);
  bound_ = true;
  spdlog::info("operator socket {} (mode 0660)", path_);
  accept();
}

void OperatorServer::stop() {
  boost::system::error_code ignored;
  acceptor_.close(ignored);
  for (auto& session : sessions_) {
    session->close();
  }
  sessions_.clear();
  if (bound_) {
    std::error_code remove_error;
    std::filesystem::remove(path_, remove_error);
    bound_ = false;
  }
}

void OperatorServer::accept() {
  acceptor_.async_accept(
      [this](const boost::system::error_code& ec, stream_protocol::socket socket) {
        if (ec) {
          return;  // closed by stop()
        }
        if (sessions_.size() >= kMaxClients) {
          ++stats_.refused_clients;
          boost::system::error_code ignored;
          const std::string busy = reply_line(refusal("too many operator clients"));
          boost::asio::write(socket, boost::asio::buffer(busy), ignored);
        } else {
          ++stats_.connections;
          auto session = std::make_shared<Session>(*this, std::move(socket));
          sessions_.push_back(session);
          session->start();
        }
        accept();
      });
}

std::string answer_request_line(std::string_view line, const OperatorHandler& handler,
                                OperatorServerStats& stats) {
  if (line.size() > kOperatorMaxLineBytes) {
    ++stats.oversize_lines;
    return reply_line(
        refusal("request longer than " + std::to_string(kOperatorMaxLineBytes) + " bytes"));
  }
  while (!line.empty() && (line.back() == '\r' || line.back() == '\n')) {
    line.remove_suffix(1);
  }
  ++stats.requests;
  nlohmann::json request;
  try {
    request = nlohmann::json::parse(line);
  } catch (const nlohmann::json::exception& e) {
    // parse_error, and also out_of_range for a number too large for a double (1e400).
    ++stats.bad_requests;
    return reply_line(refusal(std::string("not JSON: ") + e.what()));
  }
  if (!request.is_object() || !request.contains("cmd") || !request["cmd"].is_string()) {
    ++stats.bad_requests;
    return reply_line(
        refusal("a request is a JSON object with a string \"cmd\", e.g. {\"cmd\":\"status\"}"));
  }
  nlohmann::json reply;
  try {
    reply = handler(request);
    if (!reply.is_object()) {
      throw std::logic_error(std::string("the handler answered with a JSON ") + reply.type_name() +
                             ", not an object");
    }
  } catch (const std::exception& e) {
    // The handler must not throw; if it does, the operator hears of it and the daemon lives.
    spdlog::error("operator command {} failed: {}", request["cmd"].get<std::string>(), e.what());
    reply = refusal(std::string("internal error: ") + e.what());
  }
  if (request.contains("id")) {
    reply["id"] = request["id"];
  }
  return reply_line(reply);
}

nlohmann::json operator_request(const std::string& socket_path, const nlohmann::json& request) {
  boost::asio::io_context io;
  stream_protocol::socket socket(io);
  boost::system::error_code ec;
  socket.connect(stream_protocol::endpoint(socket_path), ec);
  if (ec) {
    throw std::runtime_error("cannot reach the daemon at " + socket_path + ": " + ec.message() +
                             " (is hoverlinkd running? is --socket right? are you in its group?)");
  }
  const std::string line = request.dump() + "\n";
  boost::asio::write(socket, boost::asio::buffer(line), ec);
  boost::asio::streambuf input(OperatorServer::kMaxLineBytes * 16);
  if (!ec) {
    boost::asio::read_until(socket, input, '\n', ec);
  }
  if (ec) {
    throw std::runtime_error("the daemon at " + socket_path +
                             " closed the connection: " + ec.message());
  }
  std::istream stream(&input);
  std::string reply;
  std::getline(stream, reply);
  nlohmann::json answer;
  try {
    answer = nlohmann::json::parse(reply);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error("the daemon at " + socket_path +
                             " answered with a line that is not JSON (" + e.what() + ")");
  }
  if (!answer.is_object()) {
    throw std::runtime_error("the daemon at " + socket_path + " answered with a JSON " +
                             answer.type_name() + ", not an object");
  }
  return answer;
}

}  // namespace hoverlink::app
