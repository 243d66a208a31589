#include "natnet/parser.hpp"

#include <algorithm>

namespace hoverlink::natnet {

const char* to_string(MessageId id) {
  switch (id) {
    case MessageId::connect:
      return "connect";
    case MessageId::server_info:
      return "server_info";
    case MessageId::request:
      return "request";
    case MessageId::response:
      return "response";
    case MessageId::request_model_def:
      return "request_model_def";
    case MessageId::model_def:
      return "model_def";
    case MessageId::request_frame_of_data:
      return "request_frame_of_data";
    case MessageId::frame_of_data:
      return "frame_of_data";
    case MessageId::message_string:
      return "message_string";
    case MessageId::disconnect:
      return "disconnect";
    case MessageId::keep_alive:
      return "keep_alive";
    case MessageId::disconnect_by_timeout:
      return "disconnect_by_timeout";
    case MessageId::echo_request:
      return "echo_request";
    case MessageId::echo_response:
      return "echo_response";
    case MessageId::discovery:
      return "discovery";
    case MessageId::unrecognized_request:
      return "unrecognized_request";
  }
  return "unknown";
}

const RigidBodyDescription* ModelDef::rigid_body(std::int32_t id) const {
  for (const auto& d : datasets) {
    if (const auto* rb = std::get_if<RigidBodyDescription>(&d); rb != nullptr && rb->id == id) {
      return rb;
    }
  }
  return nullptr;
}

const RigidBodyDescription* ModelDef::rigid_body(std::string_view name) const {
  for (const auto& d : datasets) {
    if (const auto* rb = std::get_if<RigidBodyDescription>(&d); rb != nullptr && rb->name == name) {
      return rb;
    }
  }
  return nullptr;
}

Result<PacketHeader> decode_header(std::span<const std::uint8_t> datagram, DecodeOptions options) {
  Cursor c(datagram);
  PacketHeader h;
  h.message_id = c.u16("header.message_id");
  const std::size_t size_at = c.offset();
  h.payload_bytes = c.u16("header.payload_bytes");
  if (!c.ok()) {
    return Unexpected{c.error()};
  }
  if (h.payload_bytes > c.remaining()) {
    return Unexpected{
        ParseError{ErrorKind::bad_header, "header.payload_bytes", -1, size_at, h.payload_bytes}};
  }
  if (options.strict && h.payload_bytes < c.remaining()) {
    return Unexpected{ParseError{ErrorKind::trailing_bytes, "datagram", -1,
                                 kHeaderBytes + h.payload_bytes,
                                 static_cast<std::int64_t>(c.remaining() - h.payload_bytes)}};
  }
  return h;
}

namespace {

// The payload of a datagram whose header says `expected`; the cursor covers exactly the
// payload (datagram offsets kept).
Result<Cursor> open_payload(std::span<const std::uint8_t> datagram, MessageId expected,
                            DecodeOptions options) {
  auto h = decode_header(datagram, options);
  if (!h) {
    return Unexpected{h.error()};
  }
  if (h->id() != expected) {
    return Unexpected{
        ParseError{ErrorKind::wrong_message, "header.message_id", -1, 0, h->message_id}};
  }
  return Cursor(datagram.subspan(kHeaderBytes, h->payload_bytes), kHeaderBytes);
}

Result<Cursor> check_version(Version v) {
  return Unexpected{
      ParseError{ErrorKind::unsupported_version, "version", -1, 0, v.major * 100 + v.minor}};
}

// Strict mode: nothing may follow the last field.
void finish(Cursor& c, DecodeOptions options, const char* what) {
  if (c.ok() && options.strict && c.remaining() != 0) {
    c.fail(ErrorKind::trailing_bytes, what, static_cast<std::int64_t>(c.remaining()));
  }
}

Vec3f read_vec3(Cursor& c, const char* field) {
  Vec3f v;
  v.x = c.f32(field);
  v.y = c.f32(field);
  v.z = c.f32(field);
  return v;
}
Quatf read_quat(Cursor& c, const char* field) {
  Quatf q;
  q.qx = c.f32(field);
  q.qy = c.f32(field);
  q.qz = c.f32(field);
  q.qw = c.f32(field);
  return q;
}
template <class T>
PackedArray<T> read_array(Cursor& c, std::size_t n, const char* field) {
  const auto b = c.bytes(n * sizeof(T), field);
  return PackedArray<T>{b.data(), c.ok() ? n : 0};
}

std::size_t min_rigid_body_bytes(const Layout& l) {
  return 4 + 12 + 16 + (l.rigid_body_markers() ? 4 : 0) + 4 + (l.rigid_body_params() ? 2 : 0);
}
std::size_t labeled_marker_bytes(const Layout& l) {
  return 4 + 12 + 4 + (l.labeled_marker_params() ? 2 : 0) + (l.labeled_marker_residual() ? 4 : 0);
}

// A section of a frame: its count and, from 4.1 on, its byte size. `body` is called with the
// cursor to read the elements from: in 4.1+ a sub-cursor bounded by the stated size, so that a
// section cannot read into the next one.
template <class Body>
void section(Cursor& c, const Layout& l, DecodeOptions options, const char* count_field,
             const char* size_field, std::size_t min_element_bytes, std::uint32_t& count_out,
             Body&& body) {
  c.set_index(-1);
  const std::int32_t n = c.count(count_field, min_element_bytes);
  if (!c.ok()) {
    return;
  }
  count_out = static_cast<std::uint32_t>(n);
  if (!l.section_sizes()) {
    body(c, n);
    c.set_index(-1);
    return;
  }
  const std::size_t size_at = c.offset();
  const std::int32_t size = c.i32(size_field);
  if (!c.ok()) {
    return;
  }
  if (size < 0 || static_cast<std::size_t>(size) > c.remaining()) {
    c.fail_at(ErrorKind::bad_section_size, size_field, size_at, size);
    return;
  }
  Cursor sub(std::span<const std::uint8_t>(c.here(), static_cast<std::size_t>(size)), c.offset());
  body(sub, n);
  sub.set_index(-1);
  if (sub.ok() && options.strict && sub.remaining() != 0) {
    sub.fail_at(ErrorKind::bad_section_size, size_field, size_at, size);
  }
  c.adopt(sub);
  c.skip(static_cast<std::size_t>(size), size_field);
  c.set_index(-1);
}

}  // namespace

namespace detail {

RigidBodyView read_rigid_body(Cursor& c, const Layout& l) {
  RigidBodyView rb;
  rb.id = c.i32("rigid_body.id");
  rb.position = read_vec3(c, "rigid_body.position");
  rb.orientation = read_quat(c, "rigid_body.orientation");
  if (l.rigid_body_markers()) {
    const std::int32_t n = c.count("rigid_body.marker_count", 12 + 4 + 4);
    const auto count = static_cast<std::size_t>(n);
    rb.marker_positions = read_array<Vec3f>(c, count, "rigid_body.marker_positions");
    rb.marker_ids = read_array<std::int32_t>(c, count, "rigid_body.marker_ids");
    rb.marker_sizes = read_array<float>(c, count, "rigid_body.marker_sizes");
  }
  rb.mean_error = c.f32("rigid_body.mean_error");
  if (l.rigid_body_params()) {
    rb.params = c.i16("rigid_body.params");
  }
  return rb;
}

}  // namespace detail

namespace {

AssetRigidBody read_asset_rigid_body(Cursor& c) {
  AssetRigidBody rb;
  rb.id = c.i32("asset_rigid_body.id");
  rb.position = read_vec3(c, "asset_rigid_body.position");
  rb.orientation = read_quat(c, "asset_rigid_body.orientation");
  rb.mean_error = c.f32("asset_rigid_body.mean_error");
  rb.params = c.i16("asset_rigid_body.params");
  return rb;
}

AssetMarker read_asset_marker(Cursor& c) {
  AssetMarker m;
  m.id = c.i32("asset_marker.id");
  m.position = read_vec3(c, "asset_marker.position");
  m.size = c.f32("asset_marker.size");
  m.params = c.i16("asset_marker.params");
  m.residual = c.f32("asset_marker.residual");
  return m;
}

void read_analog_devices(Cursor& c, std::int32_t n, bool force_plate, FrameVisitor& v) {
  const char* id_field = force_plate ? "force_plate.id" : "device.id";
  const char* channels_field = force_plate ? "force_plate.channel_count" : "device.channel_count";
  const char* frames_field = force_plate ? "force_plate.frame_count" : "device.frame_count";
  const char* samples_field = force_plate ? "force_plate.samples" : "device.samples";
  for (std::int32_t i = 0; i < n && c.ok(); ++i) {
    c.set_index(i);
    const std::int32_t id = c.i32(id_field);
    const std::int32_t channels = c.count(channels_field, 4);
    if (!c.ok()) {
      return;
    }
    v.analog_device(force_plate, id, channels);
    for (std::int32_t ch = 0; ch < channels && c.ok(); ++ch) {
      const std::int32_t frames = c.count(frames_field, 4);
      const auto samples = read_array<float>(c, static_cast<std::size_t>(frames), samples_field);
      if (c.ok()) {
        v.analog_channel(samples);
      }
    }
  }
}

Result<FrameInfo> walk_frame(std::span<const std::uint8_t> datagram, Version version,
                             FrameVisitor& v, DecodeOptions options) {
  if (!version.supported()) {
    return Unexpected{check_version(version).error()};
  }
  auto opened = open_payload(datagram, MessageId::frame_of_data, options);
  if (!opened) {
    return Unexpected{opened.error()};
  }
  Cursor& c = *opened;
  const Layout l{version};
  FrameInfo info;
  info.version = version;
  info.frame_number = c.i32("frame.frame_number");

  section(c, l, options, "frame.marker_set_count", "frame.marker_sets_size", 5, info.marker_sets,
          [&](Cursor& s, std::int32_t n) {
            for (std::int32_t i = 0; i < n && s.ok(); ++i) {
              s.set_index(i);
              const std::string_view name = s.cstring("marker_set.name");
              const std::int32_t m = s.count("marker_set.marker_count", 12);
              const auto markers =
                  read_array<Vec3f>(s, static_cast<std::size_t>(m), "marker_set.markers");
              if (s.ok()) {
                v.marker_set(name, markers);
              }
            }
          });
  section(c, l, options, "frame.legacy_marker_count", "frame.legacy_markers_size", 12,
          info.legacy_markers, [&](Cursor& s, std::int32_t n) {
            const auto markers =
                read_array<Vec3f>(s, static_cast<std::size_t>(n), "legacy_markers");
            if (s.ok()) {
              v.legacy_markers(markers);
            }
          });
  const std::size_t rb_min = min_rigid_body_bytes(l);
  section(c, l, options, "frame.rigid_body_count", "frame.rigid_bodies_size", rb_min,
          info.rigid_bodies, [&](Cursor& s, std::int32_t n) {
            info.rigid_bodies_offset = s.offset();
            for (std::int32_t i = 0; i < n && s.ok(); ++i) {
              s.set_index(i);
              const RigidBodyView rb = detail::read_rigid_body(s, l);
              if (s.ok()) {
                v.rigid_body(rb);
              }
            }
          });
  section(c, l, options, "frame.skeleton_count", "frame.skeletons_size", 8, info.skeletons,
          [&](Cursor& s, std::int32_t n) {
            for (std::int32_t i = 0; i < n && s.ok(); ++i) {
              s.set_index(i);
              const std::int32_t id = s.i32("skeleton.id");
              const std::int32_t bones = s.count("skeleton.bone_count", rb_min);
              if (!s.ok()) {
                return;
              }
              v.skeleton(id, bones);
              for (std::int32_t b = 0; b < bones && s.ok(); ++b) {
                const RigidBodyView rb = detail::read_rigid_body(s, l);
                if (s.ok()) {
                  v.skeleton_bone(rb);
                }
              }
            }
          });
  if (l.assets()) {
    section(c, l, options, "frame.asset_count", "frame.assets_size", 12, info.assets,
            [&](Cursor& s, std::int32_t n) {
              for (std::int32_t i = 0; i < n && s.ok(); ++i) {
                s.set_index(i);
                const std::int32_t id = s.i32("asset.id");
                if (s.ok()) {
                  v.asset(id);
                }
                const std::int32_t bodies = s.count("asset.rigid_body_count", 38);
                for (std::int32_t b = 0; b < bodies && s.ok(); ++b) {
                  const AssetRigidBody rb = read_asset_rigid_body(s);
                  if (s.ok()) {
                    v.asset_rigid_body(rb);
                  }
                }
                const std::int32_t markers = s.count("asset.marker_count", 26);
                for (std::int32_t m = 0; m < markers && s.ok(); ++m) {
                  const AssetMarker am = read_asset_marker(s);
                  if (s.ok()) {
                    v.asset_marker(am);
                  }
                }
              }
            });
  }
  section(c, l, options, "frame.labeled_marker_count", "frame.labeled_markers_size",
          labeled_marker_bytes(l), info.labeled_markers, [&](Cursor& s, std::int32_t n) {
            for (std::int32_t i = 0; i < n && s.ok(); ++i) {
              s.set_index(i);
              LabeledMarker m;
              m.id = s.i32("labeled_marker.id");
              m.position = read_vec3(s, "labeled_marker.position");
              m.size = s.f32("labeled_marker.size");
              if (l.labeled_marker_params()) {
                m.params = s.i16("labeled_marker.params");
              }
              if (l.labeled_marker_residual()) {
                m.residual = s.f32("labeled_marker.residual");
              }
              if (s.ok()) {
                v.labeled_marker(m);
              }
            }
          });
  if (l.force_plates()) {
    section(c, l, options, "frame.force_plate_count", "frame.force_plates_size", 8,
            info.force_plates,
            [&](Cursor& s, std::int32_t n) { read_analog_devices(s, n, true, v); });
  }
  if (l.devices()) {
    section(c, l, options, "frame.device_count", "frame.devices_size", 8, info.devices,
            [&](Cursor& s, std::int32_t n) { read_analog_devices(s, n, false, v); });
  }

  FrameSuffix& sfx = info.suffix;
  if (l.latency_field()) {
    sfx.latency = c.f32("frame.latency");
  }
  sfx.timecode = c.u32("frame.timecode");
  sfx.timecode_subframe = c.u32("frame.timecode_subframe");
  if (l.timestamp_float()) {
    sfx.timestamp = c.f32("frame.timestamp");
  } else if (l.timestamp_double()) {
    sfx.timestamp = c.f64("frame.timestamp");
  }
  if (l.high_res_stamps()) {
    sfx.camera_mid_exposure = c.u64("frame.camera_mid_exposure");
    sfx.camera_data_received = c.u64("frame.camera_data_received");
    sfx.transmit = c.u64("frame.transmit");
  }
  if (l.precision_timestamp()) {
    sfx.precision_timestamp_s = c.u32("frame.precision_timestamp_s");
    sfx.precision_timestamp_frac = c.u32("frame.precision_timestamp_frac");
  }
  if (l.frame_params()) {
    sfx.params = c.i16("frame.params");
  }
  const std::size_t eod_at = c.offset();
  const std::int32_t eod = c.i32("frame.end_of_data");
  if (c.ok() && options.strict && eod != 0) {
    c.fail_at(ErrorKind::bad_value, "frame.end_of_data", eod_at, eod);
  }
  finish(c, options, "frame.end_of_data");
  if (!c.ok()) {
    return Unexpected{c.error()};
  }
  return info;
}

}  // namespace

Result<FrameInfo> visit_frame(std::span<const std::uint8_t> datagram, Version version,
                              FrameVisitor& visitor, DecodeOptions options) {
  return walk_frame(datagram, version, visitor, options);
}

Result<FrameInfo> scan_frame(std::span<const std::uint8_t> datagram, Version version,
                             DecodeOptions options) {
  FrameVisitor none;
  return walk_frame(datagram, version, none, options);
}

namespace {

Vec3f at(const Vec3Array& a, std::size_t i) {
  return a[i];
}

RigidBody to_rigid_body(const RigidBodyView& v) {
  RigidBody rb;
  rb.id = v.id;
  rb.position = v.position;
  rb.orientation = v.orientation;
  rb.mean_error = v.mean_error;
  rb.params = v.params;
  rb.markers.reserve(v.marker_positions.size());
  for (std::size_t i = 0; i < v.marker_positions.size(); ++i) {
    rb.markers.push_back(
        RigidBodyMarker{at(v.marker_positions, i), v.marker_ids[i], v.marker_sizes[i]});
  }
  return rb;
}

class Collector final : public FrameVisitor {
 public:
  explicit Collector(FrameOfData& f) : f_(f) {}
  void marker_set(std::string_view name, Vec3Array markers) override {
    MarkerSet& ms = f_.marker_sets.emplace_back();
    ms.name = std::string(name);
    ms.markers.reserve(markers.size());
    for (std::size_t i = 0; i < markers.size(); ++i) {
      ms.markers.push_back(markers[i]);
    }
  }
  void legacy_markers(Vec3Array markers) override {
    for (std::size_t i = 0; i < markers.size(); ++i) {
      f_.legacy_markers.push_back(markers[i]);
    }
  }
  void rigid_body(const RigidBodyView& body) override {
    f_.rigid_bodies.push_back(to_rigid_body(body));
  }
  void skeleton(std::int32_t id, std::int32_t /*bone_count*/) override {
    f_.skeletons.emplace_back().id = id;
  }
  void skeleton_bone(const RigidBodyView& bone) override {
    f_.skeletons.back().bones.push_back(to_rigid_body(bone));
  }
  void asset(std::int32_t id) override { f_.assets.emplace_back().id = id; }
  void asset_rigid_body(const AssetRigidBody& body) override {
    f_.assets.back().rigid_bodies.push_back(body);
  }
  void asset_marker(const AssetMarker& marker) override {
    f_.assets.back().markers.push_back(marker);
  }
  void labeled_marker(const LabeledMarker& marker) override {
    f_.labeled_markers.push_back(marker);
  }
  void analog_device(bool force_plate, std::int32_t id, std::int32_t /*channels*/) override {
    current_ = &(force_plate ? f_.force_plates : f_.devices).emplace_back();
    current_->id = id;
  }
  void analog_channel(FloatArray samples) override {
    auto& ch = current_->channels.emplace_back();
    ch.reserve(samples.size());
    for (std::size_t i = 0; i < samples.size(); ++i) {
      ch.push_back(samples[i]);
    }
  }

