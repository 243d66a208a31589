#include "sim/sensors.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace hoverlink::sim {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

Vector3d normal3(Rng& rng, double sigma) {
  const double x = rng.normal(sigma);
  const double y = rng.normal(sigma);
  const double z = rng.normal(sigma);
  return {x, y, z};
}

double wrap_pi(double a) {
  a = std::remainder(a, 2.0 * std::numbers::pi);
  return a;
}

// exp of a small rotation vector as a quaternion.
Quaterniond rotation_vector(const Vector3d& v) {
  const double angle = v.norm();
  if (angle < 1e-12) {
    return Quaterniond::Identity();
  }
  return Quaterniond(Eigen::AngleAxisd(angle, v / angle));
}

}  // namespace

Pose interpolate_pose(const PlantState& a, const PlantState& b, double t) {
  Pose p;
  const double h = b.t_s - a.t_s;
  if (!(h > 0.0)) {
    p.position_m = b.position_m;
    p.attitude = b.attitude;
    p.velocity_m_s = b.velocity_m_s;
    p.body_rate_rad_s = b.body_rate_rad_s;
    return p;
  }
  const double s = std::clamp((t - a.t_s) / h, 0.0, 1.0);
  const double s2 = s * s;
  const double s3 = s2 * s;
  const double h00 = 2 * s3 - 3 * s2 + 1;
  const double h10 = s3 - 2 * s2 + s;
  const double h01 = -2 * s3 + 3 * s2;
  const double h11 = s3 - s2;
  p.position_m =
      h00 * a.position_m + h10 * h * a.velocity_m_s + h01 * b.position_m + h11 * h * b.velocity_m_s;
  p.attitude = a.attitude.slerp(s, b.attitude);
  p.velocity_m_s = (1 - s) * a.velocity_m_s + s * b.velocity_m_s;
  p.body_rate_rad_s = (1 - s) * a.body_rate_rad_s + s * b.body_rate_rad_s;
  return p;
}

// ---------------------------------------------------------------------------------------------

ImuModel::ImuModel(const ImuConfig& config, std::uint64_t run_seed)
    : config_(config),
      rng_(stream_seed(run_seed, Stream::kImu)),
      walk_root_(std::sqrt(1.0 / config.rate_hz)),
      rate_root_(std::sqrt(config.rate_hz)),
      angle_bias_a_(std::exp(-(1.0 / config.rate_hz) / config.angle_bias_time_constant_s)),
      angle_bias_b_(std::sqrt(
          -std::expm1(-2.0 * (1.0 / config.rate_hz) / config.angle_bias_time_constant_s))) {
  gyro_bias_ = normal3(rng_, config_.gyro_bias_initial_rad_s);
  accel_bias_ = normal3(rng_, config_.accel_bias_initial_m_s2);
  for (int i = 0; i < 3; ++i) {
    angle_bias_[i] = rng_.normal(config_.angle_bias_sigma_rad[i]);
  }
}

double ImuModel::next_sample_time() const {
  return static_cast<double>(next_index_) / config_.rate_hz;
}

const ImuSample& ImuModel::capture(const PlantState& state, const PlantOutputs& outputs) {
  // Bias processes advance one sample period (constants of the period: see the constructor).
  const double rw = walk_root_;
  gyro_bias_ += normal3(rng_, config_.gyro_bias_random_walk_rad_s_rts * rw);
  accel_bias_ += normal3(rng_, config_.accel_bias_random_walk_m_s2_rts * rw);
  const double a = angle_bias_a_;
  const double b = angle_bias_b_;
  for (int i = 0; i < 3; ++i) {
    angle_bias_[i] = a * angle_bias_[i] + b * rng_.normal(config_.angle_bias_sigma_rad[i]);
  }

  ImuSample s;
  s.index = next_index_;
  s.t_s = state.t_s;
  // The next sample is the first scheduled after this one (skips any the caller missed).
  next_index_ =
      std::max(next_index_ + 1,
               static_cast<std::uint64_t>(std::floor(state.t_s * config_.rate_hz + 1e-6)) + 1);
  s.available_s = state.t_s + config_.latency_s;
  const double rate_root = rate_root_;  // white noise: sigma = density sqrt(f)
  s.gyro_rad_s = state.body_rate_rad_s + gyro_bias_ +
                 normal3(rng_, config_.gyro_noise_density_rad_s_rthz * rate_root);
  s.accel_m_s2 = outputs.specific_force_body_m_s2 + accel_bias_ +
                 normal3(rng_, config_.accel_noise_density_m_s2_rthz * rate_root);
  const PaperAngles truth = estimation::angles_from_quaternion(state.attitude);
  s.angles.phi = truth.phi + angle_bias_.x() + rng_.normal(config_.angle_noise_rad[0]);
  s.angles.theta = truth.theta + angle_bias_.y() + rng_.normal(config_.angle_noise_rad[1]);
  s.angles.psi = wrap_pi(truth.psi + angle_bias_.z() + rng_.normal(config_.angle_noise_rad[2]));
  // The AHRS derives the angle rates from its gyro and its attitude.
  s.angle_rates_rad_s = estimation::angle_rates_from_body_rates(s.angles, s.gyro_rad_s);

  // Keep only what latest() can still return: the newest available sample and those pending.
  queue_.push_back(s);
  while (queue_.size() > 1 && queue_[1].available_s <= s.t_s) {
    queue_.pop_front();
  }
  return queue_.back();
}

