#include "natnet/encoder.hpp"

#include <algorithm>
#include <cstring>

#include "natnet/cursor.hpp"

namespace hoverlink::natnet {

namespace {

void vec3(Writer& w, const Vec3f& v) {
  w.f32(v.x);
  w.f32(v.y);
  w.f32(v.z);
}
void quat(Writer& w, const Quatf& q) {
  w.f32(q.qx);
  w.f32(q.qy);
  w.f32(q.qz);
  w.f32(q.qw);
}

// Starts a datagram: header with the payload size patched by finish().
std::size_t begin(Writer& w, MessageId id) {
  w.u16(static_cast<std::uint16_t>(id));
  const std::size_t at = w.size();
  w.u16(0);
  return at;
}
EncodeStatus finish(Writer& w, std::size_t size_at, std::vector<std::uint8_t>& out) {
  if (out.size() > kMaxPacketBytes) {
    out.clear();
    return EncodeStatus::too_large;
  }
  w.patch16(size_at, static_cast<std::uint16_t>(out.size() - kHeaderBytes));
  return EncodeStatus::ok;
}

// A frame section: count, then (4.1+) the byte size of what follows, then the elements.
template <class Body>
void section(Writer& w, const Layout& l, std::size_t count, Body&& body) {
  w.count(count);
  if (!l.section_sizes()) {
    body();
    return;
  }
  const std::size_t size_at = w.placeholder32();
  const std::size_t start = w.size();
  body();
  w.patch32(size_at, static_cast<std::int32_t>(w.size() - start));
}

void rigid_body(Writer& w, const Layout& l, const RigidBody& rb) {
  w.i32(rb.id);
  vec3(w, rb.position);
  quat(w, rb.orientation);
  if (l.rigid_body_markers()) {
    w.count(rb.markers.size());
    for (const auto& m : rb.markers) {
      vec3(w, m.position);
    }
    for (const auto& m : rb.markers) {
      w.i32(m.id);
    }
    for (const auto& m : rb.markers) {
      w.f32(m.size);
    }
  }
  w.f32(rb.mean_error);
  if (l.rigid_body_params()) {
    w.i16(rb.params);
  }
}

void analog(Writer& w, const std::vector<AnalogDevice>& devices) {
  for (const auto& d : devices) {
    w.i32(d.id);
    w.count(d.channels.size());
    for (const auto& ch : d.channels) {
      w.count(ch.size());
      for (float s : ch) {
        w.f32(s);
      }
    }
  }
}

void rigid_body_description(Writer& w, const Layout& l, const RigidBodyDescription& d) {
  w.cstring(d.name);
  w.i32(d.id);
  w.i32(d.parent_id);
  vec3(w, d.offset);
  if (l.description_rotation()) {
    quat(w, d.rotation_offset);
  }
  if (l.description_markers()) {
    w.count(d.markers.size());
    for (const auto& m : d.markers) {
      vec3(w, m.offset);
    }
    for (const auto& m : d.markers) {
      w.i32(m.active_label);
    }
    if (l.description_marker_names()) {
      for (const auto& m : d.markers) {
        w.cstring(m.name);
      }
    }
  }
}

void names(Writer& w, const std::vector<std::string>& list) {
  w.count(list.size());
  for (const auto& n : list) {
    w.cstring(n);
  }
}

struct DatasetWriter {
  Writer& w;
  const Layout& l;
  void operator()(const MarkerSetDescription& d) const {
    w.cstring(d.name);
    names(w, d.marker_names);
  }
  void operator()(const RigidBodyDescription& d) const { rigid_body_description(w, l, d); }
  void operator()(const SkeletonDescription& d) const {
    w.cstring(d.name);
    w.i32(d.id);
    w.count(d.bones.size());
    for (const auto& b : d.bones) {
      rigid_body_description(w, l, b);
    }
  }
  void operator()(const ForcePlateDescription& d) const {
    w.i32(d.id);
    w.cstring(d.serial_number);
    w.f32(d.width);
    w.f32(d.length);
    vec3(w, d.origin);
    for (float v : d.calibration_matrix) {
      w.f32(v);
    }
    for (float v : d.corners) {
      w.f32(v);
    }
    w.i32(d.plate_type);
    w.i32(d.channel_data_type);
    names(w, d.channel_names);
  }
  void operator()(const DeviceDescription& d) const {
    w.i32(d.id);
    w.cstring(d.name);
    w.cstring(d.serial_number);
    w.i32(d.device_type);
    w.i32(d.channel_data_type);
    names(w, d.channel_names);
  }
  void operator()(const CameraDescription& d) const {
    w.cstring(d.name);
    vec3(w, d.position);
    quat(w, d.orientation);
  }
  void operator()(const AssetDescription& d) const {
    w.cstring(d.name);
    w.i32(d.type);
    w.i32(d.id);
    w.count(d.rigid_bodies.size());
    for (const auto& rb : d.rigid_bodies) {
      rigid_body_description(w, l, rb);
    }
    w.count(d.markers.size());
    for (const auto& m : d.markers) {
      w.cstring(m.name);
      w.i32(m.id);
      vec3(w, m.position);
      w.f32(m.size);
      w.i16(m.params);
    }
  }
  void operator()(const UnknownDataset& d) const {
    // Content unknown: emitted as `size` zero bytes (tests use this to build such packets).
    for (std::uint32_t i = 0; i < d.size; ++i) {
      w.u8(0);
    }
  }
};

std::int32_t dataset_type(const Dataset& d) {
  if (const auto* u = std::get_if<UnknownDataset>(&d)) {
    return u->type;
  }
  return static_cast<std::int32_t>(d.index());  // variant order follows DatasetType
}

}  // namespace

EncodeStatus encode_frame(const FrameOfData& f, Version version, std::vector<std::uint8_t>& out) {
  out.clear();
  if (!version.supported()) {
    return EncodeStatus::unsupported_version;
  }
  const Layout l{version};
  Writer w(out);
  const std::size_t size_at = begin(w, MessageId::frame_of_data);
  w.i32(f.frame_number);
  section(w, l, f.marker_sets.size(), [&] {
    for (const auto& ms : f.marker_sets) {
      w.cstring(ms.name);
      w.count(ms.markers.size());
      for (const auto& m : ms.markers) {
        vec3(w, m);
      }
    }
  });
  section(w, l, f.legacy_markers.size(), [&] {
    for (const auto& m : f.legacy_markers) {
      vec3(w, m);
    }
  });
  section(w, l, f.rigid_bodies.size(), [&] {
    for (const auto& rb : f.rigid_bodies) {
      rigid_body(w, l, rb);
    }
  });
  section(w, l, f.skeletons.size(), [&] {
    for (const auto& s : f.skeletons) {
      w.i32(s.id);
      w.count(s.bones.size());
      for (const auto& b : s.bones) {
        rigid_body(w, l, b);
      }
    }
  });
  if (l.assets()) {
    section(w, l, f.assets.size(), [&] {
      for (const auto& a : f.assets) {
        w.i32(a.id);
        w.count(a.rigid_bodies.size());
        for (const auto& rb : a.rigid_bodies) {
          w.i32(rb.id);
          vec3(w, rb.position);
          quat(w, rb.orientation);
          w.f32(rb.mean_error);
          w.i16(rb.params);
        }
        w.count(a.markers.size());
        for (const auto& m : a.markers) {
          w.i32(m.id);
          vec3(w, m.position);
          w.f32(m.size);
          w.i16(m.params);
          w.f32(m.residual);
        }
      }
    });
  }
  section(w, l, f.labeled_markers.size(), [&] {
    for (const auto& m : f.labeled_markers) {
      w.i32(m.id);
      vec3(w, m.position);
      w.f32(m.size);
      if (l.labeled_marker_params()) {
        w.i16(m.params);
      }
      if (l.labeled_marker_residual()) {
        w.f32(m.residual);
      }
    }
  });
  if (l.force_plates()) {
    section(w, l, f.force_plates.size(), [&] { analog(w, f.force_plates); });
  }
  if (l.devices()) {
    section(w, l, f.devices.size(), [&] { analog(w, f.devices); });
  }
  const FrameSuffix& s = f.suffix;
  if (l.latency_field()) {
    w.f32(s.latency);
  }
  w.u32(s.timecode);
  w.u32(s.timecode_subframe);
  if (l.timestamp_float()) {
    w.f32(static_cast<float>(s.timestamp));
  } else if (l.timestamp_double()) {
    w.f64(s.timestamp);
  }
  if (l.high_res_stamps()) {
    w.u64(s.camera_mid_exposure);
    w.u64(s.camera_data_received);
    w.u64(s.transmit);
  }
  if (l.precision_timestamp()) {
    w.u32(s.precision_timestamp_s);
    w.u32(s.precision_timestamp_frac);
  }
  if (l.frame_params()) {
    w.i16(s.params);
  }
  w.i32(0);  // end-of-data tag
  return finish(w, size_at, out);
}

EncodeStatus encode_model_def(const ModelDef& def, Version version,
                              std::vector<std::uint8_t>& out) {
  out.clear();
  if (!version.supported()) {
    return EncodeStatus::unsupported_version;
  }
  const Layout l{version};
  Writer w(out);
  const std::size_t size_at = begin(w, MessageId::model_def);
  // Datasets this version cannot carry are left out (see normalized()); an UnknownDataset is
  // carried (as zero bytes of its size) where dataset sizes let a reader skip it.
  auto carried = [&](const Dataset& d) {
    if (std::holds_alternative<UnknownDataset>(d)) {
      return l.dataset_sizes();
    }
    if (std::holds_alternative<ForcePlateDescription>(d) ||
        std::holds_alternative<DeviceDescription>(d)) {
      return l.plate_and_device_descriptions();
    }
    return true;
  };
  w.count(
      static_cast<std::size_t>(std::count_if(def.datasets.begin(), def.datasets.end(), carried)));
  for (const auto& d : def.datasets) {
    if (!carried(d)) {
      continue;
    }
    w.i32(dataset_type(d));
    if (l.dataset_sizes()) {
      const std::size_t at = w.placeholder32();
      const std::size_t start = w.size();
      std::visit(DatasetWriter{w, l}, d);
      w.patch32(at, static_cast<std::int32_t>(w.size() - start));
    } else {
      std::visit(DatasetWriter{w, l}, d);
    }
  }
  return finish(w, size_at, out);
}

EncodeStatus encode_server_info(const ServerInfo& info, std::vector<std::uint8_t>& out) {
  out.clear();
  Writer w(out);
  const std::size_t size_at = begin(w, MessageId::server_info);
  std::uint8_t name[256] = {};
  // At most 255 bytes: the zero-initialised 256th stays the terminator.
  std::copy_n(info.app_name.begin(), std::min<std::size_t>(info.app_name.size(), 255), name);
  w.raw(name);
  for (auto b : info.app_version) {
    w.u8(b);
  }
  w.u8(info.natnet_version.major);
  w.u8(info.natnet_version.minor);
  w.u8(info.natnet_version.build);
  w.u8(info.natnet_version.revision);
  if (Layout{info.natnet_version}.connection_info()) {
    w.u64(info.clock_frequency_hz);
    w.u16(info.data_port);
    w.u8(info.is_multicast ? 1 : 0);
    for (auto b : info.multicast_group) {
      w.u8(b);
    }
  }
  return finish(w, size_at, out);
}

EncodeStatus encode_message(MessageId id, std::span<const std::uint8_t> payload,
                            std::vector<std::uint8_t>& out) {
  out.clear();
  Writer w(out);
  const std::size_t size_at = begin(w, id);
  w.raw(payload);
  return finish(w, size_at, out);
}

EncodeStatus encode_connect(std::string_view client_name, Version natnet_version,
                            std::vector<std::uint8_t>& out) {
  std::uint8_t payload[264] = {};
  std::memcpy(payload, client_name.data(), std::min<std::size_t>(client_name.size(), 255));
  payload[256] = 0;  // client application version 0.1.0.0
  payload[257] = 1;
  payload[260] = natnet_version.major;
  payload[261] = natnet_version.minor;
  payload[262] = natnet_version.build;
  payload[263] = natnet_version.revision;
  return encode_message(MessageId::connect, payload, out);
}

FrameOfData normalized(const FrameOfData& frame, Version version) {
  const Layout l{version};
  FrameOfData f = frame;
  auto fix_body = [&](RigidBody& rb) {
    if (!l.rigid_body_markers()) {
      rb.markers.clear();
    }
    if (!l.rigid_body_params()) {
      rb.params = 0;
    }
  };
  for (auto& rb : f.rigid_bodies) {
    fix_body(rb);
  }
  for (auto& s : f.skeletons) {
    for (auto& b : s.bones) {
      fix_body(b);
    }
  }
  if (!l.assets()) {
    f.assets.clear();
  }
  for (auto& m : f.labeled_markers) {
    if (!l.labeled_marker_params()) {
      m.params = 0;
    }
    if (!l.labeled_marker_residual()) {
      m.residual = 0;
    }
  }
  if (!l.force_plates()) {
    f.force_plates.clear();
  }
  if (!l.devices()) {
    f.devices.clear();
  }
  FrameSuffix& s = f.suffix;
  if (!l.latency_field()) {
    s.latency = 0;
  }
  if (l.timestamp_float()) {
    s.timestamp = static_cast<double>(static_cast<float>(s.timestamp));
  } else if (!l.timestamp_double()) {
    s.timestamp = 0;
  }
  if (!l.high_res_stamps()) {
    s.camera_mid_exposure = s.camera_data_received = s.transmit = 0;
  }
  if (!l.precision_timestamp()) {
    s.precision_timestamp_s = s.precision_timestamp_frac = 0;
  }
  if (!l.frame_params()) {
    s.params = 0;
  }
  return f;
}

ModelDef normalized(const ModelDef& def, Version version) {
  const Layout l{version};
  ModelDef out;
  auto fix_rb = [&](RigidBodyDescription& d) {
    if (!l.description_rotation()) {
      d.rotation_offset = Quatf{};
    }
    if (!l.description_markers()) {
      d.markers.clear();
    }
    if (!l.description_marker_names()) {
      for (auto& m : d.markers) {
        m.name.clear();
      }
    }
  };
  for (const auto& d : def.datasets) {
    Dataset copy = d;
    if (std::holds_alternative<UnknownDataset>(copy)) {
      continue;  // cannot be carried without dataset sizes, and decodes as itself only in 4.1+
    }
    if ((std::holds_alternative<ForcePlateDescription>(copy) ||
         std::holds_alternative<DeviceDescription>(copy)) &&
        !l.plate_and_device_descriptions()) {
      continue;
    }
    if (auto* rb = std::get_if<RigidBodyDescription>(&copy)) {
      fix_rb(*rb);
    } else if (auto* sk = std::get_if<SkeletonDescription>(&copy)) {
      for (auto& b : sk->bones) {
        fix_rb(b);
      }
    } else if (auto* a = std::get_if<AssetDescription>(&copy)) {
      for (auto& b : a->rigid_bodies) {
        fix_rb(b);
      }
    }
    out.datasets.push_back(std::move(copy));
  }
  return out;
}

}  // namespace hoverlink::natnet
