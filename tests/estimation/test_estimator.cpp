// The estimator front end (dropouts, reordering, invalid samples, jumps, relocation, health)
// and its filters.
#include "estimation/estimator.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

namespace hoverlink::estimation {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Constant velocity and yaw rate, no noise.
PoseSample sample_at(double t, const Eigen::Vector3d& v = {0.3, -0.2, 0.1}, double yaw_rate = 0.5) {
  PoseSample s;
  s.time_s = t;
  s.position_m = Eigen::Vector3d(1.0, 2.0, 0.3) + v * t;
  s.orientation = quaternion_from_angles({0.05, -0.03, 0.2 + yaw_rate * t});
  return s;
}

EstimatorConfig config_of(FilterKind kind) {
  EstimatorConfig c;
  c.filter = kind;
  return c;
}

class EstimatorKinds : public testing::TestWithParam<FilterKind> {};

TEST_P(EstimatorKinds, TracksConstantVelocity) {
  Estimator e(config_of(GetParam()));
  for (int k = 0; k <= 300; ++k) {
    EXPECT_TRUE(e.push(sample_at(0.01 * k)).accepted);
  }
  const StateEstimate s = e.estimate(3.0);
  EXPECT_TRUE(s.valid());
  EXPECT_LT((s.position - sample_at(3.0).position_m).norm(), 1e-6);
  EXPECT_LT((s.velocity - Eigen::Vector3d(0.3, -0.2, 0.1)).norm(), 1e-5);
  EXPECT_NEAR(s.angle_rates.z(), 0.5, 1e-5);
  EXPECT_NEAR(s.angles.psi, 0.2 + 1.5, 1e-6);
  EXPECT_NEAR(s.angle_rates.x(), 0.0, 1e-5);
  // Body rates from the exact map.
  EXPECT_LT((s.body_rates - body_rates_from_angle_rates(s.angles, s.angle_rates)).norm(), 1e-12);
}

TEST_P(EstimatorKinds, DroppedFramesAreCountedAndBridged) {
  Estimator e(config_of(GetParam()));
  for (int k = 0; k <= 100; ++k) {
    e.push(sample_at(0.01 * k));
  }
  // Frames 101..105 lost.
  for (int k = 106; k <= 200; ++k) {
    EXPECT_TRUE(e.push(sample_at(0.01 * k)).accepted) << k;
  }
  const EstimatorHealth h = e.health(2.0);
  EXPECT_EQ(h.dropped, 5U);
  EXPECT_EQ(h.accepted, 196U);
  EXPECT_EQ(h.rejected_total(), 0U);
  EXPECT_NEAR(h.nominal_rate_hz, 100.0, 0.1);
  EXPECT_LT((e.estimate(2.0).velocity - Eigen::Vector3d(0.3, -0.2, 0.1)).norm(), 1e-5);
}

TEST_P(EstimatorKinds, LongGapRestartsWithTheMeanVelocity) {
  Estimator e(config_of(GetParam()));
  for (int k = 0; k <= 100; ++k) {
    e.push(sample_at(0.01 * k));
  }
  const PushResult r = e.push(sample_at(2.0));  // a 1 s gap > reinit_gap_s
  EXPECT_TRUE(r.accepted);
  EXPECT_TRUE(r.initialised);
  EXPECT_EQ(e.health(2.0).reinitialisations, 1U);
  EXPECT_LT((e.estimate(2.0).velocity - Eigen::Vector3d(0.3, -0.2, 0.1)).norm(), 1e-9);
  EXPECT_NEAR(e.estimate(2.0).angle_rates.z(), 0.5, 1e-9);
}

TEST_P(EstimatorKinds, ReorderedAndDuplicateFramesAreRejectedAndCounted) {
  Estimator e(config_of(GetParam()));
  for (int k = 0; k <= 100; ++k) {
    e.push(sample_at(0.01 * k));
  }
  const StateEstimate before = e.estimate(1.0);
  PushResult r = e.push(sample_at(0.995));  // older than the last accepted (1.00)
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.reason, Rejection::out_of_order);
  r = e.push(sample_at(1.0));
  EXPECT_EQ(r.reason, Rejection::duplicate);
  const StateEstimate after = e.estimate(1.0);
  EXPECT_EQ(before.position, after.position);
  EXPECT_EQ(before.velocity, after.velocity);
  EXPECT_EQ(e.health(1.0).count(Rejection::out_of_order), 1U);
  EXPECT_EQ(e.health(1.0).count(Rejection::duplicate), 1U);
  EXPECT_TRUE(e.push(sample_at(1.01)).accepted);
}

