// Validated reading of JSON configuration (nlohmann-json).
//
// Every module parses its own section through a ConfigReader, which tracks the key path, so
// that an unknown key, a wrong type or an out-of-range value is an error that names the key
// path and says what is allowed, e.g.
//   config error at /vehicle/mass_kg: 0 is out of range; allowed: 0.05 to 50 (kg)
// Unknown keys are caught by finish(): call it after reading every key of an object.
#pragma once

#include <cstdint>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace hoverlink {

class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string path, const std::string& message)
      : std::runtime_error("config error at " + (path.empty() ? std::string("/") : path) + ": " +
                           message),
        path_(std::move(path)) {}
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// An inclusive range with the unit it is in, for the error message.
struct Range {
  double min;
  double max;
  std::string_view unit{};
};

class ConfigReader {
 public:
  ConfigReader(const nlohmann::json& object, std::string path);

  // Parses a whole file; a JSON syntax error names the file, line and column. Every error (the
  // file cannot be opened, bad syntax, a number out of range) is a ConfigError.
  static nlohmann::json load_file(const std::string& file_path);

  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] bool has(std::string_view key) const;

  // Required values. Throw ConfigError naming the key path when missing, mistyped or outside
  // the range.
  double number(std::string_view key, Range range);
  std::int64_t integer(std::string_view key, std::int64_t min, std::int64_t max);
  bool boolean(std::string_view key);
  std::string string(std::string_view key);
  // A string that must be one of `allowed`.
  std::string choice(std::string_view key, const std::vector<std::string>& allowed);
  // A fixed-length array of numbers, each in range (size 0 = any length >= 1).
  std::vector<double> numbers(std::string_view key, std::size_t size, Range range);

  // Optional values: the default when the key is absent; still validated when present.
  double number_or(std::string_view key, double fallback, Range range);
  std::int64_t integer_or(std::string_view key, std::int64_t fallback, std::int64_t min,
                          std::int64_t max);
  bool boolean_or(std::string_view key, bool fallback);
  std::string string_or(std::string_view key, std::string fallback);
  std::string choice_or(std::string_view key, std::string fallback,
                        const std::vector<std::string>& allowed);
  std::vector<double> numbers_or(std::string_view key, std::vector<double> fallback,
                                 std::size_t size, Range range);

  // A nested object (required, or optional: an absent object reads as {}).
  ConfigReader child(std::string_view key);
  ConfigReader child_or_empty(std::string_view key);
  // An array of objects.
  std::vector<ConfigReader> children(std::string_view key);
  // The raw JSON of a key, marked as read (for sections handed on verbatim).
  const nlohmann::json& raw(std::string_view key);

  // Fails on the first key of this object that was never read: a misspelt key must not be
  // silently ignored in a flight configuration.
  void finish() const;

  // An error at this object's path or at one of its keys.
  [[nodiscard]] ConfigError error(const std::string& message) const;
  [[nodiscard]] ConfigError error_at(std::string_view key, const std::string& message) const;

 private:
  const nlohmann::json& require(std::string_view key);
  [[nodiscard]] std::string key_path(std::string_view key) const;
  double checked_number(std::string_view key, const nlohmann::json& value, Range range) const;

  const nlohmann::json* object_;
  std::string path_;
  std::set<std::string, std::less<>> read_;
  // Every key asked for, present or not: what finish() names as allowed. Mutable because
  // has() is a question about a key too.
  mutable std::set<std::string, std::less<>> asked_;
};

}  // namespace hoverlink
