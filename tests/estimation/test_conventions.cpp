// The axis and angle conventions against independent constructions: Eigen's AngleAxis for the
// rotations, numerical differentiation for the rates, the C header for the float kinematics.
#include "estimation/conventions.hpp"

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

namespace hoverlink::estimation {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

PaperAngles random_angles(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> tilt(-80.0 * kDeg, 80.0 * kDeg);
  std::uniform_real_distribution<double> any(-std::numbers::pi + 1e-6, std::numbers::pi);
  return {tilt(rng), any(rng), any(rng)};
}

double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b);
}

TEST(Conventions, RotationMatrixIsTheDocumentedProduct) {
  std::mt19937_64 rng(1);
  for (int i = 0; i < 200; ++i) {
    const PaperAngles a = random_angles(rng);
    const double cph = std::cos(a.phi), sph = std::sin(a.phi);
    const double cth = std::cos(a.theta), sth = std::sin(a.theta);
    const double cps = std::cos(a.psi), sps = std::sin(a.psi);
    Eigen::Matrix3d expected;  // the closed form written in conventions.hpp
    expected << cps * cth - sps * sph * sth, -sps * cph, -cps * sth - sps * sph * cth,  //
        sps * cth + cps * sph * sth, cps * cph, -sps * sth + cps * sph * cth,           //
        cph * sth, -sph, cph * cth;
    // An independent construction: Eigen's AngleAxis products, with the signs of conventions.h.
    const Eigen::Matrix3d independent = (Eigen::AngleAxisd(a.psi, Eigen::Vector3d::UnitZ()) *
                                         Eigen::AngleAxisd(-a.phi, Eigen::Vector3d::UnitX()) *
                                         Eigen::AngleAxisd(-a.theta, Eigen::Vector3d::UnitY()))
                                            .toRotationMatrix();
    EXPECT_LT((rotation_from_angles(a) - expected).norm(), 1e-14);
    EXPECT_LT((independent - expected).norm(), 1e-14);
    EXPECT_LT((quaternion_from_angles(a).toRotationMatrix() - expected).norm(), 1e-14);
  }
}

TEST(Conventions, PaperModelHoldsLiterally) {
  // m x'' = -u sin(theta), m y'' = u cos(theta) sin(phi), m z'' = u cos(theta) cos(phi) - m g
  // is the statement that the thrust direction at psi = 0 is (-s_th, c_th s_ph, c_th c_ph).
  std::mt19937_64 rng(2);
  for (int i = 0; i < 200; ++i) {
    PaperAngles a = random_angles(rng);
    a.psi = 0.0;
    const Eigen::Vector3d d = thrust_direction(a);
    EXPECT_NEAR(d.x(), -std::sin(a.theta), 1e-14);
    EXPECT_NEAR(d.y(), std::cos(a.theta) * std::sin(a.phi), 1e-14);
    EXPECT_NEAR(d.z(), std::cos(a.theta) * std::cos(a.phi), 1e-14);
  }
}

TEST(Conventions, ThrustPushingPlusXGivesNegativeTheta) {
  // Independent rotation: right-handed about world +y by +15 deg tips body z toward +x.
  const Eigen::Quaterniond q(Eigen::AngleAxisd(15.0 * kDeg, Eigen::Vector3d::UnitY()));
  ASSERT_GT((q * Eigen::Vector3d::UnitZ()).x(), 0.2);  // the thrust pushes +x
  const PaperAngles a = angles_from_quaternion(q);
  EXPECT_LT(a.theta, 0.0);
  EXPECT_NEAR(a.theta, -15.0 * kDeg, 1e-12);
  EXPECT_NEAR(a.phi, 0.0, 1e-12);
  EXPECT_NEAR(a.psi, 0.0, 1e-12);
}

TEST(Conventions, ThrustPushingPlusYGivesPositivePhi) {
  // Right-handed about world +x by -15 deg tips body z toward +y.
  const Eigen::Quaterniond q(Eigen::AngleAxisd(-15.0 * kDeg, Eigen::Vector3d::UnitX()));
  ASSERT_GT((q * Eigen::Vector3d::UnitZ()).y(), 0.2);  // the thrust pushes +y
  const PaperAngles a = angles_from_quaternion(q);
  EXPECT_GT(a.phi, 0.0);
  EXPECT_NEAR(a.phi, 15.0 * kDeg, 1e-12);
  EXPECT_NEAR(a.theta, 0.0, 1e-12);
}

TEST(Conventions, YawIsRightHandedAboutUp) {
  const Eigen::Quaterniond q(Eigen::AngleAxisd(30.0 * kDeg, Eigen::Vector3d::UnitZ()));
  const PaperAngles a = angles_from_quaternion(q);
  EXPECT_NEAR(a.psi, 30.0 * kDeg, 1e-12);
  // The nose (body +x) points 30 deg left of world +x.
  EXPECT_GT((q * Eigen::Vector3d::UnitX()).y(), 0.4);
}

