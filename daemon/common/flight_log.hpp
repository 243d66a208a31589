// The flight log: one CSV row per control step, with a header, plus a JSON sidecar (config,
// gains, version, start time). The daemon and the simulator's batch mode write the same format,
// so every plot and analysis script reads both.
//
// Rows are buffered and flushed to the kernel at least once per flush interval (1 s by
// default) of the log's own time axis, and at close: a crash of the process loses at most that
// much. (Power loss can lose what the kernel has not yet written; fsync() at close covers a
// clean stop.)
#pragma once

#include <cstdio>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace hoverlink {

class FlightLog {
 public:
  // Creates `csv_path` (and `csv_path` with ".json" in place of ".csv" for the sidecar).
  // Throws std::runtime_error naming the path when it cannot be created.
  FlightLog(const std::string& csv_path, std::vector<std::string> columns,
            const nlohmann::json& sidecar, double flush_interval_s = 1.0);
  FlightLog(const FlightLog&) = delete;
  FlightLog& operator=(const FlightLog&) = delete;
  ~FlightLog();

  // One row; `values` must have one value per column. `time_s` is the log's time axis (the
  // first column is expected to be that time). NaN is written as an empty field.
  void row(double time_s, std::span<const double> values);

  // Adds or replaces keys in the sidecar; written at close (e.g. the summary of the flight).
  void annotate(const std::string& key, nlohmann::json value);

  // row, flush and close throw std::runtime_error when the file cannot be written (a full
  // disk): saying what failed, never losing rows in silence. close releases the file anyway.
  void flush();
  void close();

  [[nodiscard]] const std::string& csv_path() const { return csv_path_; }
  [[nodiscard]] const std::string& sidecar_path() const { return sidecar_path_; }
  [[nodiscard]] std::size_t rows() const { return rows_; }
  [[nodiscard]] const std::vector<std::string>& columns() const { return columns_; }

  static std::string sidecar_path_for(const std::string& csv_path);

 private:
  void write_sidecar();
  // Throws std::runtime_error naming the file, the step and errno's text unless `ok`.
  void check_write(bool ok, const char* what) const;

  std::string csv_path_;
  std::string sidecar_path_;
  std::vector<std::string> columns_;
  nlohmann::json sidecar_;
  double flush_interval_s_;
  double last_flush_time_s_ = -1e300;
  std::FILE* file_ = nullptr;
  std::size_t rows_ = 0;
  std::string line_;
};

}  // namespace hoverlink