TEST_P(EstimatorKinds, TrackingInvalidAndNonFiniteSamplesAreRejected) {
  Estimator e(config_of(GetParam()));
  for (int k = 0; k <= 50; ++k) {
    e.push(sample_at(0.01 * k));
  }
  PoseSample s = sample_at(0.51);
  s.tracking_valid = false;
  s.position_m.x() = 100.0;  // garbage that must not be used
  EXPECT_EQ(e.push(s).reason, Rejection::tracking_invalid);
  s = sample_at(0.52);
  s.position_m.y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(e.push(s).reason, Rejection::non_finite);
  s = sample_at(0.53);
  s.orientation = Eigen::Quaterniond(0, 0, 0, 0);
  EXPECT_EQ(e.push(s).reason, Rejection::non_finite);
  s = sample_at(0.54);
  s.time_s = std::numeric_limits<double>::infinity();
  EXPECT_EQ(e.push(s).reason, Rejection::non_finite);
  EXPECT_TRUE(e.push(sample_at(0.55)).accepted);
  const EstimatorHealth h = e.health(0.55);
  EXPECT_EQ(h.count(Rejection::tracking_invalid), 1U);
  EXPECT_EQ(h.count(Rejection::non_finite), 3U);
  EXPECT_LT((e.estimate(0.55).position - sample_at(0.55).position_m).norm(), 1e-6);
  EXPECT_TRUE(e.estimate(0.55).position.allFinite());
}

TEST_P(EstimatorKinds, AJumpIsRejectedAndTheTrackContinues) {
  Estimator e(config_of(GetParam()));
  for (int k = 0; k <= 100; ++k) {
    e.push(sample_at(0.01 * k));
  }
  PoseSample jump = sample_at(1.01);
  jump.position_m.x() += 0.5;  // 50 m/s for one frame: a swapped rigid body
  EXPECT_EQ(e.push(jump).reason, Rejection::position_jump);
  PoseSample flip = sample_at(1.02);
  flip.orientation =
      flip.orientation * Eigen::Quaterniond(Eigen::AngleAxisd(90 * kDeg, Eigen::Vector3d::UnitX()));
  EXPECT_EQ(e.push(flip).reason, Rejection::attitude_jump);
  // A small glitch within the speed bound but beyond the acceleration bound.
  PoseSample glitch = sample_at(1.03);
  glitch.position_m.z() += 0.035;
  EXPECT_EQ(e.push(glitch).reason, Rejection::position_jump);
  for (int k = 104; k <= 150; ++k) {
    EXPECT_TRUE(e.push(sample_at(0.01 * k)).accepted) << k;
  }
  const EstimatorHealth h = e.health(1.5);
  EXPECT_EQ(h.count(Rejection::position_jump), 2U);
  EXPECT_EQ(h.count(Rejection::attitude_jump), 1U);
  EXPECT_EQ(h.relocations, 0U);
  EXPECT_FALSE(h.relocating);
  EXPECT_LT((e.estimate(1.5).velocity - Eigen::Vector3d(0.3, -0.2, 0.1)).norm(), 1e-3);
}

