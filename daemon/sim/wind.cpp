#include "sim/wind.hpp"

#include <algorithm>
#include <cmath>

namespace hoverlink::sim {
namespace {

constexpr double kFoot = 0.3048;
const double kSqrt3 = std::sqrt(3.0);

}  // namespace

DrydenFilters::DrydenFilters(std::uint64_t seed) : rng_(seed) {
  // Start in the stationary distribution: no warm-up transient.
  x_u_ = rng_.normal();
  const double a = rng_.normal();
  const double b = rng_.normal();
  // Stationary covariance P = [[1, 1/2], [1/2, 1/2]] = L L^T with L = [[1, 0], [1/2, 1/2]].
  x_v_ = Eigen::Vector2d(a, 0.5 * a + 0.5 * b);
  const double c = rng_.normal();
  const double d = rng_.normal();
  x_w_ = Eigen::Vector2d(c, 0.5 * c + 0.5 * d);
}

DrydenFilters::First DrydenFilters::first_order(double dt, double tau) {
  // Ornstein-Uhlenbeck with unit variance: x(k+1) = e^(-dt/tau) x(k) + sqrt(1 - e^(-2 dt/tau)) n.
  const double a = std::exp(-dt / tau);
  return {a, std::sqrt(-std::expm1(-2.0 * dt / tau))};
}

DrydenFilters::Second DrydenFilters::second_order(double dt, double tau) {
  // x1' = (-x1 + sqrt(2 tau) n(t)) / tau  (unit-variance OU), x2' = (x1 - x2) / tau.
  // A = (-I + N) / tau with N = [[0, 0], [1, 0]]: e^(A dt) = e^(-dt/tau) (I + (dt/tau) N).
  // The stationary covariance is P = [[1, 1/2], [1/2, 1/2]], and for the exact discretisation
  // Q = P - Ad P Ad^T.
  Second s;
  const double e = std::exp(-dt / tau);
  s.a << e, 0.0, e * dt / tau, e;
  Eigen::Matrix2d p;
  p << 1.0, 0.5, 0.5, 0.5;
  const Eigen::Matrix2d q = p - s.a * p * s.a.transpose();
  const double l11 = std::sqrt(std::max(q(0, 0), 0.0));
  const double l21 = l11 > 0.0 ? q(1, 0) / l11 : 0.0;
  const double l22 = std::sqrt(std::max(q(1, 1) - l21 * l21, 0.0));
  s.l << l11, 0.0, l21, l22;
  return s;
}

Eigen::Vector3d DrydenFilters::step(double dt, double speed, const std::array<double, 3>& scale) {
  if (dt != cached_dt_ || speed != cached_speed_ || scale != cached_scale_) {
    cu_ = first_order(dt, scale[0] / speed);
    cv_ = second_order(dt, scale[1] / speed);
    cw_ = second_order(dt, scale[2] / speed);
    cached_dt_ = dt;
    cached_speed_ = speed;
    cached_scale_ = scale;
  }
  x_u_ = cu_.a * x_u_ + cu_.b * rng_.normal();
  const Eigen::Vector2d nv(rng_.normal(), rng_.normal());
  x_v_ = cv_.a * x_v_ + cv_.l * nv;
  const Eigen::Vector2d nw(rng_.normal(), rng_.normal());
  x_w_ = cw_.a * x_w_ + cw_.l * nw;
  // Output (sqrt(3) x1 + (1 - sqrt(3)) x2) / sqrt(2): unit variance, transfer function
  // sqrt(1 / tau) (1 + sqrt(3) tau s) / (1 + tau s)^2 from unit white noise.
  const double c1 = kSqrt3 / std::sqrt(2.0);
  const double c2 = (1.0 - kSqrt3) / std::sqrt(2.0);
  return {x_u_, c1 * x_v_.x() + c2 * x_v_.y(), c1 * x_w_.x() + c2 * x_w_.y()};
}

TurbulenceParams mil_f_8785c_low_altitude(double altitude_m, double w20_m_s) {
  const double h = std::clamp(altitude_m / kFoot, 10.0, 1000.0);  // ft
  const double k = 0.177 + 0.000823 * h;
  TurbulenceParams p;
  const double sigma_w = 0.1 * w20_m_s;
  const double sigma_uv = sigma_w / std::pow(k, 0.4);
  p.sigma_m_s = {sigma_uv, sigma_uv, sigma_w};
  const double l_uv = h / std::pow(k, 1.2) * kFoot;
  p.scale_m = {l_uv, l_uv, h * kFoot};
  return p;
}

WindField::WindField(const WindConfig& config, std::uint64_t run_seed)
    : config_(config),
      filters_(stream_seed(run_seed, Stream::kTurbulence)),
      direction_(std::cos(config.crosswind.blows_toward_rad),
                 std::sin(config.crosswind.blows_toward_rad)) {}

Eigen::Vector3d WindField::mean(double t) const {
  Eigen::Vector3d w(config_.steady_m_s[0], config_.steady_m_s[1], config_.steady_m_s[2]);
  const auto& cw = config_.crosswind;
  if (cw.enabled && cw.window.contains(t)) {
    double gain = 1.0;
    if (cw.ramp_s > 0.0) {
      gain =
          std::min({1.0, (t - cw.window.start_s) / cw.ramp_s, (cw.window.end_s - t) / cw.ramp_s});
    }
    w += gain * cw.speed_m_s * Eigen::Vector3d(direction_.x(), direction_.y(), 0.0);
  }
  return w;
}

TurbulenceParams WindField::turbulence_params(double t) const {
  return turbulence_params_for(mean(t));
}

TurbulenceParams WindField::turbulence_params_for(const Eigen::Vector3d& mean_wind) const {
  const auto& tc = config_.turbulence;
  const double mean_speed = mean_wind.norm();
  TurbulenceParams p;
  if (tc.model == TurbulenceModel::kMilF8785C) {
    p = mil_f_8785c_low_altitude(tc.altitude_m, tc.w20_m_s.value_or(mean_speed));
  } else if (tc.model == TurbulenceModel::kRelative) {
    for (int i = 0; i < 3; ++i) {
      p.sigma_m_s[i] = tc.intensity[i] * mean_speed;
    }
    p.scale_m = tc.scale_length_m;
  }
  p.speed_m_s = std::max(mean_speed, tc.airspeed_floor_m_s);
  return p;
}

const Eigen::Vector3d& WindField::step(double t, double dt) {
  (void)dt;
  const Eigen::Vector3d m = mean(t);
  if (config_.turbulence.model == TurbulenceModel::kNone) {
    turbulence_.setZero();
    current_ = m;
    return current_;
  }
  // The turbulence vector changes only when the filters step or the mean wind changes: the
  // parameters and axes are recomputed then (the same values as every step, computed less often).
  const double period = 1.0 / config_.turbulence.update_rate_hz;
  const bool update_due = static_cast<double>(next_update_) * period <= t + 1e-9;
  if (update_due || !have_turbulence_ || m != turbulence_mean_) {
    const TurbulenceParams p = turbulence_params_for(m);
    while (static_cast<double>(next_update_) * period <= t + 1e-9) {
      unit_ = filters_.step(period, p.speed_m_s, p.scale_m);
      ++next_update_;
    }
    const Eigen::Vector3d& unit = unit_;
    // Axes: u along the mean horizontal wind (the crosswind's direction when there is none),
    // v to its left, w up.
    Eigen::Vector2d dir = m.head<2>();
    if (dir.norm() < 1e-9) {
      dir = direction_;
    }
    dir.normalize();
    const Eigen::Vector3d eu(dir.x(), dir.y(), 0.0);
    const Eigen::Vector3d ev(-dir.y(), dir.x(), 0.0);
    turbulence_ = p.sigma_m_s[0] * unit.x() * eu + p.sigma_m_s[1] * unit.y() * ev +
                  p.sigma_m_s[2] * unit.z() * Eigen::Vector3d::UnitZ();
    turbulence_mean_ = m;
    have_turbulence_ = true;
  }
  current_ = m + turbulence_;
  return current_;
}

}  // namespace hoverlink::sim
