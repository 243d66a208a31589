#include "common/flight_log.hpp"

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include <fmt/format.h>

#include "common/system.hpp"

namespace hoverlink {

void FlightLog::check_write(bool ok, const char* what) const {
  if (!ok) {
    throw std::runtime_error(
        fmt::format("cannot write flight log {} ({}): {} (is the disk full? "
                    "check recorder.directory)",
                    csv_path_, what, errno_text(errno)));
  }
}

std::string FlightLog::sidecar_path_for(const std::string& csv_path) {
  const std::string suffix = ".csv";
  if (csv_path.size() > suffix.size() &&
      csv_path.compare(csv_path.size() - suffix.size(), suffix.size(), suffix) == 0) {
    return csv_path.substr(0, csv_path.size() - suffix.size()) + ".json";
  }
  return csv_path + ".json";
}

FlightLog::FlightLog(const std::string& csv_path, std::vector<std::string> columns,
                     const nlohmann::json& sidecar, double flush_interval_s)
    : csv_path_(csv_path),
      sidecar_path_(sidecar_path_for(csv_path)),
      columns_(std::move(columns)),
      sidecar_(sidecar),
      flush_interval_s_(flush_interval_s) {
  if (columns_.empty()) {
    throw std::invalid_argument("a flight log needs at least one column");
  }
  file_ = std::fopen(csv_path_.c_str(), "w");
  if (file_ == nullptr) {
    throw std::runtime_error("cannot create flight log " + csv_path_ + ": " + errno_text(errno) +
                             " (check recorder.directory)");
  }
  std::string header;
  for (const auto& column : columns_) {
    header += (header.empty() ? "" : ",") + column;
  }
  header += '\n';
  sidecar_["columns"] = columns_;
  try {
    check_write(std::fputs(header.c_str(), file_) != EOF, "header");
    write_sidecar();  // written at once, so a crashed flight still has its config beside it
    check_write(std::fflush(file_) == 0, "header");
  } catch (...) {
    (void)std::fclose(file_);
    file_ = nullptr;
    throw;
  }
}

FlightLog::~FlightLog() {
  try {
    close();
  } catch (const std::exception&) {
    // Nothing to tell from a destructor: whoever wanted to know called close() and heard it.
  }
}

void FlightLog::row(double time_s, std::span<const double> values) {
  if (file_ == nullptr) {
    return;
  }
  if (values.size() != columns_.size()) {
    throw std::invalid_argument(
        fmt::format("flight log row has {} values for {} columns", values.size(), columns_.size()));
  }
  line_.clear();
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i != 0) {
      line_ += ',';
    }
    if (std::isfinite(values[i])) {
      // Shortest representation that reads back to the same double.
      fmt::format_to(std::back_inserter(line_), "{}", values[i]);
    }
  }
  line_ += '\n';
  check_write(std::fputs(line_.c_str(), file_) != EOF, "row");
  ++rows_;
  if (time_s - last_flush_time_s_ >= flush_interval_s_) {
    check_write(std::fflush(file_) == 0, "flush");
    last_flush_time_s_ = time_s;
  }
}

void FlightLog::annotate(const std::string& key, nlohmann::json value) {
  sidecar_[key] = std::move(value);
}

void FlightLog::flush() {
  if (file_ != nullptr) {
    check_write(std::fflush(file_) == 0, "flush");
  }
}

void FlightLog::close() {
  if (file_ == nullptr) {
    return;
  }
  // The file is released whatever fails; the first failure is the one reported.
  const char* failed = nullptr;
  int failure_errno = 0;
  auto step = [&](bool ok, const char* what) {
    if (!ok && failed == nullptr) {
      failed = what;
      failure_errno = errno;
    }
  };
  step(std::fflush(file_) == 0, "flush at close");
  // fsync: the rows are on the disk when close returns, not only in the page cache. A device
  // that cannot sync (EINVAL: a pipe, /dev/null) has nothing to lose.
  step(::fsync(::fileno(file_)) == 0 || errno == EINVAL, "fsync");
  step(std::fclose(file_) == 0, "close");
  file_ = nullptr;
  errno = failure_errno;
  check_write(failed == nullptr, failed);
  sidecar_["rows"] = rows_;
  write_sidecar();
}

void FlightLog::write_sidecar() {
  const std::string temporary = sidecar_path_ + ".tmp";
  {
    std::ofstream out(temporary);
    out << sidecar_.dump(2) << '\n';
    if (!out) {
      throw std::runtime_error("cannot write flight log sidecar " + temporary);
    }
  }
  // Atomic replace: a reader never sees half a sidecar.
  if (std::rename(temporary.c_str(), sidecar_path_.c_str()) != 0) {
    throw std::runtime_error("cannot write flight log sidecar " + sidecar_path_ + ": " +
                             errno_text(errno));
  }
}

}  // namespace hoverlink