TEST_P(EstimatorKinds, ARealRelocationIsAcceptedAfterConsistentSamples) {
  EstimatorConfig c = config_of(GetParam());
  c.gating.relocation_samples = 5;
  Estimator e(c);
  for (int k = 0; k <= 100; ++k) {
    e.push(sample_at(0.01 * k));
  }
  // From 1.01 s on the body really is 1.2 m away (Motive re-acquired it elsewhere).
  const Eigen::Vector3d offset(1.2, 0.0, 0.0);
  for (int k = 101; k <= 104; ++k) {
    PoseSample s = sample_at(0.01 * k);
    s.position_m += offset;
    const PushResult r = e.push(s);
    EXPECT_EQ(r.reason, Rejection::position_jump);
    EXPECT_FALSE(r.relocated);
    EXPECT_TRUE(e.health(0.01 * k).relocating);
  }
  PoseSample fifth = sample_at(1.05);
  fifth.position_m += offset;
  const PushResult r = e.push(fifth);
  EXPECT_TRUE(r.accepted);
  EXPECT_TRUE(r.relocated);
  EXPECT_TRUE(r.initialised);
  EXPECT_EQ(e.health(1.05).relocations, 1U);
  EXPECT_EQ(e.health(1.05).count(Rejection::position_jump), 4U);
  EXPECT_FALSE(e.health(1.05).relocating);
  EXPECT_LT((e.estimate(1.05).position - fifth.position_m).norm(), 1e-9);
  // Its velocity comes from the consistent run.
  EXPECT_LT((e.estimate(1.05).velocity - Eigen::Vector3d(0.3, -0.2, 0.1)).norm(), 1e-6);
  for (int k = 106; k <= 130; ++k) {
    PoseSample s = sample_at(0.01 * k);
    s.position_m += offset;
    EXPECT_TRUE(e.push(s).accepted) << k;
  }
}

TEST_P(EstimatorKinds, InconsistentJumpsDoNotRelocate) {
  Estimator e(config_of(GetParam()));
  for (int k = 0; k <= 100; ++k) {
    e.push(sample_at(0.01 * k));
  }
  // Garbage scattered in space (no physical track, and always further than 5 m/s could go in
  // the 0.4 s it lasts): never accepted, never relocates.
  for (int k = 101; k <= 140; ++k) {
    PoseSample s = sample_at(0.01 * k);
    s.position_m.x() += (k % 2 == 0 ? 1.0 : -1.0) * (3.0 + 0.01 * k);
    EXPECT_FALSE(e.push(s).accepted);
  }
  EXPECT_EQ(e.health(1.4).relocations, 0U);
  EXPECT_EQ(e.health(1.4).count(Rejection::position_jump), 40U);
  EXPECT_FALSE(e.estimate(1.4).fresh);  // 0.4 s without an accepted sample
}

TEST_P(EstimatorKinds, HealthReportsAgeRateAndFreshness) {
  Estimator e(config_of(GetParam()));
  EXPECT_FALSE(e.health(0.0).initialised);
  EXPECT_FALSE(e.estimate(0.0).initialised);
  for (int k = 0; k <= 360; ++k) {
    e.push(sample_at(k / 360.0));
  }
  EstimatorHealth h = e.health(1.0 + 0.004);
  EXPECT_TRUE(h.initialised);
  EXPECT_TRUE(h.fresh);
  EXPECT_NEAR(h.sample_age_s, 0.004, 1e-12);
  EXPECT_NEAR(h.rate_hz, 360.0, 0.5);
  h = e.health(1.3);
  EXPECT_FALSE(h.fresh);
  EXPECT_FALSE(e.estimate(1.3).valid());
  EXPECT_TRUE(e.estimate(1.1).valid());
}

TEST_P(EstimatorKinds, EstimateExtrapolatesToNowWithinTheCap) {
  Estimator e(config_of(GetParam()));
  for (int k = 0; k <= 100; ++k) {
    e.push(sample_at(0.01 * k));
  }
  const Eigen::Vector3d v(0.3, -0.2, 0.1);
  EXPECT_LT((e.estimate(1.02).position - (sample_at(1.0).position_m + 0.02 * v)).norm(), 1e-6);
  // Capped at max_prediction_s (0.1 s).
  EXPECT_LT((e.estimate(1.5).position - (sample_at(1.0).position_m + 0.1 * v)).norm(), 1e-6);
  // Never backwards.
  EXPECT_LT((e.estimate(0.9).position - sample_at(1.0).position_m).norm(), 1e-6);
  EstimatorConfig c = config_of(GetParam());
  c.predict_to_now = false;
  Estimator held(c);
  for (int k = 0; k <= 100; ++k) {
    held.push(sample_at(0.01 * k));
  }
  EXPECT_LT((held.estimate(1.02).position - sample_at(1.0).position_m).norm(), 1e-6);
}

