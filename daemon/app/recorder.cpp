#include "app/recorder.hpp"

#include <sys/stat.h>

#include <chrono>
#include <ctime>
#include <filesystem>
#include <stdexcept>

#include <spdlog/spdlog.h>

namespace hoverlink::app {
namespace {

namespace fs = std::filesystem;

std::string utc_format(const char* format) {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  ::gmtime_r(&now, &tm);
  char buffer[64];
  const std::size_t length = std::strftime(buffer, sizeof buffer, format, &tm);  // 0: too long
  return {buffer, length};
}

void point_latest(const fs::path& directory, const std::string& name, const fs::path& target) {
  const fs::path link = directory / name;
  std::error_code ec;
  fs::remove(link, ec);
  fs::create_symlink(target.filename(), link, ec);
  if (ec) {
    spdlog::debug("recorder: cannot update {}: {}", link.string(), ec.message());
  }
}

}  // namespace

std::string Recorder::utc_stamp_compact() {
  return utc_format("%Y%m%dT%H%M%SZ");
}
std::string Recorder::utc_stamp_iso() {
  return utc_format("%Y-%m-%dT%H:%M:%SZ");
}

Recorder::Recorder(const RecorderConfig& config, const std::vector<std::string>& columns,
                   nlohmann::json sidecar) {
  const fs::path directory(config.directory);
  std::error_code ec;
  if (!fs::is_directory(directory, ec)) {
    fs::create_directories(directory, ec);
    if (ec) {
      throw std::runtime_error("cannot create the flight log directory " + directory.string() +
                               ": " + ec.message() + " (check recorder.directory)");
    }
    ::chmod(directory.c_str(), 0750);
  }
  const std::string stamp = utc_stamp_compact();
  fs::path csv = directory / (config.prefix + "-" + stamp + ".csv");
  for (int n = 1; fs::exists(csv, ec) && n < 1000; ++n) {
    csv = directory / (config.prefix + "-" + stamp + "-" + std::to_string(n) + ".csv");
  }
  sidecar["start_time_utc"] = utc_stamp_iso();
  log_ = std::make_unique<FlightLog>(csv.string(), columns, sidecar, config.flush_interval_s);
  point_latest(directory, "latest.csv", csv);
  point_latest(directory, "latest.json", FlightLog::sidecar_path_for(csv.string()));
}

}  // namespace hoverlink::app
