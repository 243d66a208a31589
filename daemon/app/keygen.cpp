#include "app/keygen.hpp"

#include <fcntl.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <stdexcept>

#include "common/system.hpp"

namespace hoverlink::app {

void write_new_key_file(const std::string& path) {
  std::array<std::uint8_t, 16> key{};
  std::size_t have = 0;
  while (have < key.size()) {
    const ssize_t n = ::getrandom(key.data() + have, key.size() - have, 0);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(std::string("getrandom failed: ") + errno_text(errno));
    }
    have += static_cast<std::size_t>(n);
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string text;
  for (const auto byte : key) {
    text += kHex[byte >> 4];
    text += kHex[byte & 0xF];
  }
  text += '\n';
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC | O_NOFOLLOW, 0600);
  if (fd < 0) {
    const int error = errno;
    if (error == EEXIST) {
      throw std::runtime_error(path +
                               " exists; not overwritten (a vehicle may hold that key). "
                               "Remove it first if you really mean to replace the key.");
    }
    throw std::runtime_error("cannot create " + path + ": " + errno_text(error));
  }
  // The mode given to open() is masked by the umask; 0600 is what the daemon insists on.
  bool good = ::fchmod(fd, 0600) == 0;
  const char* data = text.data();
  std::size_t left = text.size();
  while (good && left > 0) {
    const ssize_t n = ::write(fd, data, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      good = false;
      break;
    }
    data += n;
    left -= static_cast<std::size_t>(n);
  }
  good = good && ::fsync(fd) == 0;
  const int error = errno;
  ::close(fd);
  if (!good) {
    ::unlink(path.c_str());
    throw std::runtime_error("cannot write " + path + ": " + errno_text(error));
  }
}

}  // namespace hoverlink::app
