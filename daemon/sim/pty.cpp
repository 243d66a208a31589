#include "sim/pty.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "common/system.hpp"

namespace hoverlink::sim {
namespace {

std::runtime_error failure(const std::string& what) {
  return std::runtime_error("pseudo-terminal: " + what + ": " + errno_text(errno));
}

}  // namespace

PseudoTerminal::PseudoTerminal(std::string link_path) : link_path_(std::move(link_path)) {
  auto pty = open_pty_master(O_RDWR | O_NOCTTY);
  master_ = pty.fd;
  slave_path_ = std::move(pty.slave_path);
  slave_ = ::open(slave_path_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
  if (slave_ < 0) {
    const auto e = failure("open " + slave_path_);
    ::close(master_);
    throw e;
  }
  termios tio{};
  if (::tcgetattr(slave_, &tio) == 0) {
    ::cfmakeraw(&tio);
    ::cfsetispeed(&tio, B38400);
    ::cfsetospeed(&tio, B38400);
    tio.c_cflag |= CLOCAL | CREAD;
    ::tcsetattr(slave_, TCSANOW, &tio);
  }
  termios mtio{};
  if (::tcgetattr(master_, &mtio) == 0) {  // no echo or translation on the master side either
    ::cfmakeraw(&mtio);
    ::tcsetattr(master_, TCSANOW, &mtio);
  }
  const int flags = ::fcntl(master_, F_GETFL);
  ::fcntl(master_, F_SETFL, flags | O_NONBLOCK);

  namespace fs = std::filesystem;
  const fs::path link(link_path_);
  std::error_code ec;
  if (link.has_parent_path()) {
    fs::create_directories(link.parent_path(), ec);
  }
  const auto status = fs::symlink_status(link, ec);
  if (fs::exists(status) || fs::is_symlink(status)) {
    if (!fs::is_symlink(status)) {
      ::close(slave_);
      ::close(master_);
      throw std::runtime_error("pseudo-terminal: " + link_path_ +
                               " exists and is not a symlink: remove it or choose another "
                               "loopback.pty_link");
    }
    fs::remove(link, ec);
  }
  fs::create_symlink(slave_path_, link, ec);
  if (ec) {
    ::close(slave_);
    ::close(master_);
    throw std::runtime_error("pseudo-terminal: cannot create the symlink " + link_path_ + " -> " +
                             slave_path_ + ": " + ec.message());
  }
}

int PseudoTerminal::release_master() {
  const int fd = master_;
  master_ = -1;
  return fd;
}

void PseudoTerminal::unpublish() {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!link_path_.empty() && fs::is_symlink(fs::symlink_status(link_path_, ec)) &&
      fs::read_symlink(link_path_, ec) == fs::path(slave_path_)) {
    fs::remove(link_path_, ec);
  }
}

PseudoTerminal::~PseudoTerminal() {
  unpublish();
  if (slave_ >= 0) {
    ::close(slave_);
  }
  if (master_ >= 0) {
    ::close(master_);
  }
}

}  // namespace hoverlink::sim
