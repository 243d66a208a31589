// Reference generator: ramps at the configured rates, continuity of position and velocity,
// velocity and acceleration feed-forward consistent with the position, phases.
#include "control/reference.hpp"

#include <cmath>

#include <gtest/gtest.h>

namespace hoverlink::control {
namespace {

// Samples the reference every millisecond and checks continuity and consistency.
void expect_smooth(const ReferenceGenerator& g, double t0, double t1, double v_max_xy,
                   double v_max_z, double a_max) {
  const double h = 0.001;
  Reference previous = g.sample(t0);
  for (int k = 0; t0 + (k + 1) * h <= t1; ++k) {
    const double t = t0 + (k + 1) * h;  // an integer count: time does not drift by adding the step
    const Reference r = g.sample(t);
    // Position and velocity continuous (a jump would show as a large step).
    EXPECT_LT((r.position - previous.position).norm(), 1.01 * h * std::max(v_max_xy, v_max_z) * 2.0)
        << t;
    EXPECT_LT((r.velocity - previous.velocity).norm(), 1.01 * h * a_max * 2.0) << t;
    // The velocity is the derivative of the position (midpoint rule, exact for piecewise
    // quadratic position away from segment joins).
    EXPECT_LT(
        ((r.position - previous.position) / h - 0.5 * (r.velocity + previous.velocity)).norm(),
        1e-6 + h * a_max)
        << t;
    EXPECT_LE(r.velocity.head<2>().cwiseAbs().maxCoeff(), v_max_xy + 1e-9);
    EXPECT_LE(std::abs(r.velocity.z()), v_max_z + 1e-9);
    EXPECT_LE(r.acceleration.cwiseAbs().maxCoeff(), a_max + 1e-12);
    previous = r;
  }
}

TEST(Reference, TakeoffClimbsAtTheClimbRateToTheHoverHeight) {
  ReferenceConfig c;  // 0.3 m, 0.45 m/s, 1 m/s^2
  ReferenceGenerator g(c);
  const Eigen::Vector3d ground(0.4, -0.2, 0.05);
  g.takeoff(10.0, ground);
  EXPECT_EQ(g.phase(10.0), FlightPhase::takeoff);
  EXPECT_EQ(g.sample(10.0).position, ground);
  EXPECT_EQ(g.sample(10.0).velocity, Eigen::Vector3d::Zero());
  // 0.25 m at 0.45 m/s with 1 m/s^2: triangular (peak sqrt(a d) = 0.5 > 0.45 -> trapezoid?)
  double peak = 0.0;
  for (int k = 0; 10.0 + k * 0.001 < 13.0; ++k) {
    const double t = 10.0 + k * 0.001;
    peak = std::max(peak, g.sample(t).velocity.z());
    EXPECT_NEAR(g.sample(t).position.x(), 0.4, 1e-15);
  }
  EXPECT_NEAR(peak, 0.45, 1e-3);
  expect_smooth(g, 10.0, 13.0, c.horizontal_speed_mps, c.climb_rate_mps, c.max_accel_mps2);
  // Rest at the hover height after d / v + v / a = 0.25 / 0.45 + 0.45 = 1.006 s.
  EXPECT_NEAR(g.sample(11.01).position.z(), 0.3, 1e-12);
  EXPECT_EQ(g.phase(11.01), FlightPhase::hover);
  EXPECT_EQ(g.phase(10.9), FlightPhase::takeoff);
  EXPECT_DOUBLE_EQ(g.ground_height(), 0.05);
}

TEST(Reference, PaperRampIsTheLimitOfLargeAcceleration) {
  ReferenceConfig c;
  c.max_accel_mps2 = 20.0;
  ReferenceGenerator g(c);
  g.takeoff(0.0, {0.0, 0.0, 0.0});
  // z_ref = 0.45 t until 0.3 m (the paper), within the short acceleration phases.
  for (int k = 0; 0.05 + k * 0.05 < 0.6; ++k) {
    const double t = 0.05 + k * 0.05;
    EXPECT_NEAR(g.sample(t).position.z(), 0.45 * t, 0.006) << t;
    EXPECT_NEAR(g.sample(t).velocity.z(), 0.45, 1e-9) << t;
  }
  EXPECT_NEAR(g.sample(1.0).position.z(), 0.3, 1e-12);
}

TEST(Reference, GotoMidMoveIsContinuous) {
  ReferenceConfig c;
  ReferenceGenerator g(c);
  g.takeoff(0.0, {0.0, 0.0, 0.0});
  g.go_to(2.0, {1.0, 0.5, 0.6});
  EXPECT_EQ(g.phase(2.5), FlightPhase::moving);
  // Redirect while moving: the velocity carries over.
  const Reference before = g.sample(3.0);
  g.go_to(3.0, {-1.0, 0.0, 0.4});
  const Reference after = g.sample(3.0);
  EXPECT_LT((after.position - before.position).norm(), 1e-12);
  EXPECT_LT((after.velocity - before.velocity).norm(), 1e-12);
  expect_smooth(g, 3.0, 12.0, c.horizontal_speed_mps,
                std::max(c.climb_rate_mps, c.descent_rate_mps), c.max_accel_mps2);
  EXPECT_LT((g.sample(20.0).position - Eigen::Vector3d(-1.0, 0.0, 0.4)).norm(), 1e-12);
  EXPECT_EQ(g.phase(20.0), FlightPhase::hover);
  // Going down uses the descent rate.
  double fastest = 0.0;
  for (int k = 0; 3.0 + k * 0.01 < 12.0; ++k) {
    const double t = 3.0 + k * 0.01;
    fastest = std::min(fastest, g.sample(t).velocity.z());
  }
  EXPECT_NEAR(fastest, -c.descent_rate_mps, 1e-3);
}

TEST(Reference, LandingDescendsBelowTheGroundHeightAndEnds) {
  ReferenceConfig c;
  ReferenceGenerator g(c);
  g.takeoff(0.0, {0.2, 0.1, 0.05});
  g.go_to(3.0, {0.8, 0.1, 0.3});
  g.land(3.5);  // while still moving in x: x comes to rest without reversing
  EXPECT_EQ(g.phase(3.6), FlightPhase::landing);
  const Reference start = g.sample(3.5);
  double x_max = start.position.x();
  for (int k = 0; 3.5 + k * 0.001 < 10.0; ++k) {
    const double t = 3.5 + k * 0.001;
    const Reference r = g.sample(t);
    EXPECT_GE(r.position.x(), x_max - 1e-12);  // monotone: no reversal
    x_max = std::max(x_max, r.position.x());
  }
  expect_smooth(g, 3.5, 10.0, c.horizontal_speed_mps, c.descent_rate_mps, c.max_accel_mps2);
  EXPECT_NEAR(g.sample(10.0).position.z(), 0.05 - c.touchdown_margin_m, 1e-12);
  EXPECT_EQ(g.phase(10.0), FlightPhase::landed);
}

TEST(Reference, AxisProfileFromAnyStartState) {
  // Moving away from the target faster than allowed: decelerate, reverse, cruise, stop.
  AxisProfile p;
  p.plan(0.0, 0.0, -1.5, 2.0, 0.5, 1.0);
  const double h = 0.001;
  AxisProfile::Sample prev = p.at(0.0);
  EXPECT_EQ(prev.v, -1.5);
  for (int k = 0; (k + 1) * h < p.end_time() + 1.0; ++k) {
    const double t = (k + 1) * h;
    const AxisProfile::Sample s = p.at(t);
    EXPECT_LT(std::abs(s.v - prev.v), 1.01 * h * 1.0);
    EXPECT_LT(std::abs(s.p - prev.p - 0.5 * h * (s.v + prev.v)), 1e-6);
    prev = s;
  }
  EXPECT_EQ(p.at(p.end_time()).p, 2.0);
  EXPECT_EQ(p.at(p.end_time() + 5.0).v, 0.0);
  // Overshooting start (moving toward the target too fast to stop): brake past it and return.
  p.plan(0.0, 0.0, 2.0, 0.5, 0.5, 1.0);
  double furthest = 0.0;
  for (int k = 0; k * 0.01 < p.end_time(); ++k) {
    const double t = k * 0.01;
    furthest = std::max(furthest, p.at(t).p);
  }
  EXPECT_NEAR(furthest, 2.0, 1e-3);  // v^2 / 2a
  EXPECT_NEAR(p.at(p.end_time()).p, 0.5, 1e-12);
  // Already there: nothing to do.
  p.plan(1.0, 0.3, 0.0, 0.3, 0.5, 1.0);
  EXPECT_EQ(p.end_time(), 1.0);
  EXPECT_EQ(p.at(2.0).p, 0.3);
}

TEST(Reference, HoldIsIdle) {
  ReferenceGenerator g(ReferenceConfig{});
  g.hold(1.0, {0.1, 0.2, 0.05});
  EXPECT_EQ(g.phase(5.0), FlightPhase::idle);
  EXPECT_EQ(g.sample(5.0).position, Eigen::Vector3d(0.1, 0.2, 0.05));
  EXPECT_EQ(g.sample(5.0).yaw, 0.0);
}

}  // namespace
}  // namespace hoverlink::control
