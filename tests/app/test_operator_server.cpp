#include "app/operator_server.hpp"

#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <thread>

#include <gtest/gtest.h>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/read_until.hpp>
#include <boost/asio/streambuf.hpp>
#include <boost/asio/write.hpp>

namespace hoverlink::app {
namespace {

// Runs a server on its own io_context thread, as the daemon does, with a handler that echoes.
class ServerFixture : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = std::filesystem::path(::testing::TempDir()) /
            ("hoverlink-op-" + std::to_string(::getpid()) + ".sock");
    std::filesystem::remove(path_);
  }
  void TearDown() override {
    stop();
    std::filesystem::remove(path_);
  }
  void start() {
    server_ = std::make_unique<OperatorServer>(io_, path_.string(), [this](const auto& request) {
      ++handled_;
      if (request["cmd"] == "boom") {
        throw std::runtime_error("handler exploded");
      }
      return nlohmann::json{{"ok", true}, {"echo", request["cmd"]}};
    });
    server_->start();
    thread_ = std::thread([this] { io_.run(); });
  }
  void stop() {
    if (thread_.joinable()) {
      boost::asio::post(io_, [this] { server_->stop(); });
      work_.reset();
      thread_.join();
    }
  }

  std::filesystem::path path_;
  boost::asio::io_context io_;
  boost::asio::executor_work_guard<boost::asio::io_context::executor_type> work_{
      io_.get_executor()};
  std::unique_ptr<OperatorServer> server_;
  std::thread thread_;
  std::atomic<int> handled_{0};
};

TEST_F(ServerFixture, AnswersRequestsAndEchoesTheId) {
  start();
  const auto reply = operator_request(path_.string(), {{"cmd", "status"}, {"id", 7}});
  EXPECT_EQ(reply["ok"], true);
  EXPECT_EQ(reply["echo"], "status");
  EXPECT_EQ(reply["id"], 7);
  EXPECT_EQ(handled_.load(), 1);
}

TEST_F(ServerFixture, SocketIsNotOpenToOthers) {
  start();
  struct stat info {};
  ASSERT_EQ(::stat(path_.c_str(), &info), 0);
  EXPECT_TRUE(S_ISSOCK(info.st_mode));
  EXPECT_EQ(info.st_mode & 0777, 0660U);
}

TEST_F(ServerFixture, MalformedRequestsAreRefusedWithAReasonAndCounted) {
  start();
  // Raw lines, not through operator_request, to send what a broken client would.
  boost::asio::io_context io;
  boost::asio::local::stream_protocol::socket socket(io);
  socket.connect(boost::asio::local::stream_protocol::endpoint(path_.string()));
  auto ask = [&](const std::string& line) {
    boost::asio::write(socket, boost::asio::buffer(line + "\n"));
    boost::asio::streambuf input;
    boost::asio::read_until(socket, input, '\n');
    std::istream in(&input);
    std::string reply;
    std::getline(in, reply);
    return nlohmann::json::parse(reply);
  };
  auto not_json = ask("arm please");
  EXPECT_EQ(not_json["ok"], false);
  EXPECT_NE(not_json["error"].get<std::string>().find("not JSON"), std::string::npos);
  auto no_cmd = ask(R"({"command":"arm"})");
  EXPECT_EQ(no_cmd["ok"], false);
  auto thrown = ask(R"({"cmd":"boom"})");
  EXPECT_EQ(thrown["ok"], false);
  EXPECT_NE(thrown["error"].get<std::string>().find("handler exploded"), std::string::npos);
  // Both threw out of the io_context's thread before (fuzz_operator_request): the parse error
  // quotes the byte 0xFF, which the reply's dump() refused; 1e400 is nlohmann's out_of_range,
  // not a parse_error.
  auto not_utf8 = ask("{\"cmd\":\"\xff\"}");
  EXPECT_EQ(not_utf8["ok"], false);
  EXPECT_NE(not_utf8["error"].get<std::string>().find("not JSON"), std::string::npos);
  auto huge = ask(R"({"cmd":"goto","x":1e400,"y":0,"z":0})");
  EXPECT_EQ(huge["ok"], false);
  EXPECT_NE(huge["error"].get<std::string>().find("1e400"), std::string::npos);
  auto fine = ask(R"({"cmd":"status"})");  // the session survived all of the above
  EXPECT_EQ(fine["ok"], true);
  stop();
  EXPECT_EQ(server_->stats().bad_requests, 4U);
  EXPECT_EQ(server_->stats().requests, 6U);
}

