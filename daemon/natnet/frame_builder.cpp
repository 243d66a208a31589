#include "natnet/frame_builder.hpp"

#include <algorithm>
#include <cmath>

namespace hoverlink::natnet {

namespace {

// v rotated by the unit quaternion q (v' = q v q*).
Vec3f rotate(const Quatf& q, const Vec3f& v) {
  // t = 2 * cross(q.xyz, v); v' = v + w t + cross(q.xyz, t)
  const float tx = 2.0F * (q.qy * v.z - q.qz * v.y);
  const float ty = 2.0F * (q.qz * v.x - q.qx * v.z);
  const float tz = 2.0F * (q.qx * v.y - q.qy * v.x);
  return Vec3f{v.x + q.qw * tx + (q.qy * tz - q.qz * ty), v.y + q.qw * ty + (q.qz * tx - q.qx * tz),
               v.z + q.qw * tz + (q.qx * ty - q.qy * tx)};
}

}  // namespace

FrameBuilder::FrameBuilder(Version version, std::uint64_t clock_frequency_hz)
    : version_(version), clock_hz_(clock_frequency_hz == 0 ? 10'000'000 : clock_frequency_hz) {}

void FrameBuilder::add_rigid_body(std::int32_t id, std::string name,
                                  std::vector<Vec3f> marker_offsets) {
  if (marker_offsets.empty()) {
    marker_offsets = {{0.05F, 0.0F, 0.0F}, {-0.025F, 0.0F, 0.0433F}, {-0.025F, 0.0F, -0.0433F}};
  }
  remove_rigid_body(id);
  SceneRigidBody rb;
  rb.id = id;
  rb.name = std::move(name);
  rb.marker_offsets = std::move(marker_offsets);
  bodies_.push_back(std::move(rb));
  models_changed_ = true;
}

bool FrameBuilder::remove_rigid_body(std::int32_t id) {
  const auto it =
      std::find_if(bodies_.begin(), bodies_.end(), [&](const auto& b) { return b.id == id; });
  if (it == bodies_.end()) {
    return false;
  }
  bodies_.erase(it);
  models_changed_ = true;
  return true;
}

bool FrameBuilder::set_rigid_body(std::int32_t id, Vec3f position, Quatf orientation, bool valid,
                                  std::optional<float> mean_error) {
  for (auto& b : bodies_) {
    if (b.id == id) {
      b.position = position;
      b.orientation = orientation;
      b.tracking_valid = valid;
      if (mean_error) {
        b.mean_error = *mean_error;
      }
      return true;
    }
  }
  return false;
}

void FrameBuilder::set_latencies(std::chrono::nanoseconds exposure_to_received,
                                 std::chrono::nanoseconds received_to_transmit) {
  exposure_to_received_ = exposure_to_received;
  received_to_transmit_ = received_to_transmit;
}

std::uint64_t FrameBuilder::ticks(std::chrono::nanoseconds t) const {
  if (t.count() <= 0) {
    return 0;
  }
  const auto ns = static_cast<std::uint64_t>(t.count());
  const std::uint64_t s = ns / 1'000'000'000ULL;
  const std::uint64_t rest = ns % 1'000'000'000ULL;
  return s * clock_hz_ + static_cast<std::uint64_t>(static_cast<long double>(rest) *
                                                    static_cast<long double>(clock_hz_) / 1e9L);
}

ServerInfo FrameBuilder::server_info(std::uint16_t data_port, bool multicast,
                                     std::array<std::uint8_t, 4> group, std::string app_name,
                                     std::array<std::uint8_t, 4> app_version) const {
  ServerInfo s;
  s.app_name = std::move(app_name);
  s.app_version = app_version;
  s.natnet_version = version_;
  if (Layout{version_}.connection_info()) {
    s.has_connection_info = true;
    s.clock_frequency_hz = clock_hz_;
    s.data_port = data_port;
    s.is_multicast = multicast;
    s.multicast_group = group;
  }
  return s;
}

ModelDef FrameBuilder::model_def() const {
  ModelDef def;
  MarkerSetDescription all;
  all.name = "all";
  for (const auto& b : bodies_) {
    MarkerSetDescription ms;
    ms.name = b.name;
    for (std::size_t i = 0; i < b.marker_offsets.size(); ++i) {
      const std::string marker = b.name + "_" + std::to_string(i + 1);
      ms.marker_names.push_back(marker);
      all.marker_names.push_back(marker);
    }
    def.datasets.emplace_back(std::move(ms));
  }
  def.datasets.insert(def.datasets.begin(), Dataset(std::move(all)));
  for (const auto& b : bodies_) {
    RigidBodyDescription d;
    d.name = b.name;
    d.id = b.id;
    d.parent_id = -1;
    for (std::size_t i = 0; i < b.marker_offsets.size(); ++i) {
      d.markers.push_back(
          RigidBodyMarkerDescription{b.marker_offsets[i], 0, "Marker" + std::to_string(i + 1)});
    }
    def.datasets.emplace_back(std::move(d));
  }
  return normalized(def, version_);
}

FrameOfData FrameBuilder::next_frame(std::chrono::nanoseconds transmit_time) {
  FrameOfData& f = frame_;
  f.frame_number = next_frame_++;
  f.marker_sets.resize(bodies_.size() + 1);
  f.marker_sets[0].name = "all";
  f.marker_sets[0].markers.clear();
  f.legacy_markers.clear();
  f.rigid_bodies.resize(bodies_.size());
  f.labeled_markers.clear();
  const Layout l{version_};
  for (std::size_t i = 0; i < bodies_.size(); ++i) {
    const SceneRigidBody& b = bodies_[i];
    MarkerSet& ms = f.marker_sets[i + 1];
    ms.name = b.name;
    ms.markers.clear();
    RigidBody& rb = f.rigid_bodies[i];
    rb.id = b.id;
    rb.markers.clear();
    if (b.tracking_valid) {
      rb.position = b.position;
      rb.orientation = b.orientation;
      rb.mean_error = b.mean_error;
      rb.params = rigid_body_flags::tracking_valid;
    } else {
      // What Motive sends for a body it lost: zeros, flag clear.
      rb.position = Vec3f{};
      rb.orientation = Quatf{0, 0, 0, 0};
      rb.mean_error = 0;
      rb.params = 0;
    }
    for (std::size_t m = 0; m < b.marker_offsets.size(); ++m) {
      const Vec3f r = rotate(b.orientation, b.marker_offsets[m]);
      const Vec3f p{b.position.x + r.x, b.position.y + r.y, b.position.z + r.z};
      const auto marker_id = static_cast<std::int32_t>(m + 1);
      if (b.tracking_valid) {
        ms.markers.push_back(p);
        f.marker_sets[0].markers.push_back(p);
        if (l.rigid_body_markers()) {
          rb.markers.push_back(RigidBodyMarker{p, marker_id, 0.014F});
        }
      }
      LabeledMarker lm;
      lm.id = static_cast<std::int32_t>((static_cast<std::uint32_t>(b.id) << 16) |
                                        static_cast<std::uint32_t>(marker_id));
      lm.position = b.tracking_valid ? p : Vec3f{};
      lm.size = 0.014F;
      lm.params =
          b.tracking_valid
              ? static_cast<std::int16_t>(marker_flags::model_solved | marker_flags::has_model)
              : static_cast<std::int16_t>(marker_flags::occluded | marker_flags::has_model);
      lm.residual = b.tracking_valid ? 0.0001F : 0.0F;
      f.labeled_markers.push_back(lm);
    }
  }
  f.skeletons.clear();
  f.assets.clear();
  f.force_plates.clear();
  f.devices.clear();
  FrameSuffix& s = f.suffix;
  const auto exposure = transmit_time - exposure_to_received_ - received_to_transmit_;
  const auto received = transmit_time - received_to_transmit_;
  s = FrameSuffix{};
  s.latency = static_cast<float>(
      std::chrono::duration<double>(exposure_to_received_ + received_to_transmit_).count());
  s.timestamp = std::chrono::duration<double>(exposure).count();
  s.camera_mid_exposure = ticks(exposure);
  s.camera_data_received = ticks(received);
  s.transmit = ticks(transmit_time);
  s.params = static_cast<std::int16_t>((recording_ ? frame_flags::recording : 0) |
                                       (models_changed_ ? frame_flags::models_changed : 0) |
                                       (l.v.major >= 4 ? frame_flags::live : 0));
  models_changed_ = false;
  f = normalized(f, version_);
  return f;
}

EncodeStatus FrameBuilder::encode_next_frame(std::chrono::nanoseconds transmit_time,
                                             std::vector<std::uint8_t>& out) {
  const FrameOfData& f = next_frame(transmit_time);
  return encode_frame(f, version_, out);
}

}  // namespace hoverlink::natnet
