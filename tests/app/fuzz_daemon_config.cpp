// libFuzzer target: the daemon's whole configuration, as `hoverlinkd run` and `check-config`
// read it: load_config_document (the file, its includes resolved and deep-merged) and
// parse_daemon_config (every section, parsed by the module that owns it: vehicle, control,
// estimation, onboard, safety, link with its key file rules, mocap, operator, recorder,
// logging). The contract checked:
//  - loading and parsing either give a config or throw ConfigError with a message; nothing
//    else is thrown, nothing crashes, reads out of bounds or hangs (ASan, UBSan, libFuzzer's
//    timeout);
//  - a loaded document is one merged object without "include"; merging it onto itself changes
//    nothing; a config that parses has what later stages rely on (positive mass and period, a
//    serial device, a socket path that fits sun_path);
//  - what the daemon derives from a parsed config without the controller design (the thrust
//    curve, the hover PWM, the onboard parameter set with a fixed yaw design) gives a value or
//    throws a std::exception with a message. (GroundCore's DARE designs are left out: about
//    0.15 s of CPU per config at -O2 and 10 s under the sanitizers; tests/control covers them.)
//
// Input: byte 0 bit 0 selects the mode (the other bits are ignored), the rest is the text.
//  - clear: the text is one JSON document given to parse_daemon_config directly ("include" is
//    then only a key that is read and ignored, as the parser documents).
//  - set: the text is up to four files split at NUL bytes (NUL cannot occur in JSON):
//    main.json, a.json, b.json, c.json, written into a private temporary directory that also
//    holds the shipped vehicle.json and control.json, three key files (link.key valid and
//    0600, open.key 0644, bad.key 0600 but not 32 hex digits) and a directory sub/ (0700).
//    main.json is loaded, so includes between the files (cycles, diamonds, depth) and of the
//    shipped files are resolved for real. An include naming anything outside the directory (a
//    '/' or a NUL in the name) makes the input uninteresting: the fuzzer must not read the
//    machine's files.
// "link.key_file" is always pointed into the directory (its last path component is kept), so
// the key file rules run against files whose mode and contents are known.
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <spdlog/spdlog.h>

#include "../fuzz/invariant.hpp"
#include "app/config.hpp"
#include "common/vehicle_params.hpp"
#include "control/design.hpp"
#include "ground/onboard_params.hpp"