std::optional<ImuSample> ImuModel::latest(double t) const {
  for (auto it = queue_.rbegin(); it != queue_.rend(); ++it) {
    if (it->available_s <= t + 1e-12) {
      return *it;
    }
  }
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------------

MocapModel::MocapModel(const MocapConfig& config, const VehicleParams& vehicle,
                       std::uint64_t run_seed)
    : config_(config), rng_(stream_seed(run_seed, Stream::kMocap)) {
  if (config_.pivot_offset_body_m) {
    const auto& o = *config_.pivot_offset_body_m;
    pivot_ = Vector3d(o[0], o[1], o[2]);
  } else {
    pivot_ = Vector3d(0.0, 0.0, -vehicle.landing_gear.cg_height_m);
  }
}

double MocapModel::next_exposure_time() const {
  return config_.phase_s + static_cast<double>(next_frame_) / config_.rate_hz;
}

bool MocapModel::occluded(double t) {
  for (const auto& w : config_.occlusions) {
    if (w.contains(t)) {
      return true;
    }
  }
  if (config_.random_occlusion_rate_hz > 0.0) {
    if (t < random_occlusion_until_) {
      return true;
    }
    // Episodes start as a Poisson process, sampled once per frame.
    if (rng_.bernoulli(config_.random_occlusion_rate_hz / config_.rate_hz)) {
      random_occlusion_until_ = t + rng_.exponential(config_.random_occlusion_mean_s);
      return true;
    }
  }
  return false;
}

void MocapModel::observe(const PlantState& before, const PlantState& after) {
  // Every exposure before `after`, in order: each pass takes the next frame (next_frame_++).
  while (true) {
    const double te = next_exposure_time();
    if (te >= after.t_s) {
      break;
    }
    MocapSample s;
    s.frame = next_frame_++;
    s.exposure_s = te;
    ++stats_.exposures;
    if (te < before.t_s - 1e-9) {
      // The caller skipped time: the exposures in the gap are lost (counted as dropped).
      ++stats_.dropped;
      continue;
    }
    // Draws happen in a fixed order for every frame, so a seed means the same noise whatever the
    // dropout and occlusion settings.
    const Vector3d pos_noise = normal3(rng_, config_.position_noise_m);
    const Vector3d rot_noise = normal3(rng_, config_.orientation_noise_rad);
    const double jitter = rng_.uniform() * config_.latency_jitter_s;
    const bool dropped = rng_.bernoulli(config_.dropout_probability);
    const bool invalid = occluded(te);

    s.delivery_s = te + config_.latency_s + jitter;
    s.tracking_valid = !invalid;
    if (!invalid) {
      const Pose pose = interpolate_pose(before, after, te);
      s.attitude = (pose.attitude * rotation_vector(rot_noise)).normalized();
      s.position_m = pose.position_m + pose.attitude * pivot_ + pos_noise;
      last_position_ = s.position_m;
      last_attitude_ = s.attitude;
      have_valid_ = true;
    } else {
      s.position_m = have_valid_ ? last_position_ : Vector3d::Zero();
      s.attitude = have_valid_ ? last_attitude_ : Quaterniond::Identity();
    }
    if (dropped) {
      ++stats_.dropped;
      continue;
    }
    if (invalid) {
      ++stats_.invalid;
    }
    // Keep the queue in delivery order (jitter may reorder neighbours).
    auto it = queue_.end();
    while (it != queue_.begin() && std::prev(it)->delivery_s > s.delivery_s) {
      --it;
    }
    queue_.insert(it, s);
  }
}

std::optional<MocapSample> MocapModel::pop(double t) {
  if (queue_.empty() || queue_.front().delivery_s > t) {
    return std::nullopt;
  }
  MocapSample s = queue_.front();
  queue_.pop_front();
  return s;
}

}  // namespace hoverlink::sim
