#include "control/reference.hpp"

#include <algorithm>
#include <cmath>

namespace hoverlink::control {

const char* to_string(FlightPhase phase) {
  switch (phase) {
    case FlightPhase::idle:
      return "idle";
    case FlightPhase::takeoff:
      return "takeoff";
    case FlightPhase::hover:
      return "hover";
    case FlightPhase::moving:
      return "moving";
    case FlightPhase::landing:
      return "landing";
    case FlightPhase::landed:
      return "landed";
  }
  return "?";
}

void AxisProfile::hold(double t, double p) {
  segments_.clear();
  start_time_ = t;
  end_time_ = t;
  target_ = p;
}

void AxisProfile::plan(double t0, double p0, double v0, double target, double v_max, double a_max) {
  segments_.clear();
  start_time_ = t0;
  target_ = target;
  double t = t0;
  double p = p0;
  double v = v0;
  auto add = [&](double duration, double a) {
    if (duration <= 0.0) {
      return;
    }
    segments_.push_back({t, duration, p, v, a});
    p += v * duration + 0.5 * a * duration * duration;
    v += a * duration;
    t += duration;
  };
  const double d = target - p0;
  const double stop = v0 * std::abs(v0) / (2.0 * a_max);  // signed stopping distance
  const double excess = d - stop;
  if (std::abs(excess) <= 1e-12 * std::max(1.0, std::abs(d))) {
    // Braking at a_max ends exactly at the target.
    add(std::abs(v0) / a_max, v0 > 0.0 ? -a_max : a_max);
  } else {
    // Work in the direction s of the main move: D > V0 |V0| / (2 a).
    const double s = excess > 0.0 ? 1.0 : -1.0;
    const double dist = s * d;
    const double v_start = s * v0;
    double v_peak = 0.0;
    double cruise = 0.0;
    if (v_start > v_max) {
      v_peak = v_max;
      cruise = dist - (v_start * v_start - v_max * v_max) / (2.0 * a_max) -
               v_max * v_max / (2.0 * a_max);
      add((v_start - v_max) / a_max, -s * a_max);
    } else {
      const double triangular = std::sqrt(a_max * dist + 0.5 * v_start * v_start);
      if (triangular <= v_max) {
        v_peak = triangular;
      } else {
        v_peak = v_max;
        cruise = dist - (v_max * v_max - v_start * v_start) / (2.0 * a_max) -
                 v_max * v_max / (2.0 * a_max);
      }
      add((v_peak - v_start) / a_max, s * a_max);
    }
    add(std::max(0.0, cruise) / v_peak, 0.0);
    add(v_peak / a_max, -s * a_max);
  }
  end_time_ = t;
}

AxisProfile::Sample AxisProfile::at(double t) const {
  if (segments_.empty() || t >= end_time_) {
    return {target_, 0.0, 0.0};
  }
  if (t <= start_time_) {
    const Segment& first = segments_.front();
    return {first.p0, first.v0, 0.0};
  }
  for (const Segment& s : segments_) {
    if (t < s.t0 + s.duration) {
      const double tau = t - s.t0;
      return {s.p0 + s.v0 * tau + 0.5 * s.a * tau * tau, s.v0 + s.a * tau, s.a};
    }
  }
  return {target_, 0.0, 0.0};
}

ReferenceGenerator::ReferenceGenerator(const ReferenceConfig& config) : config_(config) {
  hold(0.0, Eigen::Vector3d::Zero());
}

void ReferenceGenerator::hold(double t, const Eigen::Vector3d& position) {
  for (int i = 0; i < 3; ++i) {
    axes_[static_cast<std::size_t>(i)].hold(t, position(i));
  }
  phase_ = FlightPhase::idle;
}

void ReferenceGenerator::plan_all(double t, const Eigen::Vector3d& target, double z_rate) {
  const Reference now = sample(t);
  for (int i = 0; i < 3; ++i) {
    const double v_max = i == 2 ? z_rate : config_.horizontal_speed_mps;
    axes_[static_cast<std::size_t>(i)].plan(t, now.position(i), now.velocity(i), target(i), v_max,
                                            config_.max_accel_mps2);
  }
}

void ReferenceGenerator::takeoff(double t, const Eigen::Vector3d& from) {
  hold(t, from);
  ground_z_ = from.z();
  plan_all(t, {from.x(), from.y(), config_.hover_height_m}, config_.climb_rate_mps);
  phase_ = FlightPhase::takeoff;
}

void ReferenceGenerator::go_to(double t, const Eigen::Vector3d& target) {
  const double z_now = sample(t).position.z();
  plan_all(t, target, target.z() >= z_now ? config_.climb_rate_mps : config_.descent_rate_mps);
  phase_ = FlightPhase::moving;
}

void ReferenceGenerator::land(double t) {
  const Reference now = sample(t);
  Eigen::Vector3d target;
  for (int i = 0; i < 2; ++i) {
    // Where the axis comes to rest braking at max_accel: no reversal.
    const double v = now.velocity(i);
    target(i) = now.position(i) + v * std::abs(v) / (2.0 * config_.max_accel_mps2);
  }
  target.z() = ground_z_ - config_.touchdown_margin_m;
  plan_all(t, target, config_.descent_rate_mps);
  phase_ = FlightPhase::landing;
}

Reference ReferenceGenerator::sample(double t) const {
  Reference r;
  for (int i = 0; i < 3; ++i) {
    const auto s = axes_[static_cast<std::size_t>(i)].at(t);
    r.position(i) = s.p;
    r.velocity(i) = s.v;
    r.acceleration(i) = s.a;
  }
  r.yaw = config_.yaw_rad;
  return r;
}

FlightPhase ReferenceGenerator::phase(double t) const {
  const bool done = std::all_of(axes_.begin(), axes_.end(),
                                [t](const AxisProfile& a) { return t >= a.end_time(); });
  if (!done) {
    return phase_;
  }
  switch (phase_) {
    case FlightPhase::takeoff:
    case FlightPhase::moving:
      return FlightPhase::hover;
    case FlightPhase::landing:
      return FlightPhase::landed;
    default:
      return phase_;
  }
}

}  // namespace hoverlink::control