 private:
  FrameOfData& f_;
  AnalogDevice* current_ = nullptr;
};

}  // namespace

Result<FrameOfData> decode_frame(std::span<const std::uint8_t> datagram, Version version,
                                 DecodeOptions options) {
  FrameOfData f;
  Collector collector(f);
  auto info = walk_frame(datagram, version, collector, options);
  if (!info) {
    return Unexpected{info.error()};
  }
  f.frame_number = info->frame_number;
  f.suffix = info->suffix;
  return f;
}

// ---- SERVERINFO ---------------------------------------------------------------------------------

Result<ServerInfo> decode_server_info(std::span<const std::uint8_t> datagram,
                                      DecodeOptions options) {
  auto opened = open_payload(datagram, MessageId::server_info, options);
  if (!opened) {
    return Unexpected{opened.error()};
  }
  Cursor& c = *opened;
  ServerInfo s;
  const auto name = c.bytes(256, "server_info.name");
  if (c.ok()) {
    const auto nul = std::find(name.begin(), name.end(), std::uint8_t{0});
    s.app_name.assign(name.begin(), nul);
  }
  for (auto& b : s.app_version) {
    b = c.u8("server_info.app_version");
  }
  s.natnet_version.major = c.u8("server_info.natnet_version");
  s.natnet_version.minor = c.u8("server_info.natnet_version");
  s.natnet_version.build = c.u8("server_info.natnet_version");
  s.natnet_version.revision = c.u8("server_info.natnet_version");
  if (c.ok() && Layout{s.natnet_version}.connection_info()) {
    s.has_connection_info = true;
    s.clock_frequency_hz = c.u64("server_info.clock_frequency_hz");
    s.data_port = c.u16("server_info.data_port");
    s.is_multicast = c.u8("server_info.is_multicast") != 0;
    for (auto& b : s.multicast_group) {
      b = c.u8("server_info.multicast_group");
    }
  }
  finish(c, options, "server_info");
  if (!c.ok()) {
    return Unexpected{c.error()};
  }
  return s;
}

// ---- MODELDEF -----------------------------------------------------------------------------------

namespace {

std::string str(Cursor& c, const char* field) {
  return std::string(c.cstring(field));
}

RigidBodyDescription read_rigid_body_description(Cursor& c, const Layout& l) {
  RigidBodyDescription d;
  d.name = str(c, "rigid_body_description.name");
  d.id = c.i32("rigid_body_description.id");
  d.parent_id = c.i32("rigid_body_description.parent_id");
  d.offset = read_vec3(c, "rigid_body_description.offset");
  if (l.description_rotation()) {
    d.rotation_offset = read_quat(c, "rigid_body_description.rotation_offset");
  }
  if (l.description_markers()) {
    const std::size_t per = 12 + 4 + (l.description_marker_names() ? 1 : 0);
    const std::int32_t n = c.count("rigid_body_description.marker_count", per);
    const auto offsets =
        read_array<Vec3f>(c, static_cast<std::size_t>(n), "rigid_body_description.marker_offsets");
    const auto labels = read_array<std::int32_t>(c, static_cast<std::size_t>(n),
                                                 "rigid_body_description.marker_labels");
    if (!c.ok()) {
      return d;
    }
    d.markers.resize(static_cast<std::size_t>(n));
    for (std::size_t i = 0; i < d.markers.size(); ++i) {
      d.markers[i].offset = offsets[i];
      d.markers[i].active_label = labels[i];
    }
    if (l.description_marker_names()) {
      for (auto& m : d.markers) {
        m.name = str(c, "rigid_body_description.marker_name");
      }
    }
  }
  return d;
}

std::size_t min_rigid_body_description_bytes(const Layout& l) {
  return 1 + 4 + 4 + 12 + (l.description_rotation() ? 16 : 0) + (l.description_markers() ? 4 : 0);
}

std::vector<std::string> read_names(Cursor& c, const char* count_field, const char* name_field) {
  std::vector<std::string> names;
  const std::int32_t n = c.count(count_field, 1);
  names.reserve(static_cast<std::size_t>(n));
  for (std::int32_t i = 0; i < n && c.ok(); ++i) {
    names.push_back(str(c, name_field));
  }
  return names;
}

// Reads one dataset of a known type; false when the type is not known in this version.
bool read_dataset(Cursor& c, const Layout& l, std::int32_t type, Dataset& out) {
  switch (type) {
    case static_cast<std::int32_t>(DatasetType::marker_set): {
      MarkerSetDescription d;
      d.name = str(c, "marker_set_description.name");
      d.marker_names = read_names(c, "marker_set_description.marker_count",
                                  "marker_set_description.marker_name");
      out = std::move(d);
      return true;
    }
    case static_cast<std::int32_t>(DatasetType::rigid_body):
      out = read_rigid_body_description(c, l);
      return true;
    case static_cast<std::int32_t>(DatasetType::skeleton): {
      SkeletonDescription d;
      d.name = str(c, "skeleton_description.name");
      d.id = c.i32("skeleton_description.id");
      const std::int32_t n =
          c.count("skeleton_description.bone_count", min_rigid_body_description_bytes(l));
      for (std::int32_t i = 0; i < n && c.ok(); ++i) {
        d.bones.push_back(read_rigid_body_description(c, l));
      }
      out = std::move(d);
      return true;
    }
    case static_cast<std::int32_t>(DatasetType::force_plate): {
      if (!l.plate_and_device_descriptions()) {
        return false;
      }
      ForcePlateDescription d;
      d.id = c.i32("force_plate_description.id");
      d.serial_number = str(c, "force_plate_description.serial_number");
      d.width = c.f32("force_plate_description.width");
      d.length = c.f32("force_plate_description.length");
      d.origin = read_vec3(c, "force_plate_description.origin");
      for (auto& v : d.calibration_matrix) {
        v = c.f32("force_plate_description.calibration_matrix");
      }
      for (auto& v : d.corners) {
        v = c.f32("force_plate_description.corners");
      }
      d.plate_type = c.i32("force_plate_description.plate_type");
      d.channel_data_type = c.i32("force_plate_description.channel_data_type");
      d.channel_names = read_names(c, "force_plate_description.channel_count",
                                   "force_plate_description.channel_name");
      out = std::move(d);
      return true;
    }
    case static_cast<std::int32_t>(DatasetType::device): {
      if (!l.plate_and_device_descriptions()) {
        return false;
      }
      DeviceDescription d;
      d.id = c.i32("device_description.id");
      d.name = str(c, "device_description.name");
      d.serial_number = str(c, "device_description.serial_number");
      d.device_type = c.i32("device_description.device_type");
      d.channel_data_type = c.i32("device_description.channel_data_type");
      d.channel_names =
          read_names(c, "device_description.channel_count", "device_description.channel_name");
      out = std::move(d);
      return true;
    }
    case static_cast<std::int32_t>(DatasetType::camera): {
      CameraDescription d;
      d.name = str(c, "camera_description.name");
      d.position = read_vec3(c, "camera_description.position");
      d.orientation = read_quat(c, "camera_description.orientation");
      out = std::move(d);
      return true;
    }
    case static_cast<std::int32_t>(DatasetType::asset): {
      AssetDescription d;
      d.name = str(c, "asset_description.name");
      d.type = c.i32("asset_description.type");
      d.id = c.i32("asset_description.id");
      const std::int32_t bodies =
          c.count("asset_description.rigid_body_count", min_rigid_body_description_bytes(l));
      for (std::int32_t i = 0; i < bodies && c.ok(); ++i) {
        d.rigid_bodies.push_back(read_rigid_body_description(c, l));
      }
      const std::int32_t markers = c.count("asset_description.marker_count", 1 + 4 + 12 + 4 + 2);
      for (std::int32_t i = 0; i < markers && c.ok(); ++i) {
        AssetMarkerDescription m;
        m.name = str(c, "asset_marker_description.name");
        m.id = c.i32("asset_marker_description.id");
        m.position = read_vec3(c, "asset_marker_description.position");
        m.size = c.f32("asset_marker_description.size");
        m.params = c.i16("asset_marker_description.params");
        d.markers.push_back(std::move(m));
      }
      out = std::move(d);
      return true;
    }
    default:
      return false;
  }
}

}  // namespace

Result<ModelDef> decode_model_def(std::span<const std::uint8_t> datagram, Version version,
                                  DecodeOptions options) {
  if (!version.supported()) {
    return Unexpected{check_version(version).error()};
  }
  auto opened = open_payload(datagram, MessageId::model_def, options);
  if (!opened) {
    return Unexpected{opened.error()};
  }
  Cursor& c = *opened;
  const Layout l{version};
  ModelDef def;
  const std::int32_t n = c.count("model_def.dataset_count", l.dataset_sizes() ? 8 : 4);
  def.datasets.reserve(static_cast<std::size_t>(std::min<std::int32_t>(n, 1024)));
  for (std::int32_t i = 0; i < n && c.ok(); ++i) {
    c.set_index(i);
    const std::size_t type_at = c.offset();
    const std::int32_t type = c.i32("dataset.type");
    if (!c.ok()) {
      break;
    }
    if (!l.dataset_sizes()) {
      Dataset d;
      if (!read_dataset(c, l, type, d)) {
        c.fail_at(ErrorKind::unknown_dataset, "dataset.type", type_at, type);
        break;
      }
      if (c.ok()) {
        def.datasets.push_back(std::move(d));
      }
      continue;
    }
    const std::size_t size_at = c.offset();
    const std::int32_t size = c.i32("dataset.size");
    if (!c.ok()) {
      break;
    }
    if (size < 0 || static_cast<std::size_t>(size) > c.remaining()) {
      c.fail_at(ErrorKind::bad_section_size, "dataset.size", size_at, size);
      break;
    }
    const auto usize = static_cast<std::size_t>(size);
    Cursor sub(std::span<const std::uint8_t>(c.here(), usize), c.offset());
    sub.set_index(i);
    Dataset d;
    if (read_dataset(sub, l, type, d)) {
      if (sub.ok() && options.strict && sub.remaining() != 0) {
        sub.fail_at(ErrorKind::bad_section_size, "dataset.size", size_at, size);
      }
    } else {
      // A type this decoder does not know: skipped by its size (the reason 4.1 added sizes).
      d = UnknownDataset{type, static_cast<std::uint32_t>(size), c.offset()};
    }
    c.adopt(sub);
    c.skip(usize, "dataset.size");
    if (c.ok()) {
      def.datasets.push_back(std::move(d));
    }
  }
  c.set_index(-1);
  finish(c, options, "model_def");
  if (!c.ok()) {
    return Unexpected{c.error()};
  }
  return def;
}

}  // namespace hoverlink::natnet
