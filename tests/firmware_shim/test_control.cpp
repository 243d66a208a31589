// The shim's control laws: IMU roll/pitch loop, onboard yaw OIC, the map from the paper's
// normalised torques to a body moment (checked against rigid-body kinematics built with Eigen
// from R_WB = Rz(psi) Rx(-phi) Ry(-theta)), and the world-vertical projection.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "hoverlink/conventions.h"
#include "hoverlink/shim/control.h"
#include "shim_rig.hpp"

using shimtest::default_params;

namespace {

Eigen::Matrix3d rotation(double phi, double theta, double psi) {
  using Eigen::AngleAxisd;
  using Eigen::Vector3d;
  return (AngleAxisd(psi, Vector3d::UnitZ()) * AngleAxisd(-phi, Vector3d::UnitX()) *
          AngleAxisd(-theta, Vector3d::UnitY()))
      .toRotationMatrix();
}

Eigen::Vector3d vee(const Eigen::Matrix3d& s) {
  return {s(2, 1), s(0, 2), s(1, 0)};
}

// Body rates along eta(t) = eta0 + eta_dot0 t + tau t^2 / 2, from R^T R' by central differences.
Eigen::Vector3d body_rate_at(const Eigen::Vector3d& eta0, const Eigen::Vector3d& eta_dot0,
                             const Eigen::Vector3d& tau, double t) {
  const double h = 1e-6;
  auto eta = [&](double s) { return eta0 + eta_dot0 * s + 0.5 * tau * s * s; };
  const Eigen::Vector3d a = eta(t - h), b = eta(t + h), c = eta(t);
  const Eigen::Matrix3d rdot = (rotation(b[0], b[1], b[2]) - rotation(a[0], a[1], a[2])) / (2 * h);
  return vee(rotation(c[0], c[1], c[2]).transpose() * rdot);
}

}  // namespace

TEST(ShimControl, WrapPi) {
  EXPECT_NEAR(hl_wrap_pi(0.5f), 0.5f, 1e-7f);
  EXPECT_NEAR(hl_wrap_pi(3.5f), 3.5f - 6.2831853f, 1e-5f);
  EXPECT_NEAR(hl_wrap_pi(-3.5f), -3.5f + 6.2831853f, 1e-5f);
  EXPECT_NEAR(hl_wrap_pi(6.2f + 6.2831853f), 6.2f - 6.2831853f, 1e-4f);
  for (int k = 0; - 20.0f + 0.37f * static_cast<float>(k) < 20.0f; ++k) {
    const float a = -20.0f + 0.37f * static_cast<float>(k);
    const float w = hl_wrap_pi(a);
    EXPECT_LE(std::fabs(w), 3.1416f);
    EXPECT_NEAR(std::remainder(a - w, 6.2831853f), 0.0f, 1e-4f);
  }
}

TEST(ShimControl, ImuAttitudeLoopIsADampingLoopClampedToItsLimit) {
  auto p = default_params();
  float out[2];
  hl_imu_attitude_loop(p.data(), 0.1f, -0.05f, 0.2f, 0.0f, out);
  EXPECT_NEAR(out[0], -(20.0f * 0.1f + 4.0f * 0.2f), 1e-6f);
  EXPECT_NEAR(out[1], -(20.0f * -0.05f), 1e-6f);
  hl_imu_attitude_loop(p.data(), 5.0f, -5.0f, 0.0f, 0.0f, out);
  EXPECT_FLOAT_EQ(out[0], -30.0f);
  EXPECT_FLOAT_EQ(out[1], 30.0f);
  p[HL_P_ATT_KP_ROLL] = p[HL_P_ATT_KD_ROLL] = p[HL_P_ATT_KP_PITCH] = p[HL_P_ATT_KD_PITCH] = 0.0f;
  hl_imu_attitude_loop(p.data(), 0.3f, 0.3f, 1.0f, 1.0f, out);  // gains may be zero
  EXPECT_EQ(out[0], 0.0f);
  EXPECT_EQ(out[1], 0.0f);
}

TEST(ShimControl, YawOicRunsAtItsPeriodAndHoldsBetween) {
  const auto p = default_params();
  hl_yaw_oic y;
  hl_yaw_oic_reset(&y);
  const std::uint32_t t0 = 0xFFFFFF00u;  // across the clock's wrap
  int updates = 0;
  float last = 0.0f;
  for (std::uint32_t k = 0; k < 60; ++k) {  // 300 ms at 5 ms
    const float psi = 0.2f + 0.01f * static_cast<float>(k);
    const float tau = hl_yaw_oic_step(&y, p.data(), 50u, psi, 0.0f, t0 + 5u * k);
    if (k % 10 == 0) {
      ++updates;
      const float e = psi;
      EXPECT_NEAR(tau, hl_clampf(-(0.3917f * e + 0.0228f * (y.sigma - 0.05f * e)), 20.0f), 1e-6f)
          << k;
    } else {
      EXPECT_EQ(tau, last) << "held between updates, k=" << k;
    }
    last = tau;
  }
  EXPECT_EQ(updates, 6);
}

