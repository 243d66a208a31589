// MAVLink 2 frame sizes of the messages that would do hoverlink's jobs, for the link budget's
// comparison. Typed in from the MAVLink definitions (they are not this project's to measure):
//
//   Frame: https://mavlink.io/en/guide/serialization.html#mavlink2_packet_format
//     header 10 bytes (STX, LEN, INCOMPAT_FLAGS, COMPAT_FLAGS, SEQ, SYSID, COMPID, MSGID x3),
//     payload, checksum 2 bytes; signature 13 bytes when signed (link id 1, timestamp 6,
//     signature 6: https://mavlink.io/en/guide/message_signing.html).
//     MAVLink 2 drops trailing zero bytes of a payload (payload truncation), so a frame is at
//     most the sizes below; they are its size whenever the last field is not zero.
//   Payload lengths: message_definitions/v1.0/common.xml and minimal.xml, as generated into
//   the C library's headers (mavlink/c_library_v2, common/mavlink_msg_*.h:
//   MAVLINK_MSG_ID_<NAME>_MIN_LEN = the base fields, _LEN = with the extension fields).
#pragma once

#include <cstddef>

namespace hoverlink::bench::mavlink {

inline constexpr std::size_t kHeaderBytes = 10;
inline constexpr std::size_t kChecksumBytes = 2;
inline constexpr std::size_t kSignatureBytes = 13;

struct Message {
  const char* name;
  unsigned id;
  std::size_t min_payload;  // MAVLINK_MSG_ID_<NAME>_MIN_LEN
  std::size_t max_payload;  // MAVLINK_MSG_ID_<NAME>_LEN
  const char* role;
};

// minimal.xml #0: type, autopilot, base_mode, custom_mode, system_status, mavlink_version.
inline constexpr Message kHeartbeat{"HEARTBEAT", 0, 9, 9, "heartbeat (both ways, 1 Hz)"};
// common.xml #82: time_boot_ms, q[4], body rates x3, thrust, target ids, type_mask (39);
// extension thrust_body[3] (51).
inline constexpr Message kSetAttitudeTarget{"SET_ATTITUDE_TARGET", 82, 39, 51,
                                            "command: attitude or rates + thrust"};
// common.xml #69: x, y, z, r, buttons, target (11); extensions buttons2, enabled_extensions,
// s, t, aux1..aux6 (30).
inline constexpr Message kManualControl{"MANUAL_CONTROL", 69, 11, 30,
                                        "command: four normalised axes"};
// common.xml #30: time_boot_ms, roll, pitch, yaw, rollspeed, pitchspeed, yawspeed (28).
inline constexpr Message kAttitude{"ATTITUDE", 30, 28, 28, "telemetry: IMU attitude and rates"};
// common.xml #36: time_usec, servo1..8_raw, port (21); extensions servo9..16_raw (37).
inline constexpr Message kServoOutputRaw{"SERVO_OUTPUT_RAW", 36, 21, 37, "telemetry: PWM outputs"};
// common.xml #1: sensors present/enabled/health, load, voltage, current, drop rate, errors,
// battery remaining (31); extensions *_extended (43).
inline constexpr Message kSysStatus{"SYS_STATUS", 1, 31, 43,
                                    "telemetry: battery, link errors, health"};

[[nodiscard]] constexpr std::size_t wire_bytes(std::size_t payload, bool signed_frame) {
  return kHeaderBytes + payload + kChecksumBytes + (signed_frame ? kSignatureBytes : 0);
}

}  // namespace hoverlink::bench::mavlink
