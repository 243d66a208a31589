#include "estimation/axis_filter.hpp"

#include <algorithm>

namespace hoverlink::estimation {
namespace {

Eigen::Matrix3d transition(double dt) {
  Eigen::Matrix3d f;
  f << 1.0, dt, 0.5 * dt * dt,  //
      0.0, 1.0, dt,             //
      0.0, 0.0, 1.0;
  return f;
}

Eigen::Matrix3d process_noise(double q, double dt) {
  const double dt2 = dt * dt;
  const double dt3 = dt2 * dt;
  const double dt4 = dt3 * dt;
  const double dt5 = dt4 * dt;
  Eigen::Matrix3d m;
  m << dt5 / 20.0, dt4 / 8.0, dt3 / 6.0,  //
      dt4 / 8.0, dt3 / 3.0, dt2 / 2.0,    //
      dt3 / 6.0, dt2 / 2.0, dt;
  return q * m;
}

}  // namespace

AxisFilter::AxisFilter(FilterKind kind, double measurement_std, double jerk_psd, bool angular)
    : kind_(kind), r_(measurement_std * measurement_std), q_(jerk_psd), angular_(angular) {}

double AxisFilter::difference(double z, double reference) const {
  return angular_ ? wrap_angle(z - reference) : z - reference;
}

void AxisFilter::init(double t, double z, double v, double v_std, double a_std) {
  t_ = t;
  samples_ = 1;
  x_ << z, v, 0.0;
  p_.setZero();
  p_(0, 0) = r_;
  p_(1, 1) = v_std * v_std;
  p_(2, 2) = a_std * a_std;
}

void AxisFilter::update(double t, double z) {
  const double dt = t - t_;
  if (!(dt > 0.0)) {
    return;  // the estimator never passes such a sample; refuse it here too
  }
  if (kind_ == FilterKind::finite_difference) {
    const double step = difference(z, x_(0));
    x_ << x_(0) + step, step / dt, 0.0;
  } else {
    const Eigen::Matrix3d f = transition(dt);
    x_ = f * x_;
    p_ = f * p_ * f.transpose() + process_noise(q_, dt);
    const double innovation = difference(z, x_(0));
    const double s = p_(0, 0) + r_;
    const Eigen::Vector3d k = p_.col(0) / s;
    x_ += k * innovation;
    // Joseph form: P = (I - K H) P (I - K H)^T + K r K^T with H = [1 0 0].
    Eigen::Matrix3d i_kh = Eigen::Matrix3d::Identity();
    i_kh.col(0) -= k;
    p_ = i_kh * p_ * i_kh.transpose() + r_ * k * k.transpose();
    p_ = 0.5 * (p_ + p_.transpose()).eval();
  }
  t_ = t;
  ++samples_;
}

AxisFilter::Value AxisFilter::predict(double t) const {
  const double dt = std::max(0.0, t - t_);
  if (kind_ == FilterKind::finite_difference) {
    return {x_(0) + x_(1) * dt, x_(1), 0.0};
  }
  const Eigen::Vector3d x = transition(dt) * x_;
  return {x(0), x(1), x(2)};
}

double AxisFilter::predict_position_cv(double t) const {
  return x_(0) + x_(1) * std::max(0.0, t - t_);
}

double AxisFilter::residual(double t, double z) const {
  return difference(z, predict(t).p);
}

}  // namespace hoverlink::estimation
