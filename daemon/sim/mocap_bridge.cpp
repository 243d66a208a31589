#include "sim/mocap_bridge.hpp"

#include <algorithm>
#include <cmath>

#include "natnet/parser.hpp"

namespace hoverlink::sim {

std::chrono::nanoseconds to_duration(double t_s) {
  return std::chrono::nanoseconds(static_cast<std::int64_t>(std::llround(t_s * 1e9)));
}

double to_seconds(std::chrono::nanoseconds d) {
  return static_cast<double>(d.count()) * 1e-9;
}

MotivePose to_motive(estimation::MotiveUpAxis up, const Eigen::Vector3d& p_world,
                     const Eigen::Quaterniond& q_world) {
  // R_WM maps Motive into the project frame; its inverse maps back (a rotation, never a swap).
  const Eigen::Vector3d p = estimation::motive_to_world_rotation(up).transpose() * p_world;
  const Eigen::Quaterniond r = estimation::motive_to_world_quaternion(up);
  Eigen::Quaterniond q = r.conjugate() * q_world * r;
  q.normalize();
  MotivePose m;
  m.position = {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())};
  m.orientation = {static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z()),
                   static_cast<float>(q.w())};
  return m;
}

void set_frame_latencies(natnet::FrameBuilder& builder, double exposure_s, double transmit_s) {
  const auto total = to_duration(std::max(0.0, transmit_s - exposure_s));
  const auto to_transmit =
      std::min<std::chrono::nanoseconds>(std::chrono::microseconds(1500), total / 2);
  builder.set_latencies(total - to_transmit, to_transmit);
}

MocapBridge::MocapBridge(natnet::Version version, estimation::MotiveUpAxis up,
                         std::int32_t rigid_body_id, std::string rigid_body_name)
    : builder_(version), up_(up), id_(rigid_body_id) {
  builder_.add_rigid_body(id_, std::move(rigid_body_name));
  bytes_.reserve(1024);
}

std::optional<estimation::PoseSample> MocapBridge::transfer(const MocapSample& frame,
                                                            double receive_s) {
  // Motive side: the pose in Motive axes, the frame number (dropped frames leave gaps), the
  // exposure-to-transmit latency, transmitted at the delivery time.
  const MotivePose m = to_motive(up_, frame.position_m, frame.attitude);
  builder_.set_rigid_body(id_, m.position, m.orientation, frame.tracking_valid);
  builder_.set_next_frame_number(static_cast<std::int32_t>(frame.frame + 1));
  set_frame_latencies(builder_, frame.exposure_s, frame.delivery_s);
  if (builder_.encode_next_frame(to_duration(frame.delivery_s), bytes_) !=
      natnet::EncodeStatus::ok) {
    ++stats_.encode_failures;
    return std::nullopt;
  }
  ++stats_.frames_encoded;
  stats_.bytes += bytes_.size();

  // Ground side: what the daemon's client does with the datagram.
  const auto info = natnet::scan_frame(bytes_, builder_.version());
  if (!info) {
    ++stats_.parse_errors;
    return std::nullopt;
  }
  const auto received = std::chrono::steady_clock::time_point(
      std::chrono::duration_cast<std::chrono::steady_clock::duration>(to_duration(receive_s)));
  const auto time = natnet::map_exposure_time(info->suffix, builder_.version(),
                                              builder_.clock_frequency_hz(), received);
  if (time.source == natnet::LatencySource::none) {
    ++stats_.latency_unmapped;
  }
  std::optional<estimation::PoseSample> out;
  natnet::for_each_rigid_body(bytes_, *info, [&](const natnet::RigidBodyView& body) {
    if (body.id != id_) {
      return;
    }
    const bool valid = natnet::tracking_valid(body, builder_.version());
    const Eigen::Vector3d p(body.position.x, body.position.y, body.position.z);
    const Eigen::Quaterniond q(body.orientation.qw, body.orientation.qx, body.orientation.qy,
                               body.orientation.qz);
    out = estimation::PoseSample::from_motive(up_, to_seconds(time.mid_exposure.time_since_epoch()),
                                              p, q, valid);
    ++stats_.samples;
    if (!valid) {
      ++stats_.untracked_samples;
    }
  });
  return out;
}

}  // namespace hoverlink::sim
