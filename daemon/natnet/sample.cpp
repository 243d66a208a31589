#include "natnet/sample.hpp"

#include <cmath>

namespace hoverlink::natnet {

const char* to_string(LatencySource s) {
  switch (s) {
    case LatencySource::high_res_ticks:
      return "high_res_ticks";
    case LatencySource::latency_field:
      return "latency_field";
    case LatencySource::none:
      return "none";
  }
  return "none";
}

std::chrono::nanoseconds ticks_to_duration(std::uint64_t ticks, std::uint64_t hz) {
  if (hz == 0) {
    return std::chrono::nanoseconds(0);
  }
  const std::uint64_t whole = ticks / hz;
  const std::uint64_t rest = ticks % hz;
  // rest < hz, so rest * 1e9 fits in 64 bits for hz < 1.8e10 (real servers: 10 MHz to 3 GHz).
  const auto frac = hz < 18'000'000'000ULL
                        ? static_cast<std::int64_t>(rest * 1'000'000'000ULL / hz)
                        : static_cast<std::int64_t>(static_cast<long double>(rest) * 1e9L /
                                                    static_cast<long double>(hz));
  return std::chrono::seconds(static_cast<std::int64_t>(whole)) + std::chrono::nanoseconds(frac);
}

ExposureTime map_exposure_time(const FrameSuffix& s, Version version, std::uint64_t hz,
                               std::chrono::steady_clock::time_point received) {
  ExposureTime t;
  t.mid_exposure = received;
  const Layout l{version};
  if (l.high_res_stamps()) {
    if (hz == 0 || s.transmit < s.camera_mid_exposure || s.camera_mid_exposure == 0) {
      return t;
    }
    const auto latency = ticks_to_duration(s.transmit - s.camera_mid_exposure, hz);
    if (latency > kMaxPlausibleLatency) {
      return t;
    }
    t.system_latency = latency;
    if (s.transmit >= s.camera_data_received && s.camera_data_received >= s.camera_mid_exposure) {
      t.software_latency = ticks_to_duration(s.transmit - s.camera_data_received, hz);
    }
    t.source = LatencySource::high_res_ticks;
  } else {
    const double latency_s = static_cast<double>(s.latency);
    if (!(latency_s >= 0.0 && latency_s <= 0.5)) {  // also rejects NaN
      return t;
    }
    t.system_latency =
        std::chrono::nanoseconds(static_cast<std::int64_t>(std::llround(latency_s * 1e9)));
    t.source = LatencySource::latency_field;
  }
  t.mid_exposure = received - t.system_latency;
  return t;
}

bool tracking_valid(const RigidBodyView& body, Version version) {
  if (Layout{version}.rigid_body_params()) {
    return body.tracking_valid();
  }
  const Quatf& q = body.orientation;
  const float n2 = q.qx * q.qx + q.qy * q.qy + q.qz * q.qz + q.qw * q.qw;
  return n2 > 0.8F && n2 < 1.2F;
}

RigidBodySample make_sample(const RigidBodyView& body, const FrameInfo& frame,
                            std::string_view name, const ExposureTime& time,
                            std::chrono::steady_clock::time_point received) {
  RigidBodySample s;
  s.id = body.id;
  s.name = name;
  s.position = body.position;
  s.orientation = body.orientation;
  s.tracking_valid = tracking_valid(body, frame.version);
  s.mean_error = body.mean_error;
  s.frame_number = frame.frame_number;
  s.mid_exposure = time.mid_exposure;
  s.received = received;
  s.system_latency = time.system_latency;
  s.latency_source = time.source;
  return s;
}

}  // namespace hoverlink::natnet