TEST(ShimControl, YawIntegratorIntegratesTheErrorAndIsClamped) {
  auto p = default_params();
  hl_yaw_oic y;
  hl_yaw_oic_reset(&y);
  for (std::uint32_t k = 0; k < 10; ++k) hl_yaw_oic_step(&y, p.data(), 50u, 0.4f, 0.0f, 50u * k);
  EXPECT_NEAR(y.sigma, 10 * 0.05f * 0.4f, 1e-6f);
  for (std::uint32_t k = 10; k < 200; ++k) hl_yaw_oic_step(&y, p.data(), 50u, 0.4f, 0.0f, 50u * k);
  EXPECT_FLOAT_EQ(y.sigma, p[HL_P_PSI_INTEGRAL_LIMIT]);
  hl_yaw_oic_reset(&y);
  EXPECT_EQ(y.sigma, 0.0f);
  // the error is wrapped: 3.1 against -3.1 is a small negative error
  p[HL_P_PSI_REF] = -3.1f;
  const float tau = hl_yaw_oic_step(&y, p.data(), 50u, 3.1f, 0.0f, 0u);
  EXPECT_NEAR(tau, -0.3917f * (6.2f - 6.2831853f), 1e-4f);
}

TEST(ShimControl, YawOicRegulatesTheDoubleIntegratorAgainstADisturbance) {
  // psi'' = tau + d at 1 kHz, the OIC at its 50 ms design period, from 0.5 rad off
  const auto p = default_params();
  hl_yaw_oic y;
  hl_yaw_oic_reset(&y);
  double psi = 0.5, rate = 0.0;
  const double disturbance = 0.01;  // rad/s^2: the integrator must remove its offset
  for (std::uint32_t ms = 0; ms < 300000; ++ms) {
    const float tau =
        hl_yaw_oic_step(&y, p.data(), 50u, static_cast<float>(psi), static_cast<float>(rate), ms);
    rate += 0.001 * (tau + disturbance);
    psi += 0.001 * rate;
  }
  EXPECT_NEAR(psi, 0.0, 0.01);
  EXPECT_NEAR(rate, 0.0, 0.01);
  EXPECT_NEAR(-0.0228f * y.sigma, -disturbance, 0.003);  // the integral carries the disturbance
}

TEST(ShimControl, BodyMomentAtRestIsTheConventionsFormula) {
  const float J[3] = {0.0023f, 0.0028f, 0.005f};
  const float zero[3] = {0, 0, 0};
  const float tau[3] = {1.5f, -2.0f, 0.7f};
  float m[3];
  hl_body_moment(J, 0.0f, 0.0f, zero, zero, tau, m);
  EXPECT_NEAR(m[0], -J[0] * 1.5f, 1e-9f);
  EXPECT_NEAR(m[1], -J[1] * -2.0f, 1e-9f);
  EXPECT_NEAR(m[2], J[2] * 0.7f, 1e-9f);
}

TEST(ShimControl, BodyMomentRealisesThePaperAccelerationsExactly) {
  // For random attitudes, rates and torques, the moment must produce (through Euler's
  // equations) the body acceleration that the trajectory eta'' = tau needs.
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> ang(-0.6, 0.6), rate(-2.0, 2.0), acc(-20.0, 20.0);
  const Eigen::Vector3d Jd(0.0023, 0.0028, 0.005);
  const float J[3] = {0.0023f, 0.0028f, 0.005f};
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d eta(ang(rng), ang(rng), 3 * ang(rng));
    const Eigen::Vector3d eta_dot(rate(rng), rate(rng), rate(rng));
    const Eigen::Vector3d tau(acc(rng), acc(rng), acc(rng));
    const double h = 1e-4;
    const Eigen::Vector3d w = body_rate_at(eta, eta_dot, tau, 0.0);
    const Eigen::Vector3d w_dot =
        (body_rate_at(eta, eta_dot, tau, h) - body_rate_at(eta, eta_dot, tau, -h)) / (2 * h);
    const Eigen::Vector3d expect = Jd.asDiagonal() * w_dot + w.cross(Jd.asDiagonal() * w);

    const float ed[3] = {static_cast<float>(eta_dot[0]), static_cast<float>(eta_dot[1]),
                         static_cast<float>(eta_dot[2])};
    const float wf[3] = {static_cast<float>(w[0]), static_cast<float>(w[1]),
                         static_cast<float>(w[2])};
    const float tf[3] = {static_cast<float>(tau[0]), static_cast<float>(tau[1]),
                         static_cast<float>(tau[2])};
    float m[3];
    hl_body_moment(J, static_cast<float>(eta[0]), static_cast<float>(eta[1]), ed, wf, tf, m);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(m[i], expect[i], 2e-5 + 1e-4 * std::fabs(expect[i])) << "k=" << k << " i=" << i;
    }
  }
}

