// Decoded NatNet messages: everything SERVERINFO, MODELDEF and FRAMEOFDATA carry.
// Units and axes are Motive's: metres, the streaming frame Motive is set to (Y-up by
// default), quaternions as Motive sends them (qx, qy, qz, qw). Fields a version does not carry
// are zero (see Layout in version.hpp for which version carries what).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "natnet/version.hpp"

namespace hoverlink::natnet {

enum class MessageId : std::uint16_t {
  connect = 0,
  server_info = 1,
  request = 2,
  response = 3,
  request_model_def = 4,
  model_def = 5,
  request_frame_of_data = 6,
  frame_of_data = 7,
  message_string = 8,
  disconnect = 9,
  keep_alive = 10,
  disconnect_by_timeout = 11,
  echo_request = 12,
  echo_response = 13,
  discovery = 14,
  unrecognized_request = 100,
};
const char* to_string(MessageId id);  // "frame_of_data", ... or "unknown"

inline constexpr std::size_t kMaxPacketBytes = 65503;  // the SDK's largest NatNet packet
inline constexpr std::size_t kHeaderBytes = 4;

struct Vec3f {
  float x = 0, y = 0, z = 0;
  bool operator==(const Vec3f&) const = default;
};
struct Quatf {
  float qx = 0, qy = 0, qz = 0, qw = 1;
  bool operator==(const Quatf&) const = default;
};

// ---- SERVERINFO ------------------------------------------------------------------------------
struct ServerInfo {
  std::string app_name;  // up to the first NUL of the 256-byte field
  std::array<std::uint8_t, 4> app_version{};
  Version natnet_version;
  // 3.0 and later:
  bool has_connection_info = false;
  std::uint64_t clock_frequency_hz = 0;
  std::uint16_t data_port = 0;
  bool is_multicast = false;
  std::array<std::uint8_t, 4> multicast_group{};
  bool operator==(const ServerInfo&) const = default;
};

// ---- FRAMEOFDATA -----------------------------------------------------------------------------
struct MarkerSet {
  std::string name;
  std::vector<Vec3f> markers;
  bool operator==(const MarkerSet&) const = default;
};

struct RigidBodyMarker {  // in the frame before 3.0 only
  Vec3f position;
  std::int32_t id = 0;
  float size = 0;
  bool operator==(const RigidBodyMarker&) const = default;
};

namespace rigid_body_flags {
inline constexpr std::int16_t tracking_valid = 0x01;
}

struct RigidBody {
  std::int32_t id = 0;
  Vec3f position;                        // m
  Quatf orientation;                     // qx, qy, qz, qw
  std::vector<RigidBodyMarker> markers;  // before 3.0
  float mean_error = 0;                  // m
  std::int16_t params = 0;               // 2.6+: bit 0x01 tracking valid
  [[nodiscard]] bool tracking_valid() const {
    return (params & rigid_body_flags::tracking_valid) != 0;
  }
  bool operator==(const RigidBody&) const = default;
};

struct Skeleton {
  std::int32_t id = 0;
  std::vector<RigidBody> bones;  // bone id = skeleton id << 16 | bone id
  bool operator==(const Skeleton&) const = default;
};

struct AssetRigidBody {
  std::int32_t id = 0;
  Vec3f position;
  Quatf orientation;
  float mean_error = 0;
  std::int16_t params = 0;
  bool operator==(const AssetRigidBody&) const = default;
};
struct AssetMarker {  // 26 bytes on the wire
  std::int32_t id = 0;
  Vec3f position;
  float size = 0;
  std::int16_t params = 0;
  float residual = 0;
  bool operator==(const AssetMarker&) const = default;
};
struct Asset {  // 4.1+
  std::int32_t id = 0;
  std::vector<AssetRigidBody> rigid_bodies;
  std::vector<AssetMarker> markers;
  bool operator==(const Asset&) const = default;
};

namespace marker_flags {
inline constexpr std::int16_t occluded = 0x01;
inline constexpr std::int16_t point_cloud_solved = 0x02;
inline constexpr std::int16_t model_solved = 0x04;
inline constexpr std::int16_t has_model = 0x08;
inline constexpr std::int16_t unlabeled = 0x10;
inline constexpr std::int16_t active = 0x20;
}  // namespace marker_flags

struct LabeledMarker {
  std::int32_t id = 0;  // model id << 16 | marker id
  Vec3f position;
  float size = 0;
  std::int16_t params = 0;  // 2.6+, marker_flags
  float residual = 0;       // 3.0+
  [[nodiscard]] std::int32_t model_id() const {
    return static_cast<std::int32_t>(static_cast<std::uint32_t>(id) >> 16);
  }
  [[nodiscard]] std::int32_t marker_id() const { return id & 0xFFFF; }
  bool operator==(const LabeledMarker&) const = default;
};

// A force plate or another analog device: channels of sub-frame samples.
struct AnalogDevice {
  std::int32_t id = 0;
  std::vector<std::vector<float>> channels;
  bool operator==(const AnalogDevice&) const = default;
};

namespace frame_flags {
inline constexpr std::int16_t recording = 0x01;
inline constexpr std::int16_t models_changed = 0x02;
inline constexpr std::int16_t live = 0x04;  // 4.x: live (set) or edit/playback mode
}  // namespace frame_flags

// The end of a frame: timing and frame parameters.
struct FrameSuffix {
  float latency = 0;  // before 3.0 only (see README: Motive 1.x fills it with a time in s)
  std::uint32_t timecode = 0;
  std::uint32_t timecode_subframe = 0;
  double timestamp = 0;  // s since the server started; float in 2.6, double from 2.7
  // 3.0+: server clock ticks (SERVERINFO clock_frequency_hz)
  std::uint64_t camera_mid_exposure = 0;
  std::uint64_t camera_data_received = 0;
  std::uint64_t transmit = 0;
  // 4.1+
  std::uint32_t precision_timestamp_s = 0;
  std::uint32_t precision_timestamp_frac = 0;
  std::int16_t params = 0;  // 2.6+, frame_flags
  [[nodiscard]] bool models_changed() const { return (params & frame_flags::models_changed) != 0; }
  bool operator==(const FrameSuffix&) const = default;
};

struct FrameOfData {
  std::int32_t frame_number = 0;
  std::vector<MarkerSet> marker_sets;
  std::vector<Vec3f> legacy_markers;  // unlabeled ("other") markers
  std::vector<RigidBody> rigid_bodies;
  std::vector<Skeleton> skeletons;
  std::vector<Asset> assets;  // 4.1+
  std::vector<LabeledMarker> labeled_markers;
  std::vector<AnalogDevice> force_plates;  // 2.9+
  std::vector<AnalogDevice> devices;       // 2.11+
  FrameSuffix suffix;
  bool operator==(const FrameOfData&) const = default;
};

// ---- MODELDEF --------------------------------------------------------------------------------
enum class DatasetType : std::int32_t {
  marker_set = 0,
  rigid_body = 1,
  skeleton = 2,
  force_plate = 3,
  device = 4,
  camera = 5,
  asset = 6,
};

struct MarkerSetDescription {
  std::string name;
  std::vector<std::string> marker_names;
  bool operator==(const MarkerSetDescription&) const = default;
};

struct RigidBodyMarkerDescription {  // 3.0+
  Vec3f offset;
  std::int32_t active_label = 0;
  std::string name;  // 4.0+
  bool operator==(const RigidBodyMarkerDescription&) const = default;
};

struct RigidBodyDescription {
  std::string name;
  std::int32_t id = 0;
  std::int32_t parent_id = -1;
  Vec3f offset;
  Quatf rotation_offset;                            // 4.2+
  std::vector<RigidBodyMarkerDescription> markers;  // 3.0+
  bool operator==(const RigidBodyDescription&) const = default;
};

struct SkeletonDescription {
  std::string name;
  std::int32_t id = 0;
  std::vector<RigidBodyDescription> bones;
  bool operator==(const SkeletonDescription&) const = default;
};

struct ForcePlateDescription {  // 3.0+
  std::int32_t id = 0;
  std::string serial_number;
  float width = 0, length = 0;
  Vec3f origin;
  std::array<float, 144> calibration_matrix{};  // 12 x 12, row major
  std::array<float, 12> corners{};              // 4 x 3
  std::int32_t plate_type = 0;
  std::int32_t channel_data_type = 0;
  std::vector<std::string> channel_names;
  bool operator==(const ForcePlateDescription&) const = default;
};

struct DeviceDescription {  // 3.0+
  std::int32_t id = 0;
  std::string name;
  std::string serial_number;
  std::int32_t device_type = 0;
  std::int32_t channel_data_type = 0;
  std::vector<std::string> channel_names;
  bool operator==(const DeviceDescription&) const = default;
};

struct CameraDescription {
  std::string name;
  Vec3f position;
  Quatf orientation;
  bool operator==(const CameraDescription&) const = default;
};

struct AssetMarkerDescription {
  std::string name;
  std::int32_t id = 0;
  Vec3f position;
  float size = 0;
  std::int16_t params = 0;
  bool operator==(const AssetMarkerDescription&) const = default;
};

struct AssetDescription {
  std::string name;
  std::int32_t type = 0;
  std::int32_t id = 0;
  std::vector<RigidBodyDescription> rigid_bodies;
  std::vector<AssetMarkerDescription> markers;
  bool operator==(const AssetDescription&) const = default;
};

// A 4.1+ dataset of a type this decoder does not know, skipped by its size.
struct UnknownDataset {
  std::int32_t type = 0;
  std::uint32_t size = 0;
  std::size_t offset = 0;  // datagram offset of its content
  bool operator==(const UnknownDataset&) const = default;
};

using Dataset = std::variant<MarkerSetDescription, RigidBodyDescription, SkeletonDescription,
                             ForcePlateDescription, DeviceDescription, CameraDescription,
                             AssetDescription, UnknownDataset>;

struct ModelDef {
  std::vector<Dataset> datasets;
  // The description of rigid body `id` (top level datasets only), or null.
  [[nodiscard]] const RigidBodyDescription* rigid_body(std::int32_t id) const;
  [[nodiscard]] const RigidBodyDescription* rigid_body(std::string_view name) const;
  bool operator==(const ModelDef&) const = default;
};

}  // namespace hoverlink::natnet