TEST_P(EstimatorKinds, YawThroughPlusMinusPiIsContinuous) {
  Estimator e(config_of(GetParam()));
  // psi runs from 170 deg through 180 to -170 deg at 1 rad/s.
  for (int k = 0; k <= 100; ++k) {
    PoseSample s = sample_at(0.01 * k, Eigen::Vector3d::Zero(), 0.0);
    s.orientation = quaternion_from_angles({0.0, 0.0, 170.0 * kDeg + 1.0 * 0.01 * k});
    EXPECT_TRUE(e.push(s).accepted) << k;
  }
  const StateEstimate s = e.estimate(1.0);
  EXPECT_NEAR(s.angle_rates.z(), 1.0, 1e-5);
  EXPECT_NEAR(s.angles.psi, wrap_angle(170.0 * kDeg + 1.0), 1e-6);
  EXPECT_LE(s.angles.psi, std::numbers::pi);
  EXPECT_EQ(e.health(1.0).rejected_total(), 0U);
}

TEST_P(EstimatorKinds, ResetForgetsTheStateButKeepsCounters) {
  Estimator e(config_of(GetParam()));
  for (int k = 0; k <= 10; ++k) {
    e.push(sample_at(0.01 * k));
  }
  e.push(sample_at(0.05));  // out of order
  e.reset();
  EXPECT_FALSE(e.estimate(0.1).initialised);
  EXPECT_EQ(e.health(0.1).count(Rejection::out_of_order), 1U);
  EXPECT_TRUE(e.push(sample_at(0.05)).initialised);  // a fresh start accepts any time
}

INSTANTIATE_TEST_SUITE_P(Filters, EstimatorKinds,
                         testing::Values(FilterKind::kalman, FilterKind::finite_difference),
                         [](const testing::TestParamInfo<FilterKind>& info) {
                           return std::string(to_string(info.param));
                         });

TEST(Estimator, FromMotiveMapsYUpIntoTheProjectFrame) {
  const Eigen::Quaterniond tilt(Eigen::AngleAxisd(10.0 * kDeg, -Eigen::Vector3d::UnitZ()));
  const PoseSample s = PoseSample::from_motive(MotiveUpAxis::y, 1.5, {0.1, 0.3, -0.2}, tilt, true);
  EXPECT_EQ(s.time_s, 1.5);
  EXPECT_LT((s.position_m - Eigen::Vector3d(0.1, 0.2, 0.3)).norm(), 1e-15);
  EXPECT_NEAR(angles_from_quaternion(s.orientation).theta, -10.0 * kDeg, 1e-12);
}

TEST(Estimator, KalmanCovarianceStaysSymmetricPositiveDefiniteWithIrregularTimestamps) {
  AxisFilter f(FilterKind::kalman, 0.0005, 20.0, false);
  f.init(0.0, 0.0, 0.0, 5.0, 15.0);
  double t = 0.0;
  for (int k = 0; k < 5000; ++k) {
    t += (k % 7 == 0) ? 0.0125 : ((k % 3 == 0) ? 0.0028 : 0.0087);
    f.update(t, std::sin(t));
    const Eigen::Matrix3d& p = f.covariance();
    ASSERT_LT((p - p.transpose()).norm(), 1e-18);
    ASSERT_GT(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(p).eigenvalues().minCoeff(), 0.0);
  }
  EXPECT_NEAR(f.value().v, std::cos(t), 0.02);
}

}  // namespace
}  // namespace hoverlink::estimation
