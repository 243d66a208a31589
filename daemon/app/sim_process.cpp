#include "app/sim_process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <thread>

#include <spdlog/spdlog.h>
#include <boost/asio/read_until.hpp>

#include "common/system.hpp"

namespace hoverlink::app {
namespace {

namespace fs = std::filesystem;

std::string describe_status(int status) {
  if (WIFEXITED(status)) {
    return "exited with status " + std::to_string(WEXITSTATUS(status));
  }
  if (WIFSIGNALED(status)) {
    return "killed by " + signal_name(WTERMSIG(status));
  }
  return "stopped";
}

}  // namespace

std::optional<SimReady> parse_ready_line(const std::string& line) {
  std::istringstream in(line);
  std::string word;
  if (!(in >> word) || word != "ready") {
    return std::nullopt;
  }
  SimReady ready;
  ready.line = line;
  while (in >> word) {
    const auto eq = word.find('=');
    if (eq == std::string::npos) {
      continue;
    }
    const std::string key = word.substr(0, eq);
    const std::string value = word.substr(eq + 1);
    if (key == "pty") {
      ready.pty = value;
    } else if (key == "natnet") {
      const auto colon = value.rfind(':');
      if (colon == std::string::npos) {
        return std::nullopt;
      }
      ready.natnet_host = value.substr(0, colon);
      // The whole rest is the port: "1510x", "+1510" or " 1510" are not what the simulator
      // prints.
      const char* first = value.data() + colon + 1;
      const char* last = value.data() + value.size();
      unsigned port = 0;
      const auto [end, ec] = std::from_chars(first, last, port);
      if (ec != std::errc{} || end != last || port == 0 || port > 65535) {
        return std::nullopt;
      }
      ready.natnet_port = static_cast<std::uint16_t>(port);
    }
  }
  if (ready.pty.empty() || ready.natnet_host.empty() || ready.natnet_port == 0) {
    return std::nullopt;
  }
  return ready;
}

std::string find_sim_program() {
  if (auto env = environment_variable("HOVERLINK_SIM")) {
    return *env;
  }
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path dir = self.parent_path();
    for (const fs::path& candidate :
         {dir / "hoverlink-sim", dir.parent_path() / "sim" / "hoverlink-sim"}) {
      if (::access(candidate.c_str(), X_OK) == 0) {
        return candidate.string();
      }
    }
  }
  return "hoverlink-sim";
}

SimProcess::SimProcess(boost::asio::io_context& io, std::string program,
                       std::vector<std::string> args)
    : io_(io), program_(std::move(program)), args_(std::move(args)) {}

SimProcess::~SimProcess() {
  if (pid_ > 0) {
    stop();
  }
  if (output_) {
    stop_forwarding();
  } else if (stdout_fd_ >= 0) {
    ::close(stdout_fd_);
  }
}

