// hoverlink axis and angle conventions for the daemon: the C++ (Eigen, double) face of
// protocol/include/hoverlink/conventions.h. Nothing else in the daemon restates these facts.
//
// Frames
//   W  project (world) frame: right-handed, x and y horizontal, z up, origin on the floor.
//   M  Motive's frame: right-handed, Y up by default (it can also stream Z up).
//   B  body frame: FLU (x forward, y left, z up through the rotor plane); thrust along +z_B.
//
// Motive -> W is a proper rotation, never an axis swap:
//   Y-up:  R_WM = Rx(+90 deg)  so  p_W = (x, -z, y)_M,  q_W = (qx, -qz, qy, qw)_M
//   Z-up:  R_WM = I            (Motive's Z-up stream is already x, y horizontal, z up)
// A Motive rigid body's orientation is identity at the moment it was created; it is created
// with the vehicle level and its nose along Motive's +x, so that the body frame Motive reports
// coincides with B rotated by R_WM. Hence the orientation maps by conjugation,
//   R_WB = R_WM * R_M(body) * R_WM^T,
// which for Y-up is exactly the quaternion mapping above (the rotation axis is rotated).
//
// Paper angles (phi, theta, psi) are defined so that the paper's model (2) holds literally:
//   m x'' = -u sin(theta),  m y'' = u cos(theta) sin(phi),  m z'' = u cos(theta) cos(phi) - m g
// through
//   R_WB = Rz(psi) * Rx(-phi) * Ry(-theta)
//
//          [ c_ps c_th - s_ps s_ph s_th   -s_ps c_ph   -c_ps s_th - s_ps s_ph c_th ]
//        = [ s_ps c_th + c_ps s_ph s_th    c_ps c_ph   -s_ps s_th + c_ps s_ph c_th ]
//          [ c_ph s_th                    -s_ph         c_ph c_th                  ]
//
// (c_ = cos, s_ = sin; ph = phi, th = theta, ps = psi). Its third column is the thrust direction,
// at psi = 0: d = (-s_th, c_th s_ph, c_th c_ph). Inverse, for |phi| < 90 deg:
//   phi = -asin(R21),  theta = atan2(R20, R22),  psi = atan2(-R01, R11)
// Ranges: phi in (-pi/2, pi/2), theta and psi in (-pi, pi].
//
// Rates: omega_B = (p, q, r) = W(phi, theta) * (phi', theta', psi') with
//          [ -c_th   0   s_th c_ph ]
//   W   =  [  0     -1  -s_ph      ]      det W = c_ph (singular at |phi| = 90 deg)
//          [  s_th   0   c_th c_ph ]
// and the inverse
//   phi' = r s_th - p c_th,  psi' = (p s_th + r c_th) / c_ph,  theta' = -q - s_ph psi'.
// At small angles p ~= -phi', q ~= -theta', r ~= psi' (HL_PAPER_TO_BODY_SIGN_*).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "hoverlink/conventions.h"

namespace hoverlink::estimation {

// Standard gravity in double precision (the C header's HL_STANDARD_GRAVITY is a float literal).
inline constexpr double kStandardGravity = 9.80665;
static_assert(kStandardGravity - static_cast<double>(HL_STANDARD_GRAVITY) < 1e-6 &&
                  static_cast<double>(HL_STANDARD_GRAVITY) - kStandardGravity < 1e-6,
              "kStandardGravity must equal HL_STANDARD_GRAVITY");

// body_rate[i] ~= kPaperToBodySign[i] * paper_rate[i] at small angles (conventions.h).
inline const Eigen::Vector3d& paper_to_body_sign() {
  static const Eigen::Vector3d kSign(static_cast<double>(HL_PAPER_TO_BODY_SIGN_ROLL),
                                     static_cast<double>(HL_PAPER_TO_BODY_SIGN_PITCH),
                                     static_cast<double>(HL_PAPER_TO_BODY_SIGN_YAW));
  return kSign;
}

// The paper's angles, rad.
struct PaperAngles {
  double phi = 0.0;    // roll: positive tilts the thrust toward +y
  double theta = 0.0;  // pitch: positive tilts the thrust toward -x
  double psi = 0.0;    // yaw: right-handed about +z

