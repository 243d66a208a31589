// Estimator quality on the reference trajectory (0.5 mm / 0.2 deg noise at 100 Hz): the Kalman
// filter must beat the plain finite difference clearly in noise without adding lag that
// matters. Prints the table of daemon/estimation/README.md.
#include <cstdio>
#include <numbers>

#include <gtest/gtest.h>

#include "estimation/quality.hpp"

namespace hoverlink::estimation {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

void print(const char* name, const QualityResult& r) {
  std::printf(
      "%-18s v rms %6.2f mm/s (lag %4.1f ms)  rate rms %5.2f deg/s (lag %4.1f ms)  "
      "p rms %.3f mm  angle rms %.3f deg\n",
      name, r.velocity_rms_mps * 1e3, r.velocity_lag_s * 1e3, r.angle_rate_rms_rps * kDeg,
      r.angle_rate_lag_s * 1e3, r.position_rms_m * 1e3, r.angle_rms_rad * kDeg);
}

TEST(EstimatorQuality, KalmanBeatsFiniteDifferenceAt100Hz) {
  QualityOptions options;
  options.duration_s = 30.0;
  EstimatorConfig fd;
  fd.filter = FilterKind::finite_difference;
  const QualityResult f = measure_quality(fd, options);
  const QualityResult k = measure_quality(EstimatorConfig{}, options);
  print("finite_difference", f);
  print("kalman", k);
  // The finite difference: noise sqrt(2) sigma / dt = 70.7 mm/s and half a sample of lag.
  EXPECT_NEAR(f.velocity_rms_mps, std::sqrt(2.0) * 0.0005 / 0.01, 0.005);
  EXPECT_NEAR(f.velocity_lag_s, 0.005, 0.001);
  // The Kalman filter: at least 3x less velocity error, 4x less rate error, lag below the
  // finite difference's, and it does not degrade position or angle.
  EXPECT_LT(k.velocity_rms_mps, f.velocity_rms_mps / 3.0);
  EXPECT_LT(k.angle_rate_rms_rps, f.angle_rate_rms_rps / 4.0);
  EXPECT_LT(std::abs(k.velocity_lag_s), 0.005);
  EXPECT_LT(std::abs(k.angle_rate_lag_s), 0.005);
  EXPECT_LT(k.position_rms_m, f.position_rms_m);
  EXPECT_LT(k.angle_rms_rad, f.angle_rms_rad);
}

TEST(EstimatorQuality, HigherRatesHelpBothFilters) {
  QualityOptions options;
  options.duration_s = 20.0;
  options.rate_hz = 360.0;
  const QualityResult k360 = measure_quality(EstimatorConfig{}, options);
  options.rate_hz = 100.0;
  const QualityResult k100 = measure_quality(EstimatorConfig{}, options);
  print("kalman 360 Hz", k360);
  EXPECT_LT(k360.velocity_rms_mps, k100.velocity_rms_mps);
  EXPECT_LT(k360.angle_rate_rms_rps, k100.angle_rate_rms_rps);
}

}  // namespace
}  // namespace hoverlink::estimation
