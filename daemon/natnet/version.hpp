// NatNet bitstream version: major.minor(.build.revision), as SERVERINFO carries it.
#pragma once

#include <compare>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace hoverlink::natnet {

struct Version {
  std::uint8_t major = 0;
  std::uint8_t minor = 0;
  std::uint8_t build = 0;
  std::uint8_t revision = 0;

  // NOLINTNEXTLINE(modernize-use-nullptr): clang-tidy 14 misreads the defaulted <=> (no pointer)
  constexpr auto operator<=>(const Version&) const = default;

  // True when this version is major.minor or later (build and revision ignored).
  [[nodiscard]] constexpr bool at_least(int maj, int min) const {
    return major > maj || (major == maj && minor >= min);
  }
  // The frame layouts this codec knows: 2.5 to 2.x, 3.0, 3.1, 4.0, 4.1, 4.2 and later 4.x.
  [[nodiscard]] constexpr bool supported() const { return at_least(2, 5) && major <= 4; }

  // "4.1", "4.1.0", "4.1.0.0" (each part 0..255); nullopt otherwise.
  static std::optional<Version> parse(std::string_view text);
  [[nodiscard]] std::string to_string() const;  // always four parts: "4.1.0.0"
};

// Layout features, one predicate per difference between versions (see README.md).
struct Layout {
  Version v;
  [[nodiscard]] constexpr bool rigid_body_markers() const { return !v.at_least(3, 0); }
  [[nodiscard]] constexpr bool rigid_body_params() const { return v.at_least(2, 6); }
  [[nodiscard]] constexpr bool assets() const { return v.at_least(4, 1); }
  [[nodiscard]] constexpr bool labeled_marker_params() const { return v.at_least(2, 6); }
  [[nodiscard]] constexpr bool labeled_marker_residual() const { return v.at_least(3, 0); }
  [[nodiscard]] constexpr bool force_plates() const { return v.at_least(2, 9); }
  [[nodiscard]] constexpr bool devices() const { return v.at_least(2, 11); }
  [[nodiscard]] constexpr bool latency_field() const { return !v.at_least(3, 0); }
  [[nodiscard]] constexpr bool timestamp_float() const { return v.major == 2 && v.minor == 6; }
  [[nodiscard]] constexpr bool timestamp_double() const { return v.at_least(2, 7); }
  [[nodiscard]] constexpr bool high_res_stamps() const { return v.at_least(3, 0); }
  [[nodiscard]] constexpr bool precision_timestamp() const { return v.at_least(4, 1); }
  [[nodiscard]] constexpr bool frame_params() const { return v.at_least(2, 6); }
  [[nodiscard]] constexpr bool section_sizes() const { return v.at_least(4, 1); }
  // MODELDEF
  [[nodiscard]] constexpr bool dataset_sizes() const { return v.at_least(4, 1); }
  [[nodiscard]] constexpr bool description_markers() const { return v.at_least(3, 0); }
  [[nodiscard]] constexpr bool description_marker_names() const { return v.at_least(4, 0); }
  [[nodiscard]] constexpr bool description_rotation() const { return v.at_least(4, 2); }
  [[nodiscard]] constexpr bool plate_and_device_descriptions() const { return v.at_least(3, 0); }
  // SERVERINFO
  [[nodiscard]] constexpr bool connection_info() const { return v.at_least(3, 0); }
};

}  // namespace hoverlink::natnet
