#include "common/config_reader.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <ios>
#include <sstream>

namespace hoverlink {
namespace {

std::string describe(const nlohmann::json& value) {
  std::string text = value.dump();
  constexpr std::size_t kMaxShown = 60;
  if (text.size() > kMaxShown) {
    text = text.substr(0, kMaxShown) + "...";
  }
  return text;
}

std::string format_number(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

std::string allowed_range(Range range) {
  std::string text = format_number(range.min) + " to " + format_number(range.max);
  if (!range.unit.empty()) {
    text += " (" + std::string(range.unit) + ")";
  }
  return text;
}

}  // namespace

ConfigReader::ConfigReader(const nlohmann::json& object, std::string path)
    : object_(&object), path_(std::move(path)) {
  if (!object_->is_object()) {
    throw ConfigError(path_, "expected an object, found " + describe(*object_));
  }
}

nlohmann::json ConfigReader::load_file(const std::string& file_path) {
  std::error_code ec;
  const auto status = std::filesystem::status(file_path, ec);  // through symbolic links
  if (std::filesystem::is_directory(status)) {
    throw ConfigError("", "'" + file_path + "' is a directory, not a config file");
  }
  // A FIFO or a device would block start-up in the read, or never end; a missing file is said
  // below, when it cannot be opened.
  if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status)) {
    throw ConfigError("", "'" + file_path +
                              "' is not a regular file (a FIFO, socket or device): give a config "
                              "file");
  }
  std::ifstream in(file_path);
  if (!in) {
    throw ConfigError("", "cannot open config file '" + file_path + "'");
  }
  try {
    return nlohmann::json::parse(in, nullptr, true, /*ignore_comments=*/false);
  } catch (const std::ios_base::failure& e) {
    // libstdc++'s filebuf throws on a read error (EISDIR, EIO) instead of reporting EOF.
    throw ConfigError("", "cannot read config file '" + file_path + "': " + e.what());
  } catch (const nlohmann::json::parse_error& e) {
    // nlohmann reports the byte offset; turn it into a line and column for people.
    std::ifstream again(file_path);
    std::size_t line = 1;
    std::size_t column = 1;
    for (std::size_t i = 0; i + 1 < e.byte && again; ++i) {
      const int c = again.get();
      if (c == '\n') {
        ++line;
        column = 1;
      } else {
        ++column;
      }
    }
    throw ConfigError("", "'" + file_path + "' line " + std::to_string(line) + " column " +
                              std::to_string(column) + ": JSON syntax error: " + e.what());
  } catch (const nlohmann::json::exception& e) {
    // Valid syntax the parser still refuses: a number too large for a double (1e400) is an
    // out_of_range error, which names the number but not where it is.
    throw ConfigError("", "'" + file_path + "': " + e.what());
  }
}

bool ConfigReader::has(std::string_view key) const {
  asked_.emplace(key);
  return object_->contains(key);
}

std::string ConfigReader::key_path(std::string_view key) const {
  return path_ + "/" + std::string(key);
}

ConfigError ConfigReader::error(const std::string& message) const {
  return {path_, message};
}

ConfigError ConfigReader::error_at(std::string_view key, const std::string& message) const {
  return {key_path(key), message};
}

const nlohmann::json& ConfigReader::require(std::string_view key) {
  asked_.emplace(key);
  const auto it = object_->find(key);
  if (it == object_->end()) {
    throw error_at(key, "required key is missing");
  }
  read_.emplace(key);
  return *it;
}

double ConfigReader::checked_number(std::string_view key, const nlohmann::json& value,
                                    Range range) const {
  if (!value.is_number()) {
    throw error_at(key, "expected a number, found " + describe(value));
  }
  const double number = value.get<double>();
  if (!std::isfinite(number) || number < range.min || number > range.max) {
    throw error_at(key, describe(value) + " is out of range; allowed: " + allowed_range(range));
  }
  return number;
}

double ConfigReader::number(std::string_view key, Range range) {
  return checked_number(key, require(key), range);
}

std::int64_t ConfigReader::integer(std::string_view key, std::int64_t min, std::int64_t max) {
  const auto& value = require(key);
  if (!value.is_number_integer()) {
    throw error_at(key, "expected an integer, found " + describe(value));
  }
  const auto number = value.get<std::int64_t>();
  if (number < min || number > max) {
    throw error_at(key, describe(value) + " is out of range; allowed: " + std::to_string(min) +
                            " to " + std::to_string(max));
  }
  return number;
}

