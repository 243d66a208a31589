#include "estimation/quality.hpp"

#include <cmath>
#include <random>
#include <vector>

#include "estimation/estimator.hpp"

namespace hoverlink::estimation {
namespace {

// One term a sin(w t + p) and its derivative.
struct Sine {
  double a;
  double w;
  double p;
  [[nodiscard]] double value(double t) const { return a * std::sin(w * t + p); }
  [[nodiscard]] double rate(double t) const { return a * w * std::cos(w * t + p); }
};

struct Channel {
  double offset;
  Sine s1;
  Sine s2;
  [[nodiscard]] double value(double t) const { return offset + s1.value(t) + s2.value(t); }
  [[nodiscard]] double rate(double t) const { return s1.rate(t) + s2.rate(t); }
};

// x, y, z, phi, theta, psi.
const std::array<Channel, 6> kChannels{{
    {0.0, {0.50, 0.7, 0.0}, {0.15, 2.3, 0.4}},
    {0.0, {0.40, 0.5, 1.0}, {0.10, 3.1, 0.0}},
    {0.3, {0.10, 0.9, 0.3}, {0.03, 2.7, 1.2}},
    {0.0, {0.12, 1.7, 0.0}, {0.05, 4.3, 0.7}},
    {0.0, {0.10, 1.3, 0.5}, {0.04, 5.1, 0.2}},
    {0.2, {0.30, 0.4, 0.0}, {0.05, 2.1, 0.9}},
}};

struct Scored {
  double t;
  Eigen::Vector3d velocity;
  Eigen::Vector3d angle_rates;
};

double rms_with_delay(const std::vector<Scored>& scored, double tau, bool velocity) {
  double sum = 0.0;
  for (const auto& s : scored) {
    const TruthPoint truth = reference_trajectory(s.t - tau);
    const Eigen::Vector3d error = velocity ? Eigen::Vector3d(s.velocity - truth.velocity)
                                           : Eigen::Vector3d(s.angle_rates - truth.angle_rates);
    sum += error.squaredNorm();
  }
  return std::sqrt(sum / (3.0 * static_cast<double>(scored.size())));
}

// Golden-section search of the delay in [-0.05, 0.25] s after a coarse scan.
std::pair<double, double> best_delay(const std::vector<Scored>& scored, bool velocity) {
  double best_tau = 0.0;
  double best = rms_with_delay(scored, 0.0, velocity);
  constexpr int kScanSteps = 60;  // -0.05 s to 0.25 s by 5 ms
  for (int k = 0; k <= kScanSteps; ++k) {
    const double tau = -0.05 + 0.005 * k;
    const double value = rms_with_delay(scored, tau, velocity);
    if (value < best) {
      best = value;
      best_tau = tau;
    }
  }
  double lo = best_tau - 0.005;
  double hi = best_tau + 0.005;
  const double phi = (std::sqrt(5.0) - 1.0) / 2.0;
  for (int i = 0; i < 30; ++i) {
    const double a = hi - phi * (hi - lo);
    const double b = lo + phi * (hi - lo);
    if (rms_with_delay(scored, a, velocity) < rms_with_delay(scored, b, velocity)) {
      hi = b;
    } else {
      lo = a;
    }
  }
  const double tau = 0.5 * (lo + hi);
  return {tau, rms_with_delay(scored, tau, velocity)};
}

}  // namespace

TruthPoint reference_trajectory(double t) {
  TruthPoint p;
  for (int i = 0; i < 3; ++i) {
    p.position(i) = kChannels[static_cast<std::size_t>(i)].value(t);
    p.velocity(i) = kChannels[static_cast<std::size_t>(i)].rate(t);
    p.angle_rates(i) = kChannels[3 + static_cast<std::size_t>(i)].rate(t);
  }
  p.angles = {kChannels[3].value(t), kChannels[4].value(t), kChannels[5].value(t)};
  return p;
}

QualityResult measure_quality(const EstimatorConfig& config, const QualityOptions& options) {
  Estimator estimator(config);
  std::mt19937_64 rng(options.seed);
  std::normal_distribution<double> position_noise(0.0, options.position_noise_m);
  std::normal_distribution<double> attitude_noise(0.0, options.attitude_noise_rad);

  std::vector<Scored> scored;
  double position_sum = 0.0;
  double angle_sum = 0.0;
  double angle_rate_sum = 0.0;
  double body_rate_sum = 0.0;
  const double dt = 1.0 / options.rate_hz;
  const auto steps = static_cast<long>(std::llround(options.duration_s * options.rate_hz));
  for (long k = 0; k <= steps; ++k) {
    const double t = static_cast<double>(k) * dt;
    const TruthPoint truth = reference_trajectory(t);
    PoseSample sample;
    sample.time_s = t;
    sample.position_m = truth.position + Eigen::Vector3d(position_noise(rng), position_noise(rng),
                                                         position_noise(rng));
    const Eigen::Vector3d rotation_noise(attitude_noise(rng), attitude_noise(rng),
                                         attitude_noise(rng));
    sample.orientation =
        quaternion_from_angles(truth.angles) *
        Eigen::Quaterniond(Eigen::AngleAxisd(rotation_noise.norm(),
                                             rotation_noise.norm() > 0.0
                                                 ? Eigen::Vector3d(rotation_noise.normalized())
                                                 : Eigen::Vector3d::UnitX()));
    estimator.push(sample);
    if (t < options.settle_s) {
      continue;
    }
    const StateEstimate e = estimator.estimate(t);
    scored.push_back({t, e.velocity, e.angle_rates});
    position_sum += (e.position - truth.position).squaredNorm();
    angle_sum +=
        wrap_angle(e.angles.phi - truth.angles.phi) * wrap_angle(e.angles.phi - truth.angles.phi) +
        wrap_angle(e.angles.theta - truth.angles.theta) *
            wrap_angle(e.angles.theta - truth.angles.theta) +
        wrap_angle(e.angles.psi - truth.angles.psi) * wrap_angle(e.angles.psi - truth.angles.psi);
    angle_rate_sum += (e.angle_rates - truth.angle_rates).squaredNorm();
    body_rate_sum +=
        (e.body_rates - body_rates_from_angle_rates(truth.angles, truth.angle_rates)).squaredNorm();
  }

  QualityResult r;
  r.samples = static_cast<long>(scored.size());
  const double n = 3.0 * static_cast<double>(scored.size());
  r.position_rms_m = std::sqrt(position_sum / n);
  r.angle_rms_rad = std::sqrt(angle_sum / n);
  r.angle_rate_rms_rps = std::sqrt(angle_rate_sum / n);
  r.body_rate_rms_rps = std::sqrt(body_rate_sum / n);
  r.velocity_rms_mps = rms_with_delay(scored, 0.0, true);
  std::tie(r.velocity_lag_s, r.velocity_rms_delay_removed_mps) = best_delay(scored, true);
  std::tie(r.angle_rate_lag_s, r.angle_rate_rms_delay_removed_rps) = best_delay(scored, false);
  return r;
}

}  // namespace hoverlink::estimation
