// Sensor models: IMU/AHRS schedule, noise and biases, latency, conventions; mocap schedule,
// latency, noise, pivot, occlusion, dropouts, interpolation; radio inputs.
#include <cmath>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "sim/sensors.hpp"
#include "sim/world.hpp"
#include "sim_test_util.hpp"

#include "estimation/conventions.hpp"

namespace hoverlink::sim {
namespace {

using testing::airborne;
using testing::all;
using testing::calm_config;
using testing::default_vehicle;

constexpr double kDeg = std::numbers::pi / 180.0;

struct Stats {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d sd = Eigen::Vector3d::Zero();
};

Stats stats_of(const std::vector<Eigen::Vector3d>& v) {
  Stats s;
  for (const auto& x : v) s.mean += x;
  s.mean /= static_cast<double>(v.size());
  for (const auto& x : v) s.sd += (x - s.mean).cwiseAbs2();
  s.sd = (s.sd / static_cast<double>(v.size() - 1)).cwiseSqrt();
  return s;
}

TEST(Imu, SamplesAt200HzWithNoiseAndBiasAtRest) {
  const VehicleParams v = default_vehicle();
  const SimConfig c = calm_config();
  World world(v, c);
  world.set_pwm(all(v.motor.pwm_stop_us));
  ImuModel imu(c.imu, c.seed);
  std::vector<Eigen::Vector3d> gyro, accel, angles;
  std::vector<double> times;
  if (imu.due(world.time())) imu.capture(world.state(), world.outputs());
  while (world.time() < 10.0 - 1e-9) {
    world.step();
    if (imu.due(world.time())) {
      const ImuSample& s = imu.capture(world.state(), world.outputs());
      times.push_back(s.t_s);
      gyro.push_back(s.gyro_rad_s - imu.gyro_bias());
      accel.push_back(s.accel_m_s2 - imu.accel_bias());
      angles.push_back(Eigen::Vector3d(s.angles.phi, s.angles.theta, s.angles.psi) -
                       imu.angle_bias());
    }
  }
  ASSERT_EQ(times.size(), 2000u);  // 10 s at 200 Hz after the one at t = 0
  for (std::size_t i = 0; i < times.size(); ++i) {
    EXPECT_NEAR(times[i], 0.005 * static_cast<double>(i + 1), 1e-9);
  }
  const double g = v.gravity_m_s2;
  const Stats a = stats_of(accel);
  EXPECT_NEAR((a.mean - Eigen::Vector3d(0, 0, g)).norm(), 0.0, 1e-3);  // specific force at rest
  const double accel_sd = c.imu.accel_noise_density_m_s2_rthz * std::sqrt(c.imu.rate_hz);
  const Stats w = stats_of(gyro);
  const double gyro_sd = c.imu.gyro_noise_density_rad_s_rthz * std::sqrt(c.imu.rate_hz);
  for (int i = 0; i < 3; ++i) {
    // Bias random walk moves the bias within the run: the removed bias is the final one, so
    // allow the walk's spread on the mean.
    EXPECT_NEAR(w.mean[i], 0.0, 3 * c.imu.gyro_bias_random_walk_rad_s_rts * std::sqrt(10.0) + 1e-3);
    EXPECT_NEAR(w.sd[i], gyro_sd, 0.1 * gyro_sd);
    EXPECT_NEAR(a.sd[i], accel_sd, 0.1 * accel_sd + 1e-3);
  }
  const Stats ang = stats_of(angles);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(ang.mean[i], 0.0, 0.3 * c.imu.angle_bias_sigma_rad[i] + 1e-4);
    EXPECT_NEAR(ang.sd[i], c.imu.angle_noise_rad[i], 0.25 * c.imu.angle_noise_rad[i]);
  }
  for (int i = 0; i < 3; ++i) {  // biases are bounded by their configured spread (5 sigma)
    EXPECT_LT(std::abs(imu.angle_bias()[i]), 5 * c.imu.angle_bias_sigma_rad[i]);
  }
}

TEST(Imu, NoiselessAnglesAndRatesMatchTheConvention) {
  const VehicleParams v = default_vehicle();
  ImuConfig ic;
  ic.gyro_noise_density_rad_s_rthz = ic.gyro_bias_random_walk_rad_s_rts = 0;
  ic.gyro_bias_initial_rad_s = 0;
  ic.accel_noise_density_m_s2_rthz = ic.accel_bias_random_walk_m_s2_rts = 0;
  ic.accel_bias_initial_m_s2 = 0;
  ic.angle_noise_rad = {0, 0, 0};
  ic.angle_bias_sigma_rad = {0, 0, 0};
  ImuModel imu(ic, 5);
  PlantState s;
  const PaperAngles truth{12 * kDeg, -7 * kDeg, 150 * kDeg};
  s.attitude = Eigen::Quaterniond(estimation::rotation_from_angles(truth));
  s.body_rate_rad_s = Eigen::Vector3d(0.3, -0.2, 0.5);
  PlantOutputs out;
  out.specific_force_body_m_s2 = Eigen::Vector3d(0.1, 0.2, 9.0);
  const ImuSample& m = imu.capture(s, out);
  EXPECT_NEAR(m.angles.phi, truth.phi, 1e-12);
  EXPECT_NEAR(m.angles.theta, truth.theta, 1e-12);
  EXPECT_NEAR(m.angles.psi, truth.psi, 1e-12);
  EXPECT_EQ(m.gyro_rad_s, s.body_rate_rad_s);
  EXPECT_EQ(m.accel_m_s2, out.specific_force_body_m_s2);
  EXPECT_NEAR(
      (estimation::body_rates_from_angle_rates(m.angles, m.angle_rates_rad_s) - s.body_rate_rad_s)
          .norm(),
      0.0, 1e-12);
}

TEST(Imu, LatencyDelaysAvailability) {
  ImuConfig ic;
  ic.latency_s = 0.0025;
  ImuModel imu(ic, 1);
  PlantState s;
  PlantOutputs out;
  EXPECT_FALSE(imu.latest(0.0).has_value());
  s.t_s = 0.0;
  imu.capture(s, out);
  EXPECT_FALSE(imu.latest(0.002).has_value());
  EXPECT_EQ(imu.latest(0.0025)->index, 0u);
  s.t_s = 0.005;
  imu.capture(s, out);
  EXPECT_EQ(imu.latest(0.006)->index, 0u);
  EXPECT_EQ(imu.latest(0.0075)->index, 1u);
}

TEST(Mocap, FramesAt100HzWithLatencyNoiseAndFloorPivot) {
  const VehicleParams v = default_vehicle();
  const SimConfig c = calm_config();
  World world(v, c);
  world.set_pwm(all(v.motor.pwm_stop_us));
  MocapModel mocap(c.mocap, v, c.seed);
  std::vector<MocapSample> frames;
  while (world.time() < 20.0 - 1e-9) {
    world.step();
    mocap.observe(world.previous_state(), world.state());
    while (auto f = mocap.pop(world.time())) {
      EXPECT_LE(f->delivery_s, world.time());
      frames.push_back(*f);
    }
  }
  ASSERT_GE(frames.size(), 1998u);
  std::vector<Eigen::Vector3d> pos, rot;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto& f = frames[i];
    EXPECT_EQ(f.frame, i);
    EXPECT_NEAR(f.exposure_s, 0.01 * static_cast<double>(i), 1e-9);
    EXPECT_GE(f.delivery_s - f.exposure_s, c.mocap.latency_s);
    EXPECT_LT(f.delivery_s - f.exposure_s, c.mocap.latency_s + c.mocap.latency_jitter_s);
    EXPECT_TRUE(f.tracking_valid);
    pos.push_back(f.position_m);
    const Eigen::AngleAxisd aa(f.attitude);
    rot.push_back(aa.angle() * aa.axis());
  }
  const Stats p = stats_of(pos);
  const Stats r = stats_of(rot);
  // Pivot on the floor plane under the CG: z = 0 (less the static foot deflection).
  EXPECT_NEAR(p.mean.z(), 0.0, 5e-4);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(p.sd[i], c.mocap.position_noise_m, 0.1 * c.mocap.position_noise_m);
    EXPECT_NEAR(r.sd[i], c.mocap.orientation_noise_rad, 0.1 * c.mocap.orientation_noise_rad);
  }
  EXPECT_EQ(mocap.stats().dropped, 0u);
}