TEST(Conventions, QuaternionAnglesRoundTrip) {
  std::mt19937_64 rng(3);
  for (int i = 0; i < 1000; ++i) {
    const PaperAngles a = random_angles(rng);
    const PaperAngles b = angles_from_quaternion(quaternion_from_angles(a));
    EXPECT_NEAR(b.phi, a.phi, 1e-12);
    EXPECT_NEAR(wrap_angle(b.theta - a.theta), 0.0, 1e-12);
    EXPECT_NEAR(wrap_angle(b.psi - a.psi), 0.0, 1e-12);
  }
  // And quaternion -> angles -> quaternion for random unit quaternions (any attitude except
  // exactly |phi| = 90 deg), up to the quaternion sign; a non-unit quaternion is normalised.
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
    const Eigen::Quaterniond back = quaternion_from_angles(angles_from_quaternion(q));
    EXPECT_LT(angle_between(back, q.normalized()), 1e-7);
  }
}

TEST(Conventions, ZeroOrNonFiniteQuaternionGivesNaN) {
  EXPECT_TRUE(std::isnan(angles_from_quaternion(Eigen::Quaterniond(0, 0, 0, 0)).phi));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(std::isnan(angles_from_quaternion(Eigen::Quaterniond(nan, 0, 0, 1)).theta));
}

// Body rates from R(t): [omega_B]x = R^T R' (central difference).
Eigen::Vector3d numerical_body_rates(const PaperAngles& a, const Eigen::Vector3d& rates, double h) {
  auto at = [&](double t) {
    return rotation_from_angles(
        {a.phi + rates.x() * t, a.theta + rates.y() * t, a.psi + rates.z() * t});
  };
  const Eigen::Matrix3d r_dot = (at(h) - at(-h)) / (2.0 * h);
  const Eigen::Matrix3d w = at(0.0).transpose() * r_dot;
  return {w(2, 1), w(0, 2), w(1, 0)};
}

TEST(Conventions, AngleRatesToBodyRatesAreExact) {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> rate(-3.0, 3.0);
  for (int i = 0; i < 200; ++i) {
    const PaperAngles a = random_angles(rng);
    const Eigen::Vector3d eta_dot(rate(rng), rate(rng), rate(rng));
    const Eigen::Vector3d omega = body_rates_from_angle_rates(a, eta_dot);
    EXPECT_LT((omega - numerical_body_rates(a, eta_dot, 1e-6)).norm(), 1e-7);
    EXPECT_LT((angle_rates_from_body_rates(a, omega) - eta_dot).norm(), 1e-10);
  }
}

TEST(Conventions, SmallAngleSignsMatchTheCHeader) {
  const PaperAngles level{};
  const Eigen::Matrix3d w = body_rate_matrix(level);
  EXPECT_LT((w - Eigen::Matrix3d(paper_to_body_sign().asDiagonal())).norm(), 1e-15);
  EXPECT_EQ(paper_to_body_sign(), Eigen::Vector3d(-1.0, -1.0, 1.0));
}

TEST(Conventions, AgreesWithTheCKinematics) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> rate(-3.0, 3.0);
  for (int i = 0; i < 200; ++i) {
    const PaperAngles a = random_angles(rng);
    const Eigen::Vector3d eta_dot(rate(rng), rate(rng), rate(rng));
    const float paper[3] = {static_cast<float>(eta_dot.x()), static_cast<float>(eta_dot.y()),
                            static_cast<float>(eta_dot.z())};
    float body[3];
    hl_paper_rates_to_body_rates(static_cast<float>(a.phi), static_cast<float>(a.theta), paper,
                                 body);
    const Eigen::Vector3d omega = body_rates_from_angle_rates(a, eta_dot);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(body[k], omega(k), 2e-5);
    }
    float back[3];
    hl_body_rates_to_paper_rates(static_cast<float>(a.phi), static_cast<float>(a.theta), body,
                                 back);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(back[k], eta_dot(k), 2e-4);
    }
  }
}

TEST(Conventions, BodyAngularAccelerationIsTheDerivativeOfTheBodyRates) {
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int i = 0; i < 100; ++i) {
    const PaperAngles a = random_angles(rng);
    const Eigen::Vector3d rates(u(rng), u(rng), u(rng));
    const Eigen::Vector3d accels(u(rng), u(rng), u(rng));
    auto omega_at = [&](double t) {
      const PaperAngles at{a.phi + rates.x() * t + 0.5 * accels.x() * t * t,
                           a.theta + rates.y() * t + 0.5 * accels.y() * t * t,
                           a.psi + rates.z() * t + 0.5 * accels.z() * t * t};
      return body_rates_from_angle_rates(at, rates + accels * t);
    };
    const double h = 1e-6;
    const Eigen::Vector3d numeric = (omega_at(h) - omega_at(-h)) / (2.0 * h);
    EXPECT_LT((body_angular_acceleration(a, rates, accels) - numeric).norm(), 1e-7);
  }
}

