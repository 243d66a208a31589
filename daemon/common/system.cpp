#include "common/system.hpp"

#include <fcntl.h>
#include <stdlib.h>  // posix_openpt, grantpt, unlockpt, ptsname_r (POSIX / glibc, not in <cstdlib>)
#include <unistd.h>

#include <array>
#include <cerrno>
#include <stdexcept>

namespace hoverlink {

PtyMaster open_pty_master(int flags) {
  PtyMaster pty;
  pty.fd = ::posix_openpt(flags);
  if (pty.fd < 0) {
    throw std::runtime_error("cannot create a pseudo-terminal: posix_openpt: " + errno_text(errno));
  }
  std::array<char, 128> name{};  // "/dev/pts/N"
  const char* step = nullptr;
  if (::grantpt(pty.fd) != 0) {
    step = "grantpt";
  } else if (::unlockpt(pty.fd) != 0) {
    step = "unlockpt";
  } else if (const int error = ::ptsname_r(pty.fd, name.data(), name.size()); error != 0) {
    if (error > 0) {
      errno = error;  // glibc returns the error number
    }
    step = "ptsname_r";
  }
  if (step != nullptr) {
    const int error = errno;
    ::close(pty.fd);
    throw std::runtime_error(std::string("cannot create a pseudo-terminal: ") + step + ": " +
                             errno_text(error));
  }
  pty.slave_path = name.data();
  return pty;
}

}  // namespace hoverlink