SimReady SimProcess::start(std::chrono::milliseconds timeout) {
  int pipe_fds[2];
  if (::pipe2(pipe_fds, O_CLOEXEC) != 0) {
    throw std::runtime_error(std::string("cannot create a pipe: ") + errno_text(errno));
  }
  std::vector<std::string> argv_strings{program_};
  argv_strings.insert(argv_strings.end(), args_.begin(), args_.end());
  std::vector<char*> argv;
  argv.reserve(argv_strings.size() + 1);
  for (auto& a : argv_strings) {
    argv.push_back(a.data());
  }
  argv.push_back(nullptr);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(pipe_fds[0]);
    ::close(pipe_fds[1]);
    throw std::runtime_error(std::string("cannot fork: ") + errno_text(errno));
  }
  if (pid == 0) {
    // Child: only async-signal-safe calls until exec.
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) {
      ::_exit(127);
    }
    ::dup2(pipe_fds[1], STDOUT_FILENO);
    const int null_fd = ::open("/dev/null", O_RDONLY);
    if (null_fd >= 0) {
      ::dup2(null_fd, STDIN_FILENO);
    }
    ::execvp(argv[0], argv.data());
    const char message[] = "hoverlinkd: cannot execute the simulator\n";
    [[maybe_unused]] const auto n = ::write(STDERR_FILENO, message, sizeof message - 1);
    ::_exit(127);
  }
  ::close(pipe_fds[1]);
  pid_ = pid;
  stdout_fd_ = pipe_fds[0];
  spdlog::info("simulator: started {} (pid {}), waiting up to {} ms for its ready line", program_,
               pid_, timeout.count());

  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const auto newline = pending_.find('\n');
    if (newline != std::string::npos) {
      const std::string line = pending_.substr(0, newline);
      pending_.erase(0, newline + 1);
      if (auto ready = parse_ready_line(line)) {
        spdlog::info("simulator: {}", line);
        return *ready;
      }
      spdlog::info("simulator: {}", line);
      continue;
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      stop();
      throw std::runtime_error("the simulator (" + program_ + ") printed no ready line within " +
                               std::to_string(timeout.count()) + " ms");
    }
    pollfd pfd{stdout_fd_, POLLIN, 0};
    const int r = ::poll(&pfd, 1, static_cast<int>(left.count()));
    if (r < 0 && errno != EINTR) {
      throw std::runtime_error(std::string("poll: ") + errno_text(errno));
    }
    if (r <= 0) {
      continue;
    }
    char chunk[512];
    const ssize_t n = ::read(stdout_fd_, chunk, sizeof chunk);
    if (n > 0) {
      pending_.append(chunk, static_cast<std::size_t>(n));
      continue;
    }
    if (n < 0 && errno == EINTR) {
      continue;
    }
    // EOF: the child closed its stdout (it exited, or is about to).
    int status = 0;
    const bool reaped = reap(true, status);
    throw std::runtime_error("the simulator (" + program_ + ") " +
                             (reaped ? describe_status(status) : std::string("closed its output")) +
                             " before it was ready" +
                             (reaped && WIFEXITED(status) && WEXITSTATUS(status) == 127
                                  ? " (not found? set HOVERLINK_SIM or build hoverlink-sim)"
                                  : ""));
  }
}

void SimProcess::forward_output(std::function<void(int status)> on_exit) {
  on_exit_ = std::move(on_exit);
  output_ = std::make_unique<boost::asio::posix::stream_descriptor>(io_, stdout_fd_);
  stdout_fd_ = -1;
  if (!pending_.empty()) {
    std::ostream out(&buffer_);
    out << pending_;
    pending_.clear();
  }
  read_line();
}

void SimProcess::stop_forwarding() {
  on_exit_ = nullptr;
  if (output_) {
    boost::system::error_code ignored;
    output_->cancel(ignored);
    output_->close(ignored);  // kept until destruction: the aborted read still refers to it
  }
}

void SimProcess::read_line() {
  boost::asio::async_read_until(
      *output_, buffer_, '\n', [this](const boost::system::error_code& ec, std::size_t n) {
        if (ec) {
          if (ec == boost::asio::error::operation_aborted) {
            return;
          }
          int status = 0;
          if (pid_ > 0 && reap(true, status)) {
            spdlog::log(WIFEXITED(status) && WEXITSTATUS(status) == 0 ? spdlog::level::info
                                                                      : spdlog::level::err,
                        "simulator: {}", describe_status(status));
            if (on_exit_) {
              on_exit_(status);
            }
          }
          return;
        }
        std::istream in(&buffer_);
        std::string line;
        std::getline(in, line);
        (void)n;
        spdlog::info("simulator: {}", line);
        read_line();
      });
}

bool SimProcess::reap(bool block, int& status) {
  if (pid_ <= 0) {
    return false;
  }
  for (;;) {
    const pid_t r = ::waitpid(pid_, &status, block ? 0 : WNOHANG);
    if (r == pid_) {
      pid_ = -1;
      return true;
    }
    if (r < 0 && errno == EINTR) {
      continue;
    }
    return false;
  }
}

int SimProcess::stop(std::chrono::milliseconds grace) {
  if (pid_ <= 0) {
    return -1;
  }
  const pid_t pid = pid_;
  ::kill(pid, SIGTERM);
  const auto deadline = std::chrono::steady_clock::now() + grace;
  int status = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (reap(false, status)) {
      spdlog::info("simulator: stopped ({})", describe_status(status));
      return status;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  spdlog::warn("simulator: did not stop within {} ms of SIGTERM; killing it", grace.count());
  ::kill(pid, SIGKILL);
  reap(true, status);
  return status;
}

}  // namespace hoverlink::app
