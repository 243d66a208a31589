// NatNet decoders: pure functions over one datagram (header included), no sockets, no clocks.
//
// Two levels:
//  - zero-copy and allocation-free: decode_header, scan_frame / visit_frame (which validate a
//    whole FRAMEOFDATA and report its parts as views into the datagram) and for_each_rigid_body
//    for the hot path;
//  - decode everything into structs (allocating): decode_server_info, decode_model_def,
//    decode_frame.
// Offsets in errors are from the start of the datagram. Nothing outside the datagram is read.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string_view>

#include "natnet/cursor.hpp"
#include "natnet/expected.hpp"
#include "natnet/types.hpp"
#include "natnet/version.hpp"

namespace hoverlink::natnet {

template <class T>
using Result = Expected<T, ParseError>;

struct DecodeOptions {
  // Strict: a datagram longer than its header says, bytes after the end-of-data tag, or a
  // 4.1+ section/dataset whose size disagrees with its content are errors. Lenient: ignored
  // (sized sections are skipped to their stated end, which tolerates fields added by a later
  // minor version).
  bool strict = true;
};

struct PacketHeader {
  std::uint16_t message_id = 0;
  std::uint16_t payload_bytes = 0;
  [[nodiscard]] MessageId id() const { return static_cast<MessageId>(message_id); }
};
// Checks the 4-byte header against the datagram size (shorter: bad_header; longer: an error
// in strict mode only).
Result<PacketHeader> decode_header(std::span<const std::uint8_t> datagram,
                                   DecodeOptions options = {});

// ---- zero-copy views --------------------------------------------------------------------------
// Packed little-endian arrays inside the datagram, read element by element with memcpy.
template <class T>
struct PackedArray {
  const std::uint8_t* data = nullptr;
  std::size_t count = 0;
  [[nodiscard]] std::size_t size() const { return count; }
  [[nodiscard]] bool empty() const { return count == 0; }
  T operator[](std::size_t i) const {
    T v;
    std::memcpy(&v, data + i * sizeof(T), sizeof(T));
    return v;
  }
};
static_assert(sizeof(Vec3f) == 12 && sizeof(Quatf) == 16, "packed wire layout");
using Vec3Array = PackedArray<Vec3f>;
using Int32Array = PackedArray<std::int32_t>;
using FloatArray = PackedArray<float>;

struct RigidBodyView {
  std::int32_t id = 0;
  Vec3f position;
  Quatf orientation;
  Vec3Array marker_positions;  // before 3.0
  Int32Array marker_ids;
  FloatArray marker_sizes;
  float mean_error = 0;
  std::int16_t params = 0;
  [[nodiscard]] bool tracking_valid() const {
    return (params & rigid_body_flags::tracking_valid) != 0;
  }
};

// What a validated frame holds, without its elements.
struct FrameInfo {
  Version version;
  std::int32_t frame_number = 0;
  FrameSuffix suffix;
  std::uint32_t marker_sets = 0, legacy_markers = 0, rigid_bodies = 0, skeletons = 0, assets = 0,
                labeled_markers = 0, force_plates = 0, devices = 0;
  std::size_t rigid_bodies_offset = 0;  // datagram offset of the first top-level rigid body
};

// Callbacks for visit_frame, called in wire order while the frame is walked. A failure later
// in the frame still rejects it: act on the calls only once visit_frame returned a value.
class FrameVisitor {
 public:
  virtual ~FrameVisitor() = default;
  virtual void marker_set(std::string_view /*name*/, Vec3Array /*markers*/) {}
  virtual void legacy_markers(Vec3Array /*markers*/) {}
  virtual void rigid_body(const RigidBodyView& /*body*/) {}
  virtual void skeleton(std::int32_t /*id*/, std::int32_t /*bone_count*/) {}
  virtual void skeleton_bone(const RigidBodyView& /*bone*/) {}
  virtual void asset(std::int32_t /*id*/) {}
  virtual void asset_rigid_body(const AssetRigidBody& /*body*/) {}
  virtual void asset_marker(const AssetMarker& /*marker*/) {}
  virtual void labeled_marker(const LabeledMarker& /*marker*/) {}
  // An analog device (force plate when force_plate, else a device), then its channels.
  virtual void analog_device(bool /*force_plate*/, std::int32_t /*id*/, std::int32_t /*channels*/) {
  }
  virtual void analog_channel(FloatArray /*samples*/) {}
};

// Validates and walks a FRAMEOFDATA datagram of the given version, reporting its parts.
Result<FrameInfo> visit_frame(std::span<const std::uint8_t> datagram, Version version,
                              FrameVisitor& visitor, DecodeOptions options = {});
// visit_frame without callbacks: validation and the summary only. No allocation.
Result<FrameInfo> scan_frame(std::span<const std::uint8_t> datagram, Version version,
                             DecodeOptions options = {});

namespace detail {
// Reads one rigid body at the cursor (layout of the given version).
RigidBodyView read_rigid_body(Cursor& c, const Layout& layout);
}  // namespace detail

// Calls f(const RigidBodyView&) for each top-level rigid body of a datagram that scan_frame or
// visit_frame accepted with this `info`.
template <class F>
void for_each_rigid_body(std::span<const std::uint8_t> datagram, const FrameInfo& info, F&& f) {
  if (info.rigid_bodies_offset > datagram.size()) {
    return;
  }
  Cursor c(datagram.subspan(info.rigid_bodies_offset), info.rigid_bodies_offset);
  const Layout layout{info.version};
  for (std::uint32_t i = 0; i < info.rigid_bodies && c.ok(); ++i) {
    const RigidBodyView body = detail::read_rigid_body(c, layout);
    if (!c.ok()) {
      return;
    }
    f(body);
  }
}

// ---- decode everything ------------------------------------------------------------------------
Result<ServerInfo> decode_server_info(std::span<const std::uint8_t> datagram,
                                      DecodeOptions options = {});
Result<ModelDef> decode_model_def(std::span<const std::uint8_t> datagram, Version version,
                                  DecodeOptions options = {});
Result<FrameOfData> decode_frame(std::span<const std::uint8_t> datagram, Version version,
                                 DecodeOptions options = {});

}  // namespace hoverlink::natnet