TEST(Conventions, MotiveYUpIsARotationNotASwap) {
  const Eigen::Matrix3d r = motive_to_world_rotation(MotiveUpAxis::y);
  EXPECT_NEAR(r.determinant(), 1.0, 1e-15);  // a swap of two axes would have det -1
  EXPECT_LT((r * r.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-15);
  // Motive Y (up) -> world z; Motive X -> world x; Motive Z -> world -y.
  EXPECT_LT((r * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitZ()).norm(), 1e-15);
  EXPECT_LT((r * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitX()).norm(), 1e-15);
  EXPECT_LT((r * Eigen::Vector3d::UnitZ() + Eigen::Vector3d::UnitY()).norm(), 1e-15);
  // facts/natnet.md: position (x, -z, y).
  const Eigen::Vector3d p = motive_position_to_world(MotiveUpAxis::y, {1.0, 2.0, 3.0});
  EXPECT_LT((p - Eigen::Vector3d(1.0, -3.0, 2.0)).norm(), 1e-15);
  // Z-up streams are already in the project frame.
  EXPECT_EQ(motive_to_world_rotation(MotiveUpAxis::z), Eigen::Matrix3d::Identity());
}

TEST(Conventions, MotiveYUpQuaternionIsRotatedAxis) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Quaterniond q = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
    const Eigen::Quaterniond w = motive_orientation_to_world(MotiveUpAxis::y, q);
    // facts/natnet.md: (qx, -qz, qy, qw), up to the overall sign.
    const Eigen::Quaterniond expected(q.w(), q.x(), -q.z(), q.y());
    EXPECT_LT(angle_between(w, expected), 1e-12);
    // The same as conjugation of the rotation matrix.
    const Eigen::Matrix3d r = motive_to_world_rotation(MotiveUpAxis::y);
    EXPECT_LT((w.toRotationMatrix() - r * q.toRotationMatrix() * r.transpose()).norm(), 1e-12);
  }
}

TEST(Conventions, MotiveYUpRigidBodyMotionsMapToPaperAngles) {
  // Yaw about Motive's vertical (Y) by +20 deg is psi = +20 deg.
  const Eigen::Quaterniond yaw(Eigen::AngleAxisd(20.0 * kDeg, Eigen::Vector3d::UnitY()));
  EXPECT_NEAR(angles_from_quaternion(motive_orientation_to_world(MotiveUpAxis::y, yaw)).psi,
              20.0 * kDeg, 1e-12);
  // A tilt that turns the body's up axis (Motive body +Y) toward Motive +X pushes the thrust
  // toward world +x: theta < 0. In Motive that is a right-handed rotation about -Z.
  const Eigen::Quaterniond tilt(Eigen::AngleAxisd(10.0 * kDeg, -Eigen::Vector3d::UnitZ()));
  ASSERT_GT((tilt * Eigen::Vector3d::UnitY()).x(), 0.1);
  const PaperAngles a = angles_from_quaternion(motive_orientation_to_world(MotiveUpAxis::y, tilt));
  EXPECT_NEAR(a.theta, -10.0 * kDeg, 1e-12);
  EXPECT_NEAR(a.phi, 0.0, 1e-12);
  // Toward Motive +Z (world -y): phi < 0.
  const Eigen::Quaterniond side(Eigen::AngleAxisd(10.0 * kDeg, Eigen::Vector3d::UnitX()));
  ASSERT_GT((side * Eigen::Vector3d::UnitY()).z(), 0.1);
  EXPECT_NEAR(angles_from_quaternion(motive_orientation_to_world(MotiveUpAxis::y, side)).phi,
              -10.0 * kDeg, 1e-12);
}

TEST(Conventions, WrapAngle) {
  EXPECT_DOUBLE_EQ(wrap_angle(0.0), 0.0);
  EXPECT_DOUBLE_EQ(wrap_angle(std::numbers::pi), std::numbers::pi);
  EXPECT_DOUBLE_EQ(wrap_angle(-std::numbers::pi), std::numbers::pi);
  EXPECT_NEAR(wrap_angle(3.0 * std::numbers::pi / 2.0), -std::numbers::pi / 2.0, 1e-15);
  EXPECT_NEAR(wrap_angle(-7.0), -7.0 + 2.0 * std::numbers::pi, 1e-15);
}

}  // namespace
}  // namespace hoverlink::estimation