TEST(Mocap, OcclusionWindowsAndDropouts) {
  const VehicleParams v = default_vehicle();
  SimConfig c = calm_config();
  c.mocap.occlusions = {{0.3, 0.5}};
  c.mocap.dropout_probability = 0.2;
  World world(v, c);
  MocapModel mocap(c.mocap, v, 9);
  std::vector<MocapSample> frames;
  while (world.time() < 50.0 - 1e-9) {
    world.step();
    mocap.observe(world.previous_state(), world.state());
    while (auto f = mocap.pop(world.time())) frames.push_back(*f);
  }
  const auto& st = mocap.stats();
  EXPECT_EQ(st.exposures, 5000u);
  EXPECT_NEAR(static_cast<double>(st.dropped), 1000.0, 150.0);  // binomial, sd 28
  EXPECT_EQ(frames.size() + st.dropped, 5000u);
  std::size_t invalid = 0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto& f = frames[i];
    const bool in_window = f.exposure_s >= 0.3 - 1e-9 && f.exposure_s < 0.5 - 1e-9;
    EXPECT_EQ(f.tracking_valid, !in_window) << f.exposure_s;
    if (!f.tracking_valid) {
      ++invalid;
      ASSERT_GT(i, 0u);
      if (!frames[i - 1].tracking_valid) {
        EXPECT_EQ(f.position_m, frames[i - 1].position_m);  // stale, held
      }
    }
    if (i > 0) {
      EXPECT_GT(f.frame, frames[i - 1].frame);  // gaps where dropped
    }
  }
  EXPECT_EQ(invalid, st.invalid);
  EXPECT_GT(invalid, 10u);
}

