// Closed loop on the discrete linear models (tests/control/plant.hpp) through the Controller
// interface: integral action against constant disturbances, saturation with anti-windup, the
// heading frame, the signs, invalid input, reset on arming.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "control/controller.hpp"
#include "control/design.hpp"
#include "plant.hpp"

namespace hoverlink::control {
namespace {

using testing::LinearPlant;

VehicleLimits vehicle(double max_thrust_factor = 3.0) {
  VehicleLimits v;
  v.mass_kg = 0.5;
  v.min_thrust_n = 0.0;
  v.max_thrust_n = max_thrust_factor * v.mass_kg * v.gravity;
  return v;
}

struct FlightRun {
  LinearPlant plant;
  double peak = 0.0;       // largest error in the disturbance's direction
  double overshoot = 0.0;  // largest error of the other sign after the disturbance ends
  int saturated_steps = 0;
  int frozen_steps = 0;
};

// Hover at (0, 0, 0.3) with a disturbance acceleration `d` on `axis` during [t0, t1).
FlightRun hover_with_disturbance(ControllerKind kind, const ControlConfig& config,
                                 const VehicleLimits& v, int axis, double d, double t0, double t1,
                                 double duration, double psi = 0.0) {
  const ControlDesign design = design_controllers(config, v.gravity);
  auto controller = make_controller(kind, config, design, v);
  FlightRun r;
  r.plant.p = {0.0, 0.0, 0.3};
  r.plant.psi = psi;
  Reference ref;
  ref.position = r.plant.p;
  const double T = config.period_s;
  const double direction = d > 0.0 ? 1.0 : -1.0;
  const auto steps = static_cast<int>(std::lround(duration / T));
  for (int k = 0; k < steps; ++k) {
    const double t = k * T;
    Eigen::Vector3d disturbance = Eigen::Vector3d::Zero();
    if (t >= t0 && t < t1) {
      disturbance(axis) = d;
    }
    const ControlOutput out = controller->step(t, r.plant.state(), ref);
    const Diagnostics& diag = out.diagnostics;
    if (diag.thrust.saturated_high || diag.thrust.saturated_low || diag.angle_ref_clamped ||
        diag.tau_phi_saturated || diag.tau_theta_saturated) {
      ++r.saturated_steps;
    }
    if (diag.integration_frozen[static_cast<std::size_t>(axis)]) {
      ++r.frozen_steps;
    }
    r.plant.step(out.command, v, T, disturbance);
    const double e = r.plant.p(axis) - ref.position(axis);
    r.peak = std::max(r.peak, direction * e);
    if (t >= t1) {
      r.overshoot = std::max(r.overshoot, -direction * e);
    }
  }
  return r;
}

double position_error(const FlightRun& r) {
  return (r.plant.p - Eigen::Vector3d(0.0, 0.0, 0.3)).norm();
}

TEST(ClosedLoop, OicRemovesConstantDisturbances) {
  const ControlConfig c = default_control_config();
  for (int axis = 0; axis < 3; ++axis) {
    const double d = axis == 2 ? -0.8 : 0.6;  // thrust deficit (mass error), steady wind
    const FlightRun r =
        hover_with_disturbance(ControllerKind::oic, c, vehicle(), axis, d, 0.0, 1e9, 150.0);
    EXPECT_LT(position_error(r), 1e-4) << "axis " << axis;
    EXPECT_LT(r.plant.v.norm(), 1e-4);
  }
}

TEST(ClosedLoop, PlainLqrKeepsTheSteadyStateErrorItPredicts) {
  const ControlConfig c = default_control_config();
  const ControlDesign design = design_controllers(c, vehicle().gravity);
  const double g = vehicle().gravity;
  // z: u1 = -k_z e = -d  ->  e = d / k_z.
  {
    const double d = -0.8;
    const FlightRun r =
        hover_with_disturbance(ControllerKind::lqr, c, vehicle(), 2, d, 0.0, 1e9, 60.0);
    const double k = design.lqr_of(Subsystem::z).gain()(0);
    EXPECT_NEAR(r.plant.p.z() - 0.3, d / k, 1e-6);
    EXPECT_GT(std::abs(r.plant.p.z() - 0.3), 0.5);
  }
  // x: tau = 0 with theta = d / g  ->  e = -k_theta d / (g k_x).
  {
    const double d = 0.6;
    const FlightRun r =
        hover_with_disturbance(ControllerKind::lqr, c, vehicle(), 0, d, 0.0, 1e9, 60.0);
    const Eigen::RowVectorXd k = design.lqr_of(Subsystem::x_theta).gain();
    EXPECT_NEAR(r.plant.p.x(), -k(2) * d / (g * k(0)), 1e-6);
    EXPECT_GT(std::abs(r.plant.p.x()), 0.3);
  }
}

TEST(ClosedLoop, PidRemovesConstantDisturbancesToo) {
  const ControlConfig c = default_control_config();
  for (int axis = 0; axis < 3; ++axis) {
    const FlightRun r = hover_with_disturbance(ControllerKind::pid, c, vehicle(), axis,
                                               axis == 2 ? -0.8 : 0.6, 0.0, 1e9, 150.0);
    EXPECT_LT(position_error(r), 1e-4) << "axis " << axis;
  }
}

// Anti-windup. Bound (README.md): after a disturbance that saturates the loop for a while, the
// error of the other sign once it ends is at most 30 % of the peak error, and at most 5 % (+5
// mm) above the same loop's recovery overshoot without saturation; without conditional
// integration it is clearly larger (1.5x and more).
// Anti-windup's promise after a saturating disturbance: the recovery overshoots little (no more
// than the unsaturated loop's), much less than without it, and the position error goes to zero.
void expect_bounded_recovery(const char* disturbance, ControllerKind kind, const FlightRun& with,
                             const FlightRun& without, const FlightRun& unsaturated) {
  ASSERT_EQ(unsaturated.saturated_steps, 0) << disturbance << " " << to_string(kind);
  std::printf(
      "%s %s: peak %.3f m; recovery overshoot %.3f m with anti-windup, %.3f m without, %.3f m "
      "unsaturated\n",
      to_string(kind), disturbance, with.peak, with.overshoot, without.overshoot,
      unsaturated.overshoot);
  EXPECT_LE(with.overshoot, 0.30 * with.peak);
  EXPECT_LE(with.overshoot, 1.05 * unsaturated.overshoot + 0.005);
  EXPECT_GT(without.overshoot, 1.5 * with.overshoot);
  EXPECT_LT(position_error(with), 1e-3);
}

TEST(ClosedLoop, AntiWindupBoundsTheRecoveryAfterATiltSaturatingGust) {
  for (const ControllerKind kind : {ControllerKind::oic, ControllerKind::pid}) {
    ControlConfig c = default_control_config();
    // 4.5 m/s^2 for 1 s: more than the tilt limit (0.35 rad, g * 0.35 = 3.4 m/s^2) can hold.
    const FlightRun with = hover_with_disturbance(kind, c, vehicle(), 0, 4.5, 5.0, 6.0, 60.0);
    c.limits.conditional_integration = false;
    const FlightRun without = hover_with_disturbance(kind, c, vehicle(), 0, 4.5, 5.0, 6.0, 60.0);
    ControlConfig linear = default_control_config();
    linear.limits.max_tilt_rad = 1.2;
    const FlightRun unsaturated =
        hover_with_disturbance(kind, linear, vehicle(), 0, 4.5, 5.0, 6.0, 60.0);
    ASSERT_GT(with.saturated_steps, 10) << to_string(kind);
    ASSERT_GT(with.frozen_steps, 10);
    expect_bounded_recovery("gust", kind, with, without, unsaturated);
  }
}

TEST(ClosedLoop, AntiWindupBoundsTheRecoveryAfterAThrustSaturatingDowndraft) {
  for (const ControllerKind kind : {ControllerKind::oic, ControllerKind::pid}) {
    ControlConfig c = default_control_config();
    // -4.5 m/s^2 for 2 s with 1.3 m g of thrust (0.3 g = 2.9 m/s^2 of margin).
    const FlightRun with = hover_with_disturbance(kind, c, vehicle(1.3), 2, -4.5, 5.0, 7.0, 120.0);
    c.limits.conditional_integration = false;
    const FlightRun without =
        hover_with_disturbance(kind, c, vehicle(1.3), 2, -4.5, 5.0, 7.0, 120.0);
    const FlightRun unsaturated = hover_with_disturbance(kind, default_control_config(),
                                                         vehicle(10.0), 2, -4.5, 5.0, 7.0, 120.0);
    ASSERT_GT(with.saturated_steps, 10) << to_string(kind);
    expect_bounded_recovery("downdraft", kind, with, without, unsaturated);
  }
}

TEST(ClosedLoop, IntegratorClampHoldsBeyondItsAuthority) {
  // 3.0 m/s^2 is within the tilt limit but beyond integral_limit_xy (2.5 m/s^2): the integrator
  // clamps and the proportional part holds the rest with a bounded offset.
  const ControlConfig c = default_control_config();
  const ControlDesign design = design_controllers(c, vehicle().gravity);
  auto controller = make_controller(ControllerKind::oic, c, design, vehicle());
  LinearPlant plant;
  plant.p = {0.0, 0.0, 0.3};
  Reference ref;
  ref.position = plant.p;
  ControlOutput out;
  for (int k = 0; k < 3000; ++k) {
    out = controller->step(k * c.period_s, plant.state(), ref);
    plant.step(out.command, vehicle(), c.period_s, {3.0, 0.0, 0.0});
  }
  EXPECT_TRUE(out.diagnostics.integrator_clamped[0]);
  EXPECT_NEAR(std::abs(controller->integrators().x()),
              design.oic_sigma_limit[static_cast<std::size_t>(Subsystem::x_theta)], 1e-12);
  // The remaining 0.5 m/s^2 is held by the plain part: e = k_theta (0.5 / g) / k_x.
  const Eigen::RowVectorXd k = design.oic_of(Subsystem::x_theta).gain();
  EXPECT_NEAR(plant.p.x(), -k(2) * 0.5 / (vehicle().gravity * k(0)), 1e-3);
}

TEST(ClosedLoop, HeadingFrameKeepsTheLoopStableAtAnyYaw) {
  const ControlConfig c = default_control_config();
  for (const double psi : {0.5, std::numbers::pi / 2.0, 2.5, -2.0}) {
    for (int axis = 0; axis < 2; ++axis) {
      const FlightRun r = hover_with_disturbance(ControllerKind::oic, c, vehicle(), axis, 0.6, 0.0,
                                                 1e9, 100.0, psi);
      EXPECT_LT(position_error(r), 1e-4) << "psi " << psi << " axis " << axis;
    }
  }
}

TEST(ClosedLoop, SignsFollowTheConvention) {
  const ControlConfig c = default_control_config();
  const ControlDesign design = design_controllers(c, vehicle().gravity);
  for (const ControllerKind kind :
       {ControllerKind::oic, ControllerKind::lqr, ControllerKind::pid}) {
    auto controller = make_controller(kind, c, design, vehicle());
    VehicleState s;
    s.position = {0.2, 0.0, 0.3};  // ahead of the reference in +x
    Reference ref;
    ref.position = {0.0, 0.0, 0.3};
    // The thrust must tilt toward -x: theta must grow (x'' = -g theta).
    EXPECT_GT(controller->step(0.0, s, ref).command.tau_theta, 0.0) << to_string(kind);
    controller->reset();
    s.position = {0.0, 0.2, 0.3};  // ahead in +y: tilt toward -y, phi must fall (y'' = g phi)
    EXPECT_LT(controller->step(0.0, s, ref).command.tau_phi, 0.0) << to_string(kind);
    controller->reset();
    s.position = {0.0, 0.0, 0.2};  // below: more thrust than hover
    EXPECT_GT(controller->step(0.0, s, ref).command.thrust_n,
              vehicle().mass_kg * vehicle().gravity);
  }
}

TEST(ClosedLoop, NestedFormEqualsTheStateFeedbackInsideTheLimits) {
  const ControlConfig c = default_control_config();
  const ControlDesign design = design_controllers(c, vehicle().gravity);
  auto controller = make_controller(ControllerKind::oic, c, design, vehicle());
  VehicleState s;
  s.position = {0.05, -0.04, 0.32};
  s.velocity = {0.1, 0.05, -0.02};
  s.angles = {0.02, -0.03, 0.0};
  s.angle_rates = {0.1, -0.2, 0.0};
  Reference ref;
  ref.position = {0.0, 0.0, 0.3};
  const ControlOutput out = controller->step(0.0, s, ref);
  Eigen::VectorXd xi_x(5);
  xi_x << 0.05, 0.1, -0.03, -0.2, 0.0;
  Eigen::VectorXd xi_y(5);
  xi_y << -0.04, 0.05, 0.02, 0.1, 0.0;
  EXPECT_NEAR(out.command.tau_theta, -design.oic_of(Subsystem::x_theta).gain().dot(xi_x), 1e-12);
  EXPECT_NEAR(out.command.tau_phi, -design.oic_of(Subsystem::y_phi).gain().dot(xi_y), 1e-12);
  Eigen::VectorXd xi_z(3);
  xi_z << 0.02, -0.02, 0.0;
  EXPECT_NEAR(out.diagnostics.u1, -design.oic_of(Subsystem::z).gain().dot(xi_z), 1e-12);
  // First step integrates T * e.
  EXPECT_NEAR(out.diagnostics.integrators.z(), c.period_s * 0.02, 1e-15);
  EXPECT_NEAR(out.diagnostics.integrators.x(), c.period_s * 0.05, 1e-15);
}

TEST(ClosedLoop, ResetOnArmingClearsTheIntegrators) {
  const ControlConfig c = default_control_config();
  const ControlDesign design = design_controllers(c, vehicle().gravity);
  for (const ControllerKind kind : {ControllerKind::oic, ControllerKind::pid}) {
    auto controller = make_controller(kind, c, design, vehicle());
    VehicleState s;
    s.position = {0.1, 0.1, 0.1};
    Reference ref;
    for (int k = 0; k < 20; ++k) {
      controller->step(k * c.period_s, s, ref);
    }
    EXPECT_GT(controller->integrators().norm(), 0.01);
    controller->reset();
    EXPECT_EQ(controller->integrators(), Eigen::Vector3d::Zero());
    // The first step after a reset integrates one period, whatever time has passed.
    const ControlOutput out = controller->step(1000.0, s, ref);
    EXPECT_NEAR(out.diagnostics.dt_s, c.period_s, 1e-15);
  }
}

TEST(ClosedLoop, NonFiniteInputGivesASafeCommand) {
  const ControlConfig c = default_control_config();
  const ControlDesign design = design_controllers(c, vehicle().gravity);
  for (const ControllerKind kind :
       {ControllerKind::oic, ControllerKind::lqr, ControllerKind::pid}) {
    auto controller = make_controller(kind, c, design, vehicle());
    VehicleState s;
    s.position.x() = std::numeric_limits<double>::quiet_NaN();
    const ControlOutput out = controller->step(0.0, s, Reference{});
    EXPECT_TRUE(out.diagnostics.input_invalid);
    EXPECT_EQ(out.command.thrust_n, vehicle().min_thrust_n);
    EXPECT_EQ(out.command.tau_phi, 0.0);
    EXPECT_EQ(out.command.tau_theta, 0.0);
    EXPECT_EQ(controller->integrators(), Eigen::Vector3d::Zero());
    Reference bad;
    bad.velocity.z() = std::numeric_limits<double>::infinity();
    EXPECT_TRUE(controller->step(0.05, VehicleState{}, bad).diagnostics.input_invalid);
  }
}

TEST(ClosedLoop, ReferenceFeedForwardTracksARampWithoutLag) {
  // A constant-velocity reference with velocity feed-forward: no steady lag for OIC and PID.
  const ControlConfig c = default_control_config();
  const ControlDesign design = design_controllers(c, vehicle().gravity);
  for (const ControllerKind kind :
       {ControllerKind::oic, ControllerKind::pid, ControllerKind::lqr}) {
    auto controller = make_controller(kind, c, design, vehicle());
    LinearPlant plant;
    plant.p = {0.0, 0.0, 0.3};
    plant.v = {0.2, -0.1, 0.05};
    for (int k = 0; k < 400; ++k) {
      const double t = k * c.period_s;
      Reference ref;
      ref.velocity = {0.2, -0.1, 0.05};
      ref.position = Eigen::Vector3d(0.0, 0.0, 0.3) + ref.velocity * t;
      const ControlOutput out = controller->step(t, plant.state(), ref);
      plant.step(out.command, vehicle(), c.period_s, Eigen::Vector3d::Zero());
      if (k == 399) {
        EXPECT_LT((plant.p - (ref.position + ref.velocity * c.period_s)).norm(), 1e-9)
            << to_string(kind);
      }
    }
  }
}

TEST(ClosedLoop, TiltTargetIsBoundedForLargeErrors) {
  // 5 m away: the linear law would ask for about k_x * 5 / k_theta = 0.9 rad of tilt.
  const ControlConfig c = default_control_config();
  const ControlDesign design = design_controllers(c, vehicle().gravity);
  for (const ControllerKind kind :
       {ControllerKind::oic, ControllerKind::lqr, ControllerKind::pid}) {
    auto controller = make_controller(kind, c, design, vehicle());
    LinearPlant plant;
    plant.p = {0.0, 0.0, 0.3};
    Reference ref;
    ref.position = {5.0, -5.0, 0.3};
    double max_tilt = 0.0;
    for (int k = 0; k < 1200; ++k) {
      const ControlOutput out = controller->step(k * c.period_s, plant.state(), ref);
      EXPECT_LE(std::abs(out.diagnostics.theta_ref), c.limits.max_tilt_rad);
      EXPECT_LE(std::abs(out.diagnostics.phi_ref), c.limits.max_tilt_rad);
      plant.step(out.command, vehicle(), c.period_s, Eigen::Vector3d::Zero());
      max_tilt = std::max({max_tilt, std::abs(plant.theta), std::abs(plant.phi)});
    }
    EXPECT_LE(max_tilt, 1.1 * c.limits.max_tilt_rad) << to_string(kind);
    EXPECT_LT((plant.p - ref.position).norm(), 0.01) << to_string(kind);
  }
}

}  // namespace
}  // namespace hoverlink::control
