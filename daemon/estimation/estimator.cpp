#include "estimation/estimator.hpp"

#include <algorithm>
#include <cmath>

namespace hoverlink::estimation {
namespace {

constexpr double kIntervalSmoothing = 0.05;  // running-mean weight of a new interval

bool finite(const Eigen::Vector3d& v) {
  return v.allFinite();
}

bool quaternion_ok(const Eigen::Quaterniond& q) {
  const double norm = q.norm();
  return q.coeffs().allFinite() && norm > 0.5 && norm < 2.0;
}

std::array<AxisFilter, 6> make_filters(const EstimatorConfig& c) {
  const auto& k = c.kalman;
  return {AxisFilter(c.filter, k.position_noise_m, k.position_jerk_psd, false),
          AxisFilter(c.filter, k.position_noise_m, k.position_jerk_psd, false),
          AxisFilter(c.filter, k.position_noise_m, k.position_jerk_psd, false),
          AxisFilter(c.filter, k.attitude_noise_rad, k.attitude_jerk_psd, true),
          AxisFilter(c.filter, k.attitude_noise_rad, k.attitude_jerk_psd, true),
          AxisFilter(c.filter, k.attitude_noise_rad, k.attitude_jerk_psd, true)};
}

Eigen::Vector3d wrapped_difference(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return {wrap_angle(a.x() - b.x()), wrap_angle(a.y() - b.y()), wrap_angle(a.z() - b.z())};
}

}  // namespace

PoseSample PoseSample::from_motive(MotiveUpAxis up, double time_s, const Eigen::Vector3d& p_motive,
                                   const Eigen::Quaterniond& q_motive, bool tracking_valid) {
  PoseSample s;
  s.time_s = time_s;
  s.position_m = motive_position_to_world(up, p_motive);
  s.orientation = quaternion_ok(q_motive) ? motive_orientation_to_world(up, q_motive) : q_motive;
  s.tracking_valid = tracking_valid;
  return s;
}

const char* to_string(Rejection reason) {
  switch (reason) {
    case Rejection::none:
      return "none";
    case Rejection::tracking_invalid:
      return "tracking_invalid";
    case Rejection::non_finite:
      return "non_finite";
    case Rejection::duplicate:
      return "duplicate";
    case Rejection::out_of_order:
      return "out_of_order";
    case Rejection::position_jump:
      return "position_jump";
    case Rejection::attitude_jump:
      return "attitude_jump";
  }
  return "unknown";
}

std::uint64_t EstimatorHealth::rejected_total() const {
  std::uint64_t total = 0;
  for (std::size_t i = 1; i < kRejectionCount; ++i) {
    total += rejected[i];
  }
  return total;
}

Estimator::Estimator(const EstimatorConfig& config)
    : config_(config), filters_(make_filters(config)) {}

void Estimator::reset() {
  filters_ = make_filters(config_);
  initialised_ = false;
  candidate_.reset();
  mean_interval_ = 0.0;
  nominal_interval_ = 0.0;
}

PushResult Estimator::reject(Rejection reason) {
  ++counters_.rejected[static_cast<std::size_t>(reason)];
  return {false, reason, false, false};
}

void Estimator::start(const PoseSample& s, const Eigen::Vector3d& angles,
                      const Eigen::Vector3d& velocity, const Eigen::Vector3d& angle_rates) {
  const auto& g = config_.gating;
  for (int i = 0; i < 3; ++i) {
    filters_[static_cast<std::size_t>(i)].init(s.time_s, s.position_m(i), velocity(i),
                                               g.max_speed_mps, g.max_accel_mps2);
    filters_[3 + static_cast<std::size_t>(i)].init(s.time_s, angles(i), angle_rates(i),
                                                   g.max_rate_rps, g.max_angular_accel_rps2);
  }
  initialised_ = true;
  last_ = s;
  candidate_.reset();
}

void Estimator::note_interval(double dt) {
  mean_interval_ =
      mean_interval_ > 0.0 ? mean_interval_ + kIntervalSmoothing * (dt - mean_interval_) : dt;
  if (nominal_interval_ <= 0.0) {
    nominal_interval_ = dt;
    return;
  }
  if (dt > 1.5 * nominal_interval_) {
    counters_.dropped +=
        static_cast<std::uint64_t>(std::max(0L, std::lround(dt / nominal_interval_) - 1L));
  } else {
    nominal_interval_ += kIntervalSmoothing * (dt - nominal_interval_);
  }
}

bool Estimator::consistent(const PoseSample& from, const PoseSample& to) const {
  const auto& g = config_.gating;
  const double dt = to.time_s - from.time_s;
  if (!(dt > 0.0)) {
    return false;
  }
  const double distance = (to.position_m - from.position_m).norm();
  const double rotation = from.orientation.angularDistance(to.orientation);
  return distance <= g.max_speed_mps * dt + g.position_margin_m &&
         rotation <= g.max_rate_rps * dt + g.attitude_margin_rad;
}

Rejection Estimator::gate(const PoseSample& s, const Eigen::Vector3d& angles, double dt) const {
  const auto& g = config_.gating;
  // Speed bounds against the last accepted sample: always applicable.
  if ((s.position_m - last_.position_m).norm() > g.max_speed_mps * dt + g.position_margin_m) {
    return Rejection::position_jump;
  }
  if (last_.orientation.angularDistance(s.orientation) >
      g.max_rate_rps * dt + g.attitude_margin_rad) {
    return Rejection::attitude_jump;
  }
  // Acceleration bounds against the constant-velocity prediction, once the velocity is known
  // (three samples) and the prediction is recent.
  if (filters_[0].samples() >= 3 && dt <= config_.reinit_gap_s) {
    Eigen::Vector3d predicted;
    Eigen::Vector3d predicted_angles;
    for (int i = 0; i < 3; ++i) {
      predicted(i) = filters_[static_cast<std::size_t>(i)].predict_position_cv(s.time_s);
      predicted_angles(i) = filters_[3 + static_cast<std::size_t>(i)].predict_position_cv(s.time_s);
    }
    if ((s.position_m - predicted).norm() >
        0.5 * g.max_accel_mps2 * dt * dt + g.position_margin_m) {
      return Rejection::position_jump;
    }
    if (wrapped_difference(angles, predicted_angles).lpNorm<Eigen::Infinity>() >
        0.5 * g.max_angular_accel_rps2 * dt * dt + g.attitude_margin_rad) {
      return Rejection::attitude_jump;
    }
  }
  return Rejection::none;
}

PushResult Estimator::push(const PoseSample& sample) {
  if (!sample.tracking_valid) {
    return reject(Rejection::tracking_invalid);
  }
  if (!std::isfinite(sample.time_s) || !finite(sample.position_m) ||
      !quaternion_ok(sample.orientation)) {
    return reject(Rejection::non_finite);
  }
  PoseSample s = sample;
  s.orientation.normalize();
  const Eigen::Vector3d angles = angles_from_quaternion(s.orientation).vector();
  if (!angles.allFinite()) {
    return reject(Rejection::non_finite);
  }

  if (!initialised_) {
    start(s, angles, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
    ++counters_.accepted;
    return {true, Rejection::none, true, false};
  }
  if (s.time_s == last_.time_s) {
    return reject(Rejection::duplicate);
  }
  if (s.time_s < last_.time_s) {
    return reject(Rejection::out_of_order);
  }
  const double dt = s.time_s - last_.time_s;

  const Rejection verdict = gate(s, angles, dt);
  if (verdict == Rejection::none) {
    note_interval(dt);
    ++counters_.accepted;
    candidate_.reset();
    if (dt > config_.reinit_gap_s) {
      // The old state is stale: restart with the mean velocity over the gap.
      const Eigen::Vector3d velocity = (s.position_m - last_.position_m) / dt;
      const Eigen::Vector3d rates =
          wrapped_difference(angles, angles_from_quaternion(last_.orientation).vector()) / dt;
      start(s, angles, velocity, rates);
      ++counters_.reinitialisations;
      return {true, Rejection::none, true, false};
    }
    for (int i = 0; i < 3; ++i) {
      filters_[static_cast<std::size_t>(i)].update(s.time_s, s.position_m(i));
      filters_[3 + static_cast<std::size_t>(i)].update(s.time_s, angles(i));
    }
    last_ = s;
    return {true, Rejection::none, false, false};
  }

  // A jump. Is it the start or the continuation of a consistent run (a real relocation)?
  if (candidate_ && candidate_->last.time_s < s.time_s && consistent(candidate_->last, s)) {
    ++candidate_->count;
    candidate_->last = s;
    candidate_->last_angles = angles;
  } else {
    candidate_ = Candidate{1, s.time_s, s.position_m, angles, s, angles};
  }
  if (candidate_->count < config_.gating.relocation_samples) {
    return reject(verdict);
  }
  // The run is long enough: the body really is there. Restart on it; this sample is accepted.
  const Candidate c = *candidate_;
  const double span = c.last.time_s - c.first_time;
  const Eigen::Vector3d velocity = (c.last.position_m - c.first_position) / span;
  const Eigen::Vector3d rates = wrapped_difference(c.last_angles, c.first_angles) / span;
  start(c.last, c.last_angles, velocity, rates);
  ++counters_.relocations;
  ++counters_.accepted;
  return {true, Rejection::none, true, true};
}

StateEstimate Estimator::estimate(double now_s) const {
  StateEstimate e;
  e.time_s = now_s;
  if (!initialised_) {
    return e;
  }
  e.initialised = true;
  e.sample_time_s = last_.time_s;
  e.fresh = (now_s - last_.time_s) <= config_.max_sample_age_s;
  const double horizon = config_.predict_to_now
                             ? std::clamp(now_s - last_.time_s, 0.0, config_.max_prediction_s)
                             : 0.0;
  const double t = filters_[0].time() + horizon;
  Eigen::Vector3d angles;
  // Constant-velocity extrapolation: the filtered acceleration is far noisier than the
  // velocity, and a CA prediction over the latency would add its noise to every estimate.
  for (int i = 0; i < 3; ++i) {
    const auto p = filters_[static_cast<std::size_t>(i)].value();
    e.position(i) = filters_[static_cast<std::size_t>(i)].predict_position_cv(t);
    e.velocity(i) = p.v;
    e.acceleration(i) = p.a;
    const auto& f = filters_[3 + static_cast<std::size_t>(i)];
    angles(i) = f.predict_position_cv(t);
    e.angle_rates(i) = f.value().v;
  }
  e.angles = {angles.x(), angles.y(), wrap_angle(angles.z())};
  e.body_rates = body_rates_from_angle_rates(e.angles, e.angle_rates);
  e.orientation = quaternion_from_angles(e.angles);
  return e;
}

EstimatorHealth Estimator::health(double now_s) const {
  EstimatorHealth h = counters_;
  h.initialised = initialised_;
  if (initialised_) {
    h.last_sample_time_s = last_.time_s;
    h.sample_age_s = now_s - last_.time_s;
    h.fresh = h.sample_age_s <= config_.max_sample_age_s;
  }
  h.rate_hz = mean_interval_ > 0.0 ? 1.0 / mean_interval_ : 0.0;
  h.nominal_rate_hz = nominal_interval_ > 0.0 ? 1.0 / nominal_interval_ : 0.0;
  h.relocating = candidate_.has_value();
  return h;
}

}  // namespace hoverlink::estimation
