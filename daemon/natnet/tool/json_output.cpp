#include "natnet/tool/json_output.hpp"

#include <cstdio>

namespace hoverlink::natnet::tool {

using nlohmann::json;

namespace {

json vec(const Vec3f& v) {
  return json::array({v.x, v.y, v.z});
}
json quat(const Quatf& q) {
  return json::array({q.qx, q.qy, q.qz, q.qw});
}
json vecs(const std::vector<Vec3f>& vs) {
  json a = json::array();
  for (const auto& v : vs) {
    a.push_back(vec(v));
  }
  return a;
}

json rigid_body(const RigidBody& rb) {
  json j = {{"id", rb.id},
            {"position", vec(rb.position)},
            {"orientation", quat(rb.orientation)},
            {"mean_error", rb.mean_error},
            {"params", rb.params},
            {"tracking_valid", rb.tracking_valid()}};
  if (!rb.markers.empty()) {
    json m = json::array();
    for (const auto& mk : rb.markers) {
      m.push_back({{"id", mk.id}, {"position", vec(mk.position)}, {"size", mk.size}});
    }
    j["markers"] = m;
  }
  return j;
}

json analog(const std::vector<AnalogDevice>& ds) {
  json a = json::array();
  for (const auto& d : ds) {
    a.push_back({{"id", d.id}, {"channels", d.channels}});
  }
  return a;
}

json rb_description(const RigidBodyDescription& d) {
  json markers = json::array();
  for (const auto& m : d.markers) {
    markers.push_back(
        {{"offset", vec(m.offset)}, {"active_label", m.active_label}, {"name", m.name}});
  }
  return {{"name", d.name},
          {"id", d.id},
          {"parent_id", d.parent_id},
          {"offset", vec(d.offset)},
          {"rotation_offset", quat(d.rotation_offset)},
          {"markers", markers}};
}

std::string hex(std::span<const std::uint8_t> b) {
  static const char* digits = "0123456789abcdef";
  std::string s;
  s.reserve(b.size() * 2);
  for (auto c : b) {
    s += digits[c >> 4];
    s += digits[c & 0xF];
  }
  return s;
}

// A NUL-terminated string inside a payload (or all of it when there is no NUL).
std::string c_text(std::span<const std::uint8_t> b) {
  std::string s(b.begin(), b.end());
  const auto nul = s.find('\0');
  return nul == std::string::npos ? s : s.substr(0, nul);
}

}  // namespace

json to_json(const ServerInfo& s) {
  json j = {{"app_name", s.app_name},
            {"app_version",
             std::to_string(s.app_version[0]) + "." + std::to_string(s.app_version[1]) + "." +
                 std::to_string(s.app_version[2]) + "." + std::to_string(s.app_version[3])},
            {"natnet_version", s.natnet_version.to_string()}};
  if (s.has_connection_info) {
    j["clock_frequency_hz"] = s.clock_frequency_hz;
    j["data_port"] = s.data_port;
    j["is_multicast"] = s.is_multicast;
    j["multicast_group"] =
        std::to_string(s.multicast_group[0]) + "." + std::to_string(s.multicast_group[1]) + "." +
        std::to_string(s.multicast_group[2]) + "." + std::to_string(s.multicast_group[3]);
  }
  return j;
}

json to_json(const FrameOfData& f) {
  json ms = json::array();
  for (const auto& m : f.marker_sets) {
    ms.push_back({{"name", m.name}, {"markers", vecs(m.markers)}});
  }
  json rbs = json::array();
  for (const auto& rb : f.rigid_bodies) {
    rbs.push_back(rigid_body(rb));
  }
  json sks = json::array();
  for (const auto& s : f.skeletons) {
    json bones = json::array();
    for (const auto& b : s.bones) {
      bones.push_back(rigid_body(b));
    }
    sks.push_back({{"id", s.id}, {"bones", bones}});
  }
  json assets = json::array();
  for (const auto& a : f.assets) {
    json bodies = json::array();
    for (const auto& rb : a.rigid_bodies) {
      bodies.push_back({{"id", rb.id},
                        {"position", vec(rb.position)},
                        {"orientation", quat(rb.orientation)},
                        {"mean_error", rb.mean_error},
                        {"params", rb.params}});
    }
    json markers = json::array();
    for (const auto& m : a.markers) {
      markers.push_back({{"id", m.id},
                         {"position", vec(m.position)},
                         {"size", m.size},
                         {"params", m.params},
                         {"residual", m.residual}});
    }
    assets.push_back({{"id", a.id}, {"rigid_bodies", bodies}, {"markers", markers}});
  }
  json lms = json::array();
  for (const auto& m : f.labeled_markers) {
    lms.push_back({{"id", m.id},
                   {"model_id", m.model_id()},
                   {"marker_id", m.marker_id()},
                   {"position", vec(m.position)},
                   {"size", m.size},
                   {"params", m.params},
                   {"occluded", (m.params & marker_flags::occluded) != 0},
                   {"point_cloud_solved", (m.params & marker_flags::point_cloud_solved) != 0},
                   {"model_solved", (m.params & marker_flags::model_solved) != 0},
                   {"has_model", (m.params & marker_flags::has_model) != 0},
                   {"unlabeled", (m.params & marker_flags::unlabeled) != 0},
                   {"active", (m.params & marker_flags::active) != 0},
                   {"residual", m.residual}});
  }
  const FrameSuffix& s = f.suffix;
  return {{"frame_number", f.frame_number},
          {"marker_sets", ms},
          {"legacy_markers", vecs(f.legacy_markers)},
          {"rigid_bodies", rbs},
          {"skeletons", sks},
          {"assets", assets},
          {"labeled_markers", lms},
          {"force_plates", analog(f.force_plates)},
          {"devices", analog(f.devices)},
          {"latency", s.latency},
          {"timecode", s.timecode},
          {"timecode_subframe", s.timecode_subframe},
          {"timestamp", s.timestamp},
          {"camera_mid_exposure", s.camera_mid_exposure},
          {"camera_data_received", s.camera_data_received},
          {"transmit", s.transmit},
          {"precision_timestamp_s", s.precision_timestamp_s},
          {"precision_timestamp_frac", s.precision_timestamp_frac},
          {"params", s.params},
          {"recording", (s.params & frame_flags::recording) != 0},
          {"models_changed", s.models_changed()}};
}

json to_json(const ModelDef& d) {
  json a = json::array();
  for (const auto& ds : d.datasets) {
    std::visit(
        [&](const auto& x) {
          using T = std::decay_t<decltype(x)>;
          if constexpr (std::is_same_v<T, MarkerSetDescription>) {
            a.push_back({{"type", "marker_set"}, {"name", x.name}, {"markers", x.marker_names}});
          } else if constexpr (std::is_same_v<T, RigidBodyDescription>) {
            json j = rb_description(x);
            j["type"] = "rigid_body";
            a.push_back(j);
          } else if constexpr (std::is_same_v<T, SkeletonDescription>) {
            json bones = json::array();
            for (const auto& b : x.bones) {
              bones.push_back(rb_description(b));
            }
            a.push_back({{"type", "skeleton"}, {"name", x.name}, {"id", x.id}, {"bones", bones}});
          } else if constexpr (std::is_same_v<T, ForcePlateDescription>) {
            a.push_back({{"type", "force_plate"},
                         {"id", x.id},
                         {"serial_number", x.serial_number},
                         {"width", x.width},
                         {"length", x.length},
                         {"origin", vec(x.origin)},
                         {"calibration_matrix", x.calibration_matrix},
                         {"corners", x.corners},
                         {"plate_type", x.plate_type},
                         {"channel_data_type", x.channel_data_type},
                         {"channels", x.channel_names}});
          } else if constexpr (std::is_same_v<T, DeviceDescription>) {
            a.push_back({{"type", "device"},
                         {"id", x.id},
                         {"name", x.name},
                         {"serial_number", x.serial_number},
                         {"device_type", x.device_type},
                         {"channel_data_type", x.channel_data_type},
                         {"channels", x.channel_names}});
          } else if constexpr (std::is_same_v<T, CameraDescription>) {
            a.push_back({{"type", "camera"},
                         {"name", x.name},
                         {"position", vec(x.position)},
                         {"orientation", quat(x.orientation)}});
          } else if constexpr (std::is_same_v<T, AssetDescription>) {
            json bodies = json::array();
            for (const auto& b : x.rigid_bodies) {
              bodies.push_back(rb_description(b));
            }
            json markers = json::array();
            for (const auto& m : x.markers) {
              markers.push_back({{"name", m.name},
                                 {"id", m.id},
                                 {"position", vec(m.position)},
                                 {"size", m.size},
                                 {"params", m.params}});
            }
            a.push_back({{"type", "asset"},
                         {"name", x.name},
                         {"asset_type", x.type},
                         {"id", x.id},
                         {"rigid_bodies", bodies},
                         {"markers", markers}});
          } else {
            a.push_back(
                {{"type", "unknown"}, {"type_id", x.type}, {"size", x.size}, {"offset", x.offset}});
          }
        },
        ds);
  }
  return {{"datasets", a}};
}

json to_json(const ParseError& e) {
  return {{"kind", std::string(to_string(e.kind))},
          {"field", e.field},
          {"index", e.index},
          {"offset", e.offset},
          {"detail", e.detail},
          {"message", e.message()}};
}

json to_json(const RigidBodySample& s, std::chrono::steady_clock::time_point epoch) {
  using std::chrono::duration;
  return {{"id", s.id},
          {"name", std::string(s.name)},
          {"frame_number", s.frame_number},
          {"position", vec(s.position)},
          {"orientation", quat(s.orientation)},
          {"tracking_valid", s.tracking_valid},
          {"mean_error", s.mean_error},
          {"mid_exposure_s", duration<double>(s.mid_exposure - epoch).count()},
          {"received_s", duration<double>(s.received - epoch).count()},
          {"system_latency_s", duration<double>(s.system_latency).count()},
          {"latency_source", to_string(s.latency_source)}};
}

json PacketDumper::error(json j, const ParseError& e) {
  ++errors_;
  j["error"] = to_json(e);
  return j;
}

json PacketDumper::dump(std::span<const std::uint8_t> d, const std::string& source) {
  json j = {{"source", source}, {"size", d.size()}};
  auto h = decode_header(d, options_);
  if (d.size() >= 2) {
    const auto id = static_cast<std::uint16_t>(d[0] | (d[1] << 8));
    j["message_id"] = id;
    j["message"] = to_string(static_cast<MessageId>(id));
  }
  if (!h) {
    return error(j, h.error());
  }
  const auto payload = d.subspan(kHeaderBytes, h->payload_bytes);
  switch (h->id()) {
    case MessageId::server_info: {
      auto s = decode_server_info(d, options_);
      if (!s) {
        return error(j, s.error());
      }
      seen_ = s->natnet_version;
      j["server_info"] = to_json(*s);
      return j;
    }
    case MessageId::model_def:
    case MessageId::frame_of_data: {
      const auto v = version();
      if (!v) {
        ++errors_;
        j["error"] = {
            {"kind", "unknown_version"},
            {"message", "no SERVERINFO seen yet and no --version given: cannot choose a layout"}};
        return j;
      }
      j["natnet_version"] = v->to_string();
      if (h->id() == MessageId::model_def) {
        auto m = decode_model_def(d, *v, options_);
        if (!m) {
          return error(j, m.error());
        }
        j["model_def"] = to_json(*m);
      } else {
        auto f = decode_frame(d, *v, options_);
        if (!f) {
          return error(j, f.error());
        }
        j["frame"] = to_json(*f);
      }
      return j;
    }
    case MessageId::connect:
      if (payload.size() >= 264) {
        j["connect"] = {
            {"client_name", c_text(payload.first(256))},
            {"natnet_version",
             Version{payload[260], payload[261], payload[262], payload[263]}.to_string()}};
      } else {
        j["connect"] = {{"payload", hex(payload)}};
      }
      return j;
    case MessageId::request:
    case MessageId::message_string:
      j["text"] = c_text(payload);
      return j;
    case MessageId::response:
      if (payload.size() == 4) {
        std::int32_t v = 0;
        std::memcpy(&v, payload.data(), 4);
        j["response"] = v;
      } else {
        j["response"] = c_text(payload);
      }
      return j;
    default:
      if (!payload.empty()) {
        j["payload"] = hex(payload);
      }
      return j;
  }
}

std::string line(const json& j) {
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

}  // namespace hoverlink::natnet::tool