TEST(Mocap, RandomOcclusionEpisodes) {
  const VehicleParams v = default_vehicle();
  SimConfig c = calm_config();
  c.mocap.random_occlusion_rate_hz = 0.5;
  c.mocap.random_occlusion_mean_s = 0.2;
  World world(v, c);
  MocapModel mocap(c.mocap, v, 4);
  while (world.time() < 100.0 - 1e-9) {
    world.step();
    mocap.observe(world.previous_state(), world.state());
    while (mocap.pop(world.time())) {
    }
  }
  // About 50 episodes of 0.2 s: roughly 10 % of 10,000 frames.
  EXPECT_GT(mocap.stats().invalid, 400u);
  EXPECT_LT(mocap.stats().invalid, 2000u);
}

TEST(Mocap, InterpolatesBetweenStepsAtAnyRate) {
  const VehicleParams v = testing::dragless(default_vehicle());
  SimConfig c = calm_config();
  c.mocap.rate_hz = 120;  // not a divisor of the 1 kHz plant rate
  c.mocap.position_noise_m = 0;
  c.mocap.orientation_noise_rad = 0;
  c.mocap.pivot_offset_body_m = std::array<double, 3>{0, 0, 0};
  World world(v, c);
  world.plant().set_state(airborne(v, 20.0, 0.0));
  world.set_pwm(all(v.motor.pwm_stop_us));
  MocapModel mocap(c.mocap, v, 1);
  int n = 0;
  while (world.time() < 1.0 - 1e-9) {
    world.step();
    mocap.observe(world.previous_state(), world.state());
    while (auto f = mocap.pop(world.time())) {
      const double t = f->exposure_s;
      EXPECT_NEAR(f->exposure_s, n / 120.0, 1e-12);
      // Free fall is a quadratic: Hermite interpolation is exact.
      EXPECT_NEAR(f->position_m.z(), 20.0 - 0.5 * v.gravity_m_s2 * t * t, 1e-9);
      ++n;
    }
  }
  EXPECT_GE(n, 118);
}

TEST(Radio, ReturnsTheConfiguredCalibrationInputs) {
  RadioConfig rc;
  rc.inputs = {0.1, -0.2, 0.05, 0.0};
  const RadioModel radio(rc);
  EXPECT_EQ(radio.read(12.0), rc.inputs);
}

}  // namespace
}  // namespace hoverlink::sim