bool ConfigReader::boolean(std::string_view key) {
  const auto& value = require(key);
  if (!value.is_boolean()) {
    throw error_at(key, "expected true or false, found " + describe(value));
  }
  return value.get<bool>();
}

std::string ConfigReader::string(std::string_view key) {
  const auto& value = require(key);
  if (!value.is_string()) {
    throw error_at(key, "expected a string, found " + describe(value));
  }
  std::string text = value.get<std::string>();
  // The strings become paths, device and interface names: a NUL (\u0000 in JSON) would cut
  // them short at the system call, so that another file than the one written is opened.
  if (text.find('\0') != std::string::npos) {
    throw error_at(key, "contains a NUL character (\\u0000), which no path or name may hold");
  }
  return text;
}

std::string ConfigReader::choice(std::string_view key, const std::vector<std::string>& allowed) {
  std::string value = string(key);
  for (const auto& option : allowed) {
    if (value == option) {
      return value;
    }
  }
  std::string options;
  for (const auto& option : allowed) {
    options += (options.empty() ? "\"" : ", \"") + option + "\"";
  }
  throw error_at(key, "\"" + value + "\" is not allowed; allowed: " + options);
}

std::vector<double> ConfigReader::numbers(std::string_view key, std::size_t size, Range range) {
  const auto& value = require(key);
  if (!value.is_array() || value.empty() || (size != 0 && value.size() != size)) {
    throw error_at(key, "expected an array of " +
                            (size != 0 ? std::to_string(size) : std::string("one or more")) +
                            " numbers, found " + describe(value));
  }
  std::vector<double> result;
  result.reserve(value.size());
  for (std::size_t i = 0; i < value.size(); ++i) {
    result.push_back(checked_number(std::string(key) + "/" + std::to_string(i), value[i], range));
  }
  return result;
}

double ConfigReader::number_or(std::string_view key, double fallback, Range range) {
  return has(key) ? number(key, range) : fallback;
}

std::int64_t ConfigReader::integer_or(std::string_view key, std::int64_t fallback, std::int64_t min,
                                      std::int64_t max) {
  return has(key) ? integer(key, min, max) : fallback;
}

bool ConfigReader::boolean_or(std::string_view key, bool fallback) {
  return has(key) ? boolean(key) : fallback;
}

std::string ConfigReader::string_or(std::string_view key, std::string fallback) {
  return has(key) ? string(key) : std::move(fallback);
}

std::string ConfigReader::choice_or(std::string_view key, std::string fallback,
                                    const std::vector<std::string>& allowed) {
  return has(key) ? choice(key, allowed) : std::move(fallback);
}

std::vector<double> ConfigReader::numbers_or(std::string_view key, std::vector<double> fallback,
                                             std::size_t size, Range range) {
  return has(key) ? numbers(key, size, range) : std::move(fallback);
}

ConfigReader ConfigReader::child(std::string_view key) {
  return {require(key), key_path(key)};
}

ConfigReader ConfigReader::child_or_empty(std::string_view key) {
  static const nlohmann::json kEmpty = nlohmann::json::object();
  if (!has(key)) {
    return {kEmpty, key_path(key)};
  }
  return child(key);
}

std::vector<ConfigReader> ConfigReader::children(std::string_view key) {
  const auto& value = require(key);
  if (!value.is_array()) {
    throw error_at(key, "expected an array of objects, found " + describe(value));
  }
  std::vector<ConfigReader> result;
  result.reserve(value.size());
  for (std::size_t i = 0; i < value.size(); ++i) {
    result.emplace_back(value[i], key_path(key) + "/" + std::to_string(i));
  }
  return result;
}

const nlohmann::json& ConfigReader::raw(std::string_view key) {
  return require(key);
}

void ConfigReader::finish() const {
  for (const auto& [key, value] : object_->items()) {
    if (!read_.contains(key)) {
      std::string allowed;
      for (const auto& name : asked_) {
        allowed += (allowed.empty() ? "" : ", ") + name;
      }
      throw error_at(key,
                     "unknown key" + (allowed.empty() ? std::string(" (this object takes no keys)")
                                                      : "; allowed here: " + allowed));
    }
  }
}

}  // namespace hoverlink