TEST(ShimControl, WorldVerticalIsTheThirdRowOfRwb) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ang(-1.2, 1.2), val(-10.0, 10.0);
  for (int k = 0; k < 500; ++k) {
    const double phi = ang(rng), theta = ang(rng), psi = 2.5 * ang(rng);
    const Eigen::Vector3d v(val(rng), val(rng), val(rng));
    const double expect = (rotation(phi, theta, psi) * v)[2];
    const float vf[3] = {static_cast<float>(v[0]), static_cast<float>(v[1]),
                         static_cast<float>(v[2])};
    EXPECT_NEAR(hl_world_vertical(static_cast<float>(phi), static_cast<float>(theta), vf), expect,
                1e-4);
    EXPECT_NEAR(hl_cos_tilt(static_cast<float>(phi), static_cast<float>(theta)),
                rotation(phi, theta, psi)(2, 2), 1e-6);
  }
  // at rest the accelerometer reads the reaction to gravity: its world vertical is +g
  const Eigen::Matrix3d r = rotation(0.3, -0.2, 1.0);
  const Eigen::Vector3d f = r.transpose() * Eigen::Vector3d(0, 0, HL_STANDARD_GRAVITY);
  const float ff[3] = {static_cast<float>(f[0]), static_cast<float>(f[1]),
                       static_cast<float>(f[2])};
  EXPECT_NEAR(hl_world_vertical(0.3f, -0.2f, ff), HL_STANDARD_GRAVITY, 1e-5);
}

// The model's sign convention (DESIGN.md): tilting so that thrust pushes +x needs theta < 0;
// a positive tau_theta must therefore make the vehicle's thrust lean toward -x.
TEST(ShimControl, PositiveThetaLeansThrustTowardMinusX) {
  const Eigen::Vector3d d = rotation(0.0, 0.2, 0.0) * Eigen::Vector3d::UnitZ();
  EXPECT_LT(d[0], 0.0);
  const Eigen::Vector3d e = rotation(0.2, 0.0, 0.0) * Eigen::Vector3d::UnitZ();
  EXPECT_GT(e[1], 0.0);
}

// firmware_shim/README.md tells the Rabbit port how to get the paper angles from the IMU's
// orientation (R_WB): phi = -asin(R[2][1]), theta = atan2(R[2][0], R[2][2]),
// psi = atan2(-R[0][1], R[1][1]). Checked here, with the rates' axis flip from a NED-axes gyro.
TEST(ShimControl, PaperAnglesFromARotationMatrixAsThePortingGuideSays) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> ang(-1.4, 1.4), yaw(-3.1, 3.1);
  for (int k = 0; k < 1000; ++k) {
    const double phi = ang(rng), theta = 2.2 * ang(rng), psi = yaw(rng);
    const Eigen::Matrix3d r = rotation(phi, theta, psi);
    EXPECT_NEAR(-std::asin(r(2, 1)), phi, 1e-9);
    EXPECT_NEAR(std::atan2(r(2, 0), r(2, 2)), theta, 1e-9);
    EXPECT_NEAR(std::atan2(-r(0, 1), r(1, 1)), psi, 1e-9);
  }
  // a sensor with x forward, y right, z down (NED body axes) measures the FLU vector
  // (vx, -vy, -vz): p = gx, q = -gy, r = -gz; f = (ax, -ay, -az)
  const Eigen::Matrix3d flu_from_frd = Eigen::Vector3d(1, -1, -1).asDiagonal();
  const Eigen::Vector3d w_frd(0.1, 0.2, 0.3);
  const Eigen::Vector3d w_flu = flu_from_frd * w_frd;
  EXPECT_DOUBLE_EQ(w_flu[1], -0.2);
  EXPECT_DOUBLE_EQ(w_flu[2], -0.3);
}