  [[nodiscard]] Eigen::Vector3d vector() const { return {phi, theta, psi}; }
  static PaperAngles from_vector(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
};

// Angle wrapped to (-pi, pi].
inline double wrap_angle(double angle) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  double wrapped = std::remainder(angle, kTwoPi);  // in [-pi, pi]
  if (wrapped <= -std::numbers::pi) {
    wrapped += kTwoPi;
  }
  return wrapped;
}

// Right-handed elementary rotations.
inline Eigen::Matrix3d rot_x(double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix();
}
inline Eigen::Matrix3d rot_y(double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix();
}
inline Eigen::Matrix3d rot_z(double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

// R_WB = Rz(psi) Rx(-phi) Ry(-theta).
inline Eigen::Matrix3d rotation_from_angles(const PaperAngles& a) {
  return rot_z(a.psi) * rot_x(-a.phi) * rot_y(-a.theta);
}

inline Eigen::Quaterniond quaternion_from_angles(const PaperAngles& a) {
  return Eigen::AngleAxisd(a.psi, Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(-a.phi, Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(-a.theta, Eigen::Vector3d::UnitY());
}

// Inverse of rotation_from_angles for a proper rotation matrix. At |phi| = 90 deg (thrust
// horizontal along y, a state a quadrotor is never controlled in) theta and psi are not unique;
// the result then keeps theta = atan2(R20, R22) and psi = atan2(-R01, R11) as computed.
inline PaperAngles angles_from_rotation(const Eigen::Matrix3d& r) {
  PaperAngles a;
  a.phi = -std::asin(std::clamp(r(2, 1), -1.0, 1.0));
  a.theta = std::atan2(r(2, 0), r(2, 2));
  a.psi = std::atan2(-r(0, 1), r(1, 1));
  return a;
}

// The quaternion is normalised first; a zero or non-finite quaternion gives NaN angles.
inline PaperAngles angles_from_quaternion(const Eigen::Quaterniond& q) {
  const double norm = q.norm();
  if (!(norm > 0.0) || !std::isfinite(norm)) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan, nan};
  }
  return angles_from_rotation(Eigen::Quaterniond(q.coeffs() / norm).toRotationMatrix());
}

// Unit thrust direction in W: R_WB * e_z.
inline Eigen::Vector3d thrust_direction(const PaperAngles& a) {
  return rotation_from_angles(a).col(2);
}

// omega_B = W * (phi', theta', psi').
inline Eigen::Matrix3d body_rate_matrix(const PaperAngles& a) {
  const double cph = std::cos(a.phi);
  const double sph = std::sin(a.phi);
  const double cth = std::cos(a.theta);
  const double sth = std::sin(a.theta);
  Eigen::Matrix3d w;
  w << -cth, 0.0, sth * cph,  //
      0.0, -1.0, -sph,        //
      sth, 0.0, cth * cph;
  return w;
}

inline Eigen::Vector3d body_rates_from_angle_rates(const PaperAngles& a,
                                                   const Eigen::Vector3d& angle_rates) {
  return body_rate_matrix(a) * angle_rates;
}

// Exact inverse of body_rates_from_angle_rates; singular at |phi| = 90 deg.
inline Eigen::Vector3d angle_rates_from_body_rates(const PaperAngles& a,
                                                   const Eigen::Vector3d& body_rates) {
  const double cph = std::cos(a.phi);
  const double sph = std::sin(a.phi);
  const double cth = std::cos(a.theta);
  const double sth = std::sin(a.theta);
  const double p = body_rates.x();
  const double q = body_rates.y();
  const double r = body_rates.z();
  const double psi_dot = (p * sth + r * cth) / cph;
  return {r * sth - p * cth, -q - sph * psi_dot, psi_dot};
}

// Body angular acceleration that realises paper-angle accelerations (phi'', theta'', psi'')
// at the given angles and angle rates: omega_B' = W eta'' + W' eta'. With the inertia J the
// body torque is J omega_B' + omega_B x J omega_B (the paper's "previous controller").
inline Eigen::Vector3d body_angular_acceleration(const PaperAngles& a,
                                                 const Eigen::Vector3d& angle_rates,
                                                 const Eigen::Vector3d& angle_accels) {
  const double cph = std::cos(a.phi);
  const double sph = std::sin(a.phi);
  const double cth = std::cos(a.theta);
  const double sth = std::sin(a.theta);
  const double dph = angle_rates.x();
  const double dth = angle_rates.y();
  Eigen::Matrix3d w_dot;
  w_dot << sth * dth, 0.0, cth * cph * dth - sth * sph * dph,  //
      0.0, 0.0, -cph * dph,                                    //
      cth * dth, 0.0, -sth * cph * dth - cth * sph * dph;
  return body_rate_matrix(a) * angle_accels + w_dot * angle_rates;
}

// ---- Motive -> project frame ------------------------------------------------------------------

enum class MotiveUpAxis { y, z };

// R_WM: rotates Motive coordinates into project coordinates.
inline Eigen::Matrix3d motive_to_world_rotation(MotiveUpAxis up) {
  if (up == MotiveUpAxis::y) {
    return rot_x(std::numbers::pi / 2.0);
  }
  return Eigen::Matrix3d::Identity();
}

inline Eigen::Quaterniond motive_to_world_quaternion(MotiveUpAxis up) {
  if (up == MotiveUpAxis::y) {
    return Eigen::Quaterniond(Eigen::AngleAxisd(std::numbers::pi / 2.0, Eigen::Vector3d::UnitX()));
  }
  return Eigen::Quaterniond::Identity();
}

inline Eigen::Vector3d motive_position_to_world(MotiveUpAxis up, const Eigen::Vector3d& p_m) {
  return motive_to_world_rotation(up) * p_m;
}

// q_WB = q_WM * q_M * q_WM^-1 (see the header comment). The result is normalised.
inline Eigen::Quaterniond motive_orientation_to_world(MotiveUpAxis up,
                                                      const Eigen::Quaterniond& q_m) {
  const Eigen::Quaterniond r = motive_to_world_quaternion(up);
  Eigen::Quaterniond q = r * q_m * r.conjugate();
  q.normalize();
  return q;
}

}  // namespace hoverlink::estimation
