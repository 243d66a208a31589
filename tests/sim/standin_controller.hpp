// A stand-in hover controller on the true state, for the simulator's own tests and benchmark
// only (the real controllers are daemon/control and the shim): position PID -> thrust vector,
// geometric attitude control (Lee et al. 2010) -> body moment, the inverse of airframe.h's
// mixing map -> per-motor thrust -> PWM through the vehicle's thrust curve.
#pragma once

#include <algorithm>
#include <array>

#include <Eigen/Dense>

#include "common/vehicle_params.hpp"
#include "sim/plant.hpp"

namespace hoverlink::sim::testing {

class StandinController {
 public:
  StandinController(const VehicleParams& v, const Plant& plant) : v_(v), curve_(thrust_curve(v)) {
    Eigen::Matrix4d a;
    const double k = v.drag_to_thrust_ratio_m();
    for (int i = 0; i < 4; ++i) {
      const auto& r = plant.rotor_positions()[i];
      a(0, i) = 1.0;
      a(1, i) = r.y();
      a(2, i) = -r.x();
      a(3, i) = plant.rotor_spin()[i] * k;
    }
    mix_ = a.inverse();
    j_ = plant.inertia().diagonal();
  }

  PwmUs update(const PlantState& s, const Eigen::Vector3d& ref, double dt) {
    const Eigen::Vector3d e = ref - s.position_m;
    integral_ += e * dt;
    const Eigen::Vector3d a_des(4.0 * e.x() - 3.6 * s.velocity_m_s.x() + 1.0 * integral_.x(),
                                4.0 * e.y() - 3.6 * s.velocity_m_s.y() + 1.0 * integral_.y(),
                                4.0 * e.z() - 3.6 * s.velocity_m_s.z() + 1.0 * integral_.z());
    const Eigen::Vector3d f = v_.mass_kg * (a_des + Eigen::Vector3d(0, 0, v_.gravity_m_s2));
    const Eigen::Matrix3d r = s.attitude.toRotationMatrix();
    const double u = std::max(0.0, f.dot(r.col(2)));
    const Eigen::Vector3d zb = f.normalized();
    const Eigen::Vector3d yb = zb.cross(Eigen::Vector3d::UnitX()).normalized();
    Eigen::Matrix3d rd;
    rd.col(0) = yb.cross(zb);
    rd.col(1) = yb;
    rd.col(2) = zb;
    const Eigen::Matrix3d er = 0.5 * (rd.transpose() * r - r.transpose() * rd);
    const Eigen::Vector3d e_r(er(2, 1), er(0, 2), er(1, 0));
    const double w = 10.0, zeta = 0.8;  // attitude loop natural frequency and damping
    const Eigen::Vector3d m =
        -(j_ * w * w).cwiseProduct(e_r) - (2.0 * zeta * w * j_).cwiseProduct(s.body_rate_rad_s);
    const Eigen::Vector4d t = mix_ * Eigen::Vector4d(u, m.x(), m.y(), m.z());
    PwmUs pwm{};
    for (int i = 0; i < 4; ++i) {
      const double ti = std::clamp(t[i], curve_.min_thrust_N(), curve_.max_thrust_N());
      pwm[i] = pwm_from_duty(v_.motor, curve_.duty(ti));
    }
    return pwm;
  }

 private:
  VehicleParams v_;
  ThrustCurve curve_;
  Eigen::Matrix4d mix_;
  Eigen::Vector3d j_;
  Eigen::Vector3d integral_ = Eigen::Vector3d::Zero();
};

// The paper's reference: climb at 0.45 m/s to 0.3 m, then hold (z of the centre of gravity
// above its resting height).
inline Eigen::Vector3d paper_reference(double t, double rest_height) {
  return {0.0, 0.0, rest_height + std::min(0.45 * t, 0.3)};
}

}  // namespace hoverlink::sim::testing
