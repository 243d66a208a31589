// Thread-safe stand-ins for the C library calls that share process-wide state: the text of an
// errno value, a signal's name, an environment variable, a pseudo-terminal's name. The daemon
// itself runs one event loop, but the benchmark rig and the tests run its code in-process beside
// threads of their own (a fake lab, a Motive emulator, a pty relay), and std::strerror,
// ::strsignal and ::ptsname return a buffer shared by every thread (clang-tidy's
// concurrency-mt-unsafe).
#pragma once

#include <string.h>  // sigabbrev_np (glibc 2.32+, Debian 12 has 2.36)

#include <cstdlib>
#include <optional>
#include <string>
#include <system_error>

namespace hoverlink {

// "No such file or directory" for ENOENT: std::generic_category() formats it into its own string.
inline std::string errno_text(int error) {
  return std::generic_category().message(error);
}

// "SIGTERM" for 15; "signal 99" for a number without a name.
inline std::string signal_name(int signal) {
  const char* abbrev = ::sigabbrev_np(signal);
  return abbrev != nullptr ? std::string("SIG") + abbrev : "signal " + std::to_string(signal);
}

// The variable's value, or nothing when it is unset or empty. hoverlink never calls setenv or
// putenv, and reads the environment at start-up, so getenv's race with them cannot happen here.
inline std::optional<std::string> environment_variable(const char* name) {
  const char* value = std::getenv(name);  // NOLINT(concurrency-mt-unsafe): see above
  if (value == nullptr || *value == '\0') {
    return std::nullopt;
  }
  return std::string(value);
}

// The master side of a new pseudo-terminal and the path of its slave.
struct PtyMaster {
  int fd = -1;
  std::string slave_path;
};

// posix_openpt(flags) (e.g. O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC), grantpt, unlockpt and
// ptsname_r. Throws std::runtime_error naming the step that failed and why (the master closed).
PtyMaster open_pty_master(int flags);

}  // namespace hoverlink