namespace {

using hoverlink::fuzz::require;

namespace fs = std::filesystem;
using hoverlink::ConfigError;
using nlohmann::json;

constexpr const char* kFileNames[] = {"main.json", "a.json", "b.json", "c.json"};

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  require(static_cast<bool>(in), "a shipped config file is readable");
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

void write_text(const fs::path& path, std::string_view text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  require(static_cast<bool>(out), "a file of the temporary directory is writable");
}

// The private directory, made once, removed at exit.
struct Sandbox {
  fs::path dir;
  Sandbox() {
    std::string pattern = (fs::temp_directory_path() / "hoverlink-fuzz-config-XXXXXX").string();
    require(::mkdtemp(pattern.data()) != nullptr, "mkdtemp");
    dir = pattern;
    const fs::path source = fs::path(HOVERLINK_SOURCE_DIR) / "config";
    write_text(dir / "vehicle.json", read_text(source / "vehicle.json"));
    write_text(dir / "control.json", read_text(source / "control.json"));
    write_text(dir / "link.key", "00112233445566778899aabbccddeeff\n");
    write_text(dir / "open.key", "00112233445566778899aabbccddeeff\n");
    write_text(dir / "bad.key", "not a key\n");
    ::chmod((dir / "link.key").c_str(), 0600);
    ::chmod((dir / "open.key").c_str(), 0644);
    ::chmod((dir / "bad.key").c_str(), 0600);
    fs::create_directory(dir / "sub");
    ::chmod((dir / "sub").c_str(), 0700);  // passes the key file mode check, then is no file
    spdlog::set_level(spdlog::level::off);
  }
  ~Sandbox() {
    std::error_code ignored;
    fs::remove_all(dir, ignored);
  }
};

const Sandbox& sandbox() {
  static const Sandbox box;
  return box;
}

// Whether every include of one file's text stays in the sandbox: plain names only.
bool includes_stay_inside(std::string_view text) {
  const json doc = json::parse(text, nullptr, false, /*ignore_comments=*/false);
  if (doc.is_discarded() || !doc.is_object()) {
    return true;  // the loader refuses it before it looks at any include
  }
  const auto it = doc.find("include");
  if (it == doc.end() || !it->is_array()) {
    return true;
  }
  for (const auto& entry : *it) {
    if (entry.is_string()) {
      const auto& name = entry.get_ref<const std::string&>();
      if (name.find('/') != std::string::npos || name.find('\0') != std::string::npos) {
        return false;
      }
    }
  }
  return true;
}

// Points link.key_file into the sandbox (keeping the last path component).
void confine_key_file(json& doc, const fs::path& dir) {
  if (!doc.is_object()) {
    return;
  }
  const auto link = doc.find("link");
  if (link == doc.end() || !link->is_object()) {
    return;
  }
  const auto key = link->find("key_file");
  if (key == link->end() || !key->is_string()) {
    return;
  }
  std::string name = key->get<std::string>();
  name = name.substr(name.rfind('/') == std::string::npos ? 0 : name.rfind('/') + 1);
  if (name.find('\0') != std::string::npos) {
    name = "missing.key";
  }
  *key = name.empty() ? std::string() : (dir / name).string();
}

// parse_daemon_config: a config or a ConfigError with a message, nothing else.
std::optional<hoverlink::app::DaemonConfig> parse(const json& doc) {
  try {
    return hoverlink::app::parse_daemon_config(doc);
  } catch (const ConfigError& e) {
    require(std::string_view(e.what()).starts_with("config error at "), "ConfigError message");
    return std::nullopt;
  }
}

void check_config(const json& doc) {
  const auto config = parse(doc);
  if (!config) {
    return;
  }
  json again = doc;
  hoverlink::app::merge_into(again, doc);
  require(again == doc, "merge_into(doc, doc) leaves doc unchanged");
  const auto& flight = config->flight;
  require(flight.vehicle.mass_kg > 0 && flight.control.period_s > 0, "mass and period positive");
  require(!config->link.serial.device.empty() && config->link.serial.baud > 0, "serial port");
  require(!config->operator_socket.socket.empty() && config->operator_socket.socket.size() <= 107,
          "operator socket path");
  try {
    const auto curve = hoverlink::thrust_curve(flight.vehicle);
    require(std::isfinite(curve.max_thrust_N()), "a finite thrust curve");
    (void)hoverlink::hover_pwm_us(flight.vehicle);
  } catch (const std::domain_error& e) {
    require(e.what()[0] != '\0', "a hover error has a message");
  }
  // The yaw upload as the design fills it: gains and the integrator clamp from the DARE (fixed
  // here), the rest straight from the config.
  hoverlink::control::YawUpload yaw;
  yaw.k_angle = 1.0;
  yaw.k_rate = 0.5;
  yaw.k_integral = 0.1;
  yaw.integral_limit_rad_s = 1.0;
  yaw.period_s = flight.control.period_s;
  yaw.tau_limit_rps2 = flight.control.limits.yaw_tau_limit_rps2;
  yaw.psi_ref_rad = flight.control.reference.yaw_rad;
  try {
    const auto params =
        hoverlink::ground::build_onboard_params(flight.onboard, flight.vehicle, yaw);
    for (const float v : params) {
      require(std::isfinite(v), "an accepted parameter set is finite");
    }
  } catch (const std::runtime_error& e) {
    require(e.what()[0] != '\0', "a parameter set error has a message");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) {
    return 0;
  }
  const Sandbox& box = sandbox();
  const std::uint8_t mode = data[0];
  const std::string_view text(reinterpret_cast<const char*>(data + 1), size - 1);

  if ((mode & 1u) == 0) {
    json doc = json::parse(text, nullptr, false, /*ignore_comments=*/false);
    if (doc.is_discarded()) {
      return 0;
    }
    confine_key_file(doc, box.dir);
    check_config(doc);
    return 0;
  }

  // Files split at NUL bytes; the ones not given are removed (a missing include).
  std::vector<std::string_view> files;
  std::size_t start = 0;
  while (files.size() < std::size(kFileNames)) {
    const std::size_t nul = text.find('\0', start);
    files.push_back(text.substr(start, nul == std::string_view::npos ? text.npos : nul - start));
    if (nul == std::string_view::npos) {
      break;
    }
    start = nul + 1;
  }
  for (const auto& f : files) {
    if (!includes_stay_inside(f)) {
      return 0;
    }
  }
  for (std::size_t i = 0; i < std::size(kFileNames); ++i) {
    const fs::path path = box.dir / kFileNames[i];
    if (i < files.size()) {
      write_text(path, files[i]);
    } else {
      std::error_code ignored;
      fs::remove(path, ignored);
    }
  }
  json doc;
  try {
    doc = hoverlink::app::load_config_document((box.dir / "main.json").string());
  } catch (const ConfigError& e) {
    require(std::string_view(e.what()).starts_with("config error at "), "ConfigError message");
    return 0;
  }
  require(doc.is_object() && !doc.contains("include"), "a loaded document is merged");
  confine_key_file(doc, box.dir);
  check_config(doc);
  return 0;
}