// The socket-free core, as the session and fuzz_operator_request use it.
TEST(OperatorRequestLine, EveryLineGetsOneJsonLineAndIsCounted) {
  OperatorServerStats stats;
  const OperatorHandler handler = [](const nlohmann::json& request) -> nlohmann::json {
    if (request["cmd"] == "array") {
      return nlohmann::json::array();  // breaks the handler's contract
    }
    return {{"ok", true}, {"message", request["cmd"]}};
  };
  auto reply = [&](std::string_view line) {
    const std::string text = answer_request_line(line, handler, stats);
    EXPECT_EQ(text.find('\n'), text.size() - 1) << text;
    return nlohmann::json::parse(text);
  };
  EXPECT_EQ(reply(R"({"cmd":"arm","id":"a"})"),
            (nlohmann::json{{"ok", true}, {"message", "arm"}, {"id", "a"}}));
  EXPECT_EQ(reply("{\"cmd\":\"status\"}\r")["ok"], true);
  EXPECT_EQ(stats.requests, 2U);
  EXPECT_EQ(stats.bad_requests, 0U);
  const auto invalid = reply("{\"cmd\":\"\xc3\"}");  // a truncated UTF-8 sequence
  EXPECT_EQ(invalid["ok"], false);
  EXPECT_EQ(reply(R"({"cmd":"x","n":-1e999})")["ok"], false);
  EXPECT_EQ(stats.bad_requests, 2U);
  const auto broken = reply(R"({"cmd":"array"})");
  EXPECT_EQ(broken["ok"], false);
  EXPECT_NE(broken["error"].get<std::string>().find("internal error"), std::string::npos);
  EXPECT_EQ(stats.requests, 5U);
  EXPECT_EQ(stats.bad_requests, 2U);  // a well-formed request the handler got wrong
  const std::string oversize(kOperatorMaxLineBytes + 1, '{');
  EXPECT_EQ(reply(oversize)["ok"], false);
  EXPECT_EQ(stats.oversize_lines, 1U);
  EXPECT_EQ(stats.requests, 5U);
}

TEST_F(ServerFixture, OversizeLineDropsTheClientButNotTheServer) {
  start();
  boost::asio::io_context io;
  boost::asio::local::stream_protocol::socket socket(io);
  socket.connect(boost::asio::local::stream_protocol::endpoint(path_.string()));
  const std::string huge(OperatorServer::kMaxLineBytes * 2, 'x');
  boost::system::error_code ec;
  boost::asio::write(socket, boost::asio::buffer(huge), ec);
  boost::asio::streambuf input;
  boost::asio::read_until(socket, input, '\n', ec);
  std::istream in(&input);
  std::string reply;
  std::getline(in, reply);
  EXPECT_EQ(nlohmann::json::parse(reply)["ok"], false);
  EXPECT_EQ(operator_request(path_.string(), {{"cmd", "status"}})["ok"], true);
  stop();
  EXPECT_EQ(server_->stats().oversize_lines, 1U);
}

TEST_F(ServerFixture, StaleSocketFileIsReplaced) {
  {  // a socket file left by a crashed daemon: bound, then abandoned
    const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    (void)path_.string().copy(address.sun_path, sizeof address.sun_path - 1);
    ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
    ::close(fd);
  }
  ASSERT_TRUE(std::filesystem::exists(path_));
  start();
  EXPECT_EQ(operator_request(path_.string(), {{"cmd", "status"}})["ok"], true);
}

TEST_F(ServerFixture, LiveSocketOfAnotherDaemonIsAnError) {
  start();
  boost::asio::io_context other_io;
  OperatorServer other(other_io, path_.string(), [](const auto&) { return nlohmann::json{}; });
  try {
    other.start();
    FAIL() << "a second daemon took over a live socket";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("in use by a running daemon"), std::string::npos);
  }
  EXPECT_EQ(operator_request(path_.string(), {{"cmd", "status"}})["ok"], true);
}

TEST(OperatorClient, UnreachableDaemonSaysWhatToCheck) {
  try {
    operator_request("/nonexistent/hoverlink.sock", {{"cmd", "status"}});
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("is hoverlinkd running"), std::string::npos);
  }
}

}  // namespace
}  // namespace hoverlink::app
