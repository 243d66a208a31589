// Plant physics: free fall, hover, conservation laws, rotation and torque conventions, rotor
// lag, wind, ground contact, determinism, battery.
#include <cmath>
#include <cstdio>
#include <numbers>

#include <gtest/gtest.h>

#include "hoverlink/shim/airframe.h"
#include "sim/world.hpp"
#include "sim_test_util.hpp"

#include "estimation/conventions.hpp"

namespace hoverlink::sim {
namespace {

using estimation::PaperAngles;
using testing::airborne;
using testing::all;
using testing::bitwise_equal;
using testing::calm_config;
using testing::default_vehicle;
using testing::dragless;

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(Plant, FreeFallFollowsHalfGTSquared) {
  const VehicleParams v = dragless(default_vehicle());
  Plant plant(v, calm_config());
  plant.set_state(airborne(v, 30.0, 0.0));
  plant.set_pwm(all(v.motor.pwm_stop_us));
  for (int k = 1; k <= 2000; ++k) {
    plant.step();
    if (k % 500 == 0) {
      const double t = plant.time();
      // RK4 integrates a quadratic exactly: only rounding remains.
      EXPECT_NEAR(plant.state().position_m.z(), 30.0 - 0.5 * v.gravity_m_s2 * t * t, 1e-10);
      EXPECT_NEAR(plant.state().velocity_m_s.z(), -v.gravity_m_s2 * t, 1e-11);
      EXPECT_NEAR(plant.state().position_m.head<2>().norm(), 0.0, 1e-15);
    }
  }
  EXPECT_DOUBLE_EQ(plant.time(), 2.0);
  EXPECT_FALSE(plant.on_ground());
}

TEST(Plant, HoverThrustEqualsWeightAndVehicleStaysPut) {
  const VehicleParams v = default_vehicle();
  const double pwm = hover_pwm_us(v);  // from the derived thrust curve
  EXPECT_GT(pwm, v.motor.pwm_min_us);
  EXPECT_LT(pwm, v.motor.pwm_max_us);
  World world(v, calm_config());
  world.plant().set_state(airborne(v, 1.0, pwm));
  world.set_pwm(all(pwm));
  const PlantOutputs out = world.outputs();
  EXPECT_NEAR(out.total_thrust_N, v.mass_kg * v.gravity_m_s2, 1e-12 * v.weight_N());
  for (const double t : out.rotor_thrust_N) {
    EXPECT_NEAR(t, v.weight_N() / 4.0, 1e-12);
  }
  EXPECT_NEAR(out.moment_body_N_m.norm(), 0.0, 1e-15);
  world.run_until(10.0);
  EXPECT_NEAR(world.time(), 10.0, 1e-9);
  EXPECT_NEAR((world.state().position_m - Eigen::Vector3d(0, 0, 1)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(world.state().velocity_m_s.norm(), 0.0, 1e-9);
  EXPECT_NEAR(world.state().attitude.angularDistance(Eigen::Quaterniond::Identity()), 0.0, 1e-12);
}

// A tumbling free body: no drag, no thrust, no contact, gravity acting at the CG only.
VehicleParams free_body(double rotor_inertia) {
  VehicleParams v = dragless(default_vehicle());
  v.inertia_kg_m2 = {2.3e-3, 2.8e-3, 5.0e-3, 1.0e-4, -2.0e-4, 5.0e-5};  // full tensor
  v.rotor.thrust_coefficient_N_s2 = 0.0;
  v.rotor.torque_coefficient_N_m_s2 = 0.0;
  v.rotor.inertia_kg_m2 = rotor_inertia;
  return v;
}

void expect_conserved(const VehicleParams& v, const std::array<double, 4>& rotor_speed) {
  SimConfig c = calm_config();
  c.ground.enabled = false;
  Plant plant(v, c);
  PlantState s;
  s.position_m = Eigen::Vector3d(0, 0, 100);
  s.body_rate_rad_s = Eigen::Vector3d(2.0, -1.5, 3.0);
  s.rotor_speed_rad_s = rotor_speed;
  plant.set_state(s);
  PwmUs pwm{};
  for (int i = 0; i < 4; ++i) {  // hold each rotor at its speed
    pwm[i] = rotor_speed[i] == 0.0
                 ? 0.0
                 : pwm_from_duty(v.motor, (rotor_speed[i] - v.motor.speed_offset_rad_s) /
                                              v.motor.speed_per_unit_rad_s);
  }
  plant.set_pwm(pwm);
  const double e0 = plant.rotational_energy_J();
  const Eigen::Vector3d l0 = plant.angular_momentum_world();
  double worst_e = 0.0;
  double worst_l = 0.0;
  for (int k = 0; k < 20000; ++k) {  // 20 s at 1 kHz
    plant.step();
    worst_e = std::max(worst_e, std::abs(plant.rotational_energy_J() - e0) / e0);
    worst_l = std::max(worst_l, (plant.angular_momentum_world() - l0).norm() / l0.norm());
  }
  // Stated tolerance for RK4 at 1 kHz over 20 s: 1e-9 relative.
  EXPECT_LT(worst_e, 1e-9) << "energy drift";
  EXPECT_LT(worst_l, 1e-9) << "angular momentum drift";
  EXPECT_NEAR(plant.state().attitude.norm(), 1.0, 1e-14);
  // It did tumble.
  EXPECT_GT(plant.state().attitude.angularDistance(Eigen::Quaterniond::Identity()), 0.1);
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(plant.state().rotor_speed_rad_s[i], rotor_speed[i], 1e-9);
  }
  std::printf("  relative drift over 20 s: energy %.2e, angular momentum %.2e\n", worst_e, worst_l);
}

TEST(Plant, FreeTumblingBodyConservesEnergyAndAngularMomentum) {
  expect_conserved(free_body(1.5e-5), {0, 0, 0, 0});
}

TEST(Plant, SpinningRotorsGyroscopicCouplingConservesTotalAngularMomentum) {
  // Rotors 0 and 2 fast, 1 and 3 slow: net rotor angular momentum along body z, which
  // couples into the tumbling (omega x h_r); total momentum is still conserved.
  expect_conserved(free_body(1.0e-4), {400, 200, 400, 200});
}

// Runs a dragless hovering vehicle with the listed motors raised by `delta_us` for `seconds`.
World tilted_world(const VehicleParams& v, const std::vector<int>& raised, double delta_us,
                   double seconds) {
  SimConfig c = calm_config();
  World world(v, c);
  const double pwm = hover_pwm_us(v);
  world.plant().set_state(airborne(v, 5.0, pwm));
  PwmUs p = all(pwm);
  for (const int i : raised) {
    p[i] += delta_us;
  }
  world.set_pwm(p);
  world.run_until(seconds);
  return world;
}

// The paper's model (2), with u the total thrust and the angles from the simulated quaternion.
void expect_paper_model_holds(const VehicleParams& v, const World& world) {
  const PlantOutputs out = world.outputs();
  const PaperAngles a = estimation::angles_from_quaternion(world.state().attitude);
  const double u = out.total_thrust_N;
  const double m = v.mass_kg;
  const Eigen::Vector3d acc = out.acceleration_world_m_s2;
  // psi stays 0 (the tilt tests raise one diagonal pair's neighbours: no net yaw moment).
  EXPECT_NEAR(a.psi, 0.0, 1e-9);
  EXPECT_NEAR(m * acc.x(), -u * std::sin(a.theta), 1e-9);
  EXPECT_NEAR(m * acc.y(), u * std::cos(a.theta) * std::sin(a.phi), 1e-9);
  EXPECT_NEAR(m * acc.z(), u * std::cos(a.theta) * std::cos(a.phi) - m * v.gravity_m_s2, 1e-9);
}

TEST(Convention, TiltPushingPlusXGivesNegativeTheta) {
  const VehicleParams v = dragless(default_vehicle());
  // Raising the rear motors (1, 2: x < 0) gives M_y = sum(-x_i T_i) > 0: nose down.
  const World world = tilted_world(v, {1, 2}, 20.0, 0.3);
  const PaperAngles a = estimation::angles_from_quaternion(world.state().attitude);
  EXPECT_GT(world.outputs().acceleration_world_m_s2.x(), 0.1);  // thrust pushes +x
  EXPECT_GT(world.state().velocity_m_s.x(), 0.0);
  EXPECT_LT(a.theta, -2.0 * kDeg);
  EXPECT_NEAR(a.phi, 0.0, 1e-9);
  EXPECT_GT(world.state().body_rate_rad_s.y(), 0.0);  // q ~= -theta'
  expect_paper_model_holds(v, world);
}

TEST(Convention, TiltPushingPlusYGivesPositivePhi) {
  const VehicleParams v = dragless(default_vehicle());
  // Raising the right-hand motors (2, 3: y < 0) gives M_x = sum(y_i T_i) < 0.
  const World world = tilted_world(v, {2, 3}, 20.0, 0.3);
  const PaperAngles a = estimation::angles_from_quaternion(world.state().attitude);
  EXPECT_GT(world.outputs().acceleration_world_m_s2.y(), 0.1);  // thrust pushes +y
  EXPECT_GT(a.phi, 2.0 * kDeg);
  EXPECT_NEAR(a.theta, 0.0, 1e-9);
  EXPECT_LT(world.state().body_rate_rad_s.x(), 0.0);  // p ~= -phi'
  expect_paper_model_holds(v, world);
}

TEST(Convention, IndependentRotationAgrees) {
  // A right-handed rotation about +y by +10 deg turns e_z toward +x: thrust pushes +x.
  const Eigen::Quaterniond pitch(Eigen::AngleAxisd(10 * kDeg, Eigen::Vector3d::UnitY()));
  EXPECT_NEAR(estimation::angles_from_quaternion(pitch).theta, -10 * kDeg, 1e-12);
  // About -x by 10 deg turns e_z toward +y: phi = +10 deg.
  const Eigen::Quaterniond roll(Eigen::AngleAxisd(-10 * kDeg, Eigen::Vector3d::UnitX()));
  EXPECT_NEAR(estimation::angles_from_quaternion(roll).phi, 10 * kDeg, 1e-12);
  // Round trip and the rate maps.
  const PaperAngles a{0.3, -0.2, 2.5};
  const PaperAngles b = estimation::angles_from_rotation(estimation::rotation_from_angles(a));
  EXPECT_NEAR(b.phi, a.phi, 1e-12);
  EXPECT_NEAR(b.theta, a.theta, 1e-12);
  EXPECT_NEAR(b.psi, a.psi, 1e-12);
  const Eigen::Vector3d rates(0.4, -0.7, 1.1);
  EXPECT_NEAR((estimation::angle_rates_from_body_rates(
                   a, estimation::body_rates_from_angle_rates(a, rates)) -
               rates)
                  .norm(),
              0.0, 1e-12);
  // The body rate map against a finite difference of the rotation: omega^ = R^T R'.
  const double h = 1e-6;
  const PaperAngles a2{a.phi + h * rates.x(), a.theta + h * rates.y(), a.psi + h * rates.z()};
  const Eigen::Matrix3d r1 = estimation::rotation_from_angles(a);
  const Eigen::Matrix3d r2 = estimation::rotation_from_angles(a2);
  const Eigen::Matrix3d skew = r1.transpose() * (r2 - r1) / h;
  const Eigen::Vector3d w(skew(2, 1), skew(0, 2), skew(1, 0));
  EXPECT_NEAR((w - estimation::body_rates_from_angle_rates(a, rates)).norm(), 0.0, 1e-5);
}

TEST(Convention, DifferentialThrustSignsFollowAirframeFormulas) {
  const VehicleParams v = dragless(default_vehicle());
  // Raise motors 0 and 1, the +y side.
  const World world = tilted_world(v, {0, 1}, 20.0, 0.2);
  const PlantOutputs out = world.outputs();
  // airframe.h: M_x = sum(y_i T_i), M_y = sum(-x_i T_i), M_z = sum(s_i k T_i).
  double mx = 0, my = 0, mz = 0;
  for (int i = 0; i < 4; ++i) {
    hl_motor_geometry g{};
    ASSERT_EQ(hl_airframe_motor(HL_MIXER_X, static_cast<float>(v.arm_length_m), i, &g), 0);
    mx += g.y_m * out.rotor_thrust_N[i];
    my += -g.x_m * out.rotor_thrust_N[i];
    mz += g.spin * v.drag_to_thrust_ratio_m() * out.rotor_thrust_N[i];
  }
  EXPECT_GT(mx, 0.0);
  EXPECT_NEAR(out.moment_body_N_m.x(), mx, 1e-6 * std::abs(mx));  // float geometry in airframe.h
  EXPECT_NEAR(out.moment_body_N_m.y(), my, 1e-7);
  EXPECT_NEAR(out.moment_body_N_m.z(), mz, 1e-7);
  // Positive M_x rolls the +y side up: p > 0, thrust toward -y, phi < 0.
  EXPECT_GT(world.state().body_rate_rad_s.x(), 0.0);
  const PaperAngles a = estimation::angles_from_quaternion(world.state().attitude);
  EXPECT_LT(a.phi, -1.0 * kDeg);
  EXPECT_LT(out.acceleration_world_m_s2.y(), 0.0);

  // Raise motors 0 and 2 (spin +1): yaw moment along +z, psi grows.
  const World yaw = tilted_world(v, {0, 2}, 40.0, 0.5);
  EXPECT_GT(yaw.outputs().moment_body_N_m.z(), 0.0);
  EXPECT_GT(yaw.state().body_rate_rad_s.z(), 0.0);
  EXPECT_GT(estimation::angles_from_quaternion(yaw.state().attitude).psi, 0.0);

  // Raise the front motors (0, 3): nose up, thrust toward -x, theta > 0.
  const World nose_up = tilted_world(v, {0, 3}, 20.0, 0.2);
  EXPECT_LT(nose_up.outputs().moment_body_N_m.y(), 0.0);
  EXPECT_GT(estimation::angles_from_quaternion(nose_up.state().attitude).theta, 1.0 * kDeg);
}

TEST(Plant, RotorSpeedFollowsFirstOrderLag) {
  const VehicleParams v = default_vehicle();
  SimConfig c = calm_config();
  c.ground.enabled = false;
  Plant plant(v, c);
  const double idle = steady_rotor_speed_rad_s(v.motor, v.motor.pwm_min_us);
  const double full = steady_rotor_speed_rad_s(v.motor, v.motor.pwm_max_us);
  EXPECT_DOUBLE_EQ(idle, v.motor.speed_offset_rad_s);
  EXPECT_DOUBLE_EQ(full, v.motor.speed_offset_rad_s + v.motor.speed_per_unit_rad_s);
  plant.set_state(airborne(v, 50.0, v.motor.pwm_min_us));
  plant.set_pwm(all(v.motor.pwm_max_us));
  const double tau = v.motor.time_constant_up_s;
  while (plant.time() < tau - 1e-9) {
    plant.step();
  }
  const double expected = full - (full - idle) * std::exp(-1.0);
  EXPECT_NEAR(plant.state().rotor_speed_rad_s[0], expected, 1e-8 * full);
  // Below pwm_min the motor stops (decays toward 0).
  plant.set_pwm(all(v.motor.pwm_min_us - 1.0));
  for (int k = 0; k < 2000; ++k) {
    plant.step();
  }
  EXPECT_LT(plant.state().rotor_speed_rad_s[0], 1e-6 * full);
}

World hovering_in_wind(double toward_deg, double speed) {
  const VehicleParams v = default_vehicle();
  SimConfig c = calm_config();
  c.wind.crosswind.enabled = true;
  c.wind.crosswind.speed_m_s = speed;
  c.wind.crosswind.window = {0.0, 100.0};
  c.wind.crosswind.blows_toward_rad = toward_deg * kDeg;
  World world(v, c);
  const double pwm = hover_pwm_us(v);
  world.plant().set_state(airborne(v, 2.0, pwm));
  world.set_pwm(all(pwm));
  world.run_until(3.0);
  return world;
}

TEST(Wind, PushesTheVehicleDownwind) {
  {
    const World w = hovering_in_wind(90.0, 4.3);  // toward +y
    EXPECT_GT(w.state().position_m.y(), 0.1);
    EXPECT_GT(w.state().velocity_m_s.y(), 0.1);
    EXPECT_LT(w.state().velocity_m_s.y(), 4.3);  // never faster than the air
    EXPECT_NEAR(w.state().position_m.x(), 0.0, 1e-9);
    EXPECT_NEAR(w.state().position_m.z(), 2.0, 1e-9);  // drag at the CG: no moment, no climb
    EXPECT_NEAR(w.state().attitude.angularDistance(Eigen::Quaterniond::Identity()), 0.0, 1e-12);
    EXPECT_GT(w.outputs().drag_force_body_N.y(), 0.0);
  }
  {
    const World w = hovering_in_wind(0.0, 4.3);  // toward +x
    EXPECT_GT(w.state().position_m.x(), 0.1);
    EXPECT_NEAR(w.state().position_m.y(), 0.0, 1e-9);
  }
}

TEST(Ground, RestsWithoutDrift) {
  const VehicleParams v = default_vehicle();
  SimConfig c = calm_config();
  World world(v, c);
  EXPECT_TRUE(world.plant().on_ground());
  const Eigen::Vector3d p0 = world.state().position_m;
  EXPECT_NEAR(p0.z(), v.landing_gear.cg_height_m, 1e-3);
  world.set_pwm(all(v.motor.pwm_stop_us));
  world.run_until(20.0);
  EXPECT_NEAR((world.state().position_m - p0).norm(), 0.0, 1e-9);
  EXPECT_NEAR(world.state().velocity_m_s.norm(), 0.0, 1e-9);
  EXPECT_TRUE(world.plant().events().empty());

  // A steady wind on the resting vehicle: friction holds it (bounded, no creep).
  c.wind.steady_m_s = {3.0, 0.0, 0.0};
  World windy(v, c);
  windy.set_pwm(all(v.motor.pwm_stop_us));
  windy.run_until(10.0);
  const Eigen::Vector3d p10 = windy.state().position_m;
  windy.run_until(20.0);
  EXPECT_LT((p10 - p0).head<2>().norm(), 1e-3);
  EXPECT_NEAR((windy.state().position_m - p10).norm(), 0.0, 1e-9);
  EXPECT_TRUE(windy.plant().on_ground());
}

double pwm_for_total_thrust(const VehicleParams& v, double total) {
  return pwm_from_duty(v.motor, thrust_curve(v).duty(total / 4.0));
}

TEST(Ground, TakesOffOnlyWhenThrustExceedsWeight) {
  const VehicleParams v = default_vehicle();
  World world(v, calm_config());
  const double z0 = world.state().position_m.z();
  world.set_pwm(all(pwm_for_total_thrust(v, 0.95 * v.weight_N())));
  world.run_until(3.0);
  EXPECT_TRUE(world.plant().on_ground());
  EXPECT_TRUE(world.plant().events().empty());
  EXPECT_NEAR(world.state().position_m.z(), z0, 1e-3);
  world.set_pwm(all(pwm_for_total_thrust(v, 1.10 * v.weight_N())));
  world.run_until(5.0);
  EXPECT_FALSE(world.plant().on_ground());
  ASSERT_EQ(world.plant().events().size(), 1u);
  const ContactEvent e = world.plant().events()[0];
  EXPECT_EQ(e.kind, ContactEventKind::kLiftoff);
  EXPECT_GT(e.t_s, 3.0);
  EXPECT_LT(e.t_s, 3.3);
  EXPECT_GT(world.state().position_m.z(), z0 + 0.5);
}

TEST(Ground, HardDropTouchdownIsDetectedWithItsImpactSpeed) {
  const VehicleParams v = dragless(default_vehicle());
  World world(v, calm_config());
  const double drop = 0.5;  // feet 0.5 m above the floor, motors off
  world.plant().set_state(airborne(v, v.landing_gear.cg_height_m + drop, 0.0));
  world.set_pwm(all(v.motor.pwm_stop_us));
  world.run_until(3.0);
  const auto events = world.plant().events();
  ASSERT_GE(events.size(), 1u);
  EXPECT_EQ(events[0].kind, ContactEventKind::kTouchdown);
  const double t_impact = std::sqrt(2.0 * drop / v.gravity_m_s2);
  const double v_impact = std::sqrt(2.0 * drop * v.gravity_m_s2);
  EXPECT_NEAR(events[0].t_s, t_impact, 1.5e-3);
  EXPECT_NEAR(events[0].vertical_speed_m_s, -v_impact, v.gravity_m_s2 * 1.5e-3);
  EXPECT_NEAR(events[0].horizontal_speed_m_s, 0.0, 1e-12);
  // A 3 m/s impact may bounce (the damper cannot pull); it ends resting.
  EXPECT_EQ(events.back().kind, ContactEventKind::kTouchdown);
  EXPECT_TRUE(world.plant().on_ground());
  EXPECT_LT(world.state().velocity_m_s.norm(), 1e-4);
  EXPECT_NEAR(world.state().position_m.z(), v.landing_gear.cg_height_m, 1e-3);
}

TEST(Ground, GentleLandingTouchesDownOnceWithoutBounce) {
  const VehicleParams v = default_vehicle();
  World world(v, calm_config());
  // Descending at 0.3 m/s (a landing ramp), feet 2 cm up, thrust at 95 % of the weight.
  const double pwm = pwm_for_total_thrust(v, 0.95 * v.weight_N());
  PlantState s = airborne(v, v.landing_gear.cg_height_m + 0.02, pwm);
  s.velocity_m_s = Eigen::Vector3d(0.1, 0.0, -0.3);
  world.plant().set_state(s);
  world.set_pwm(all(pwm));
  world.run_until(0.5);
  world.set_pwm(all(v.motor.pwm_stop_us));  // motors off once down
  world.run_until(3.0);
  const auto events = world.plant().events();
  ASSERT_EQ(events.size(), 1u) << "bounced";
  EXPECT_EQ(events[0].kind, ContactEventKind::kTouchdown);
  EXPECT_NEAR(events[0].vertical_speed_m_s, -0.32, 0.02);  // 0.3 m/s + 65 ms at 0.05 g
  EXPECT_GT(events[0].horizontal_speed_m_s, 0.05);
  EXPECT_TRUE(world.plant().on_ground());
  EXPECT_LT(world.state().velocity_m_s.norm(), 1e-4);
}

TEST(Ground, EffectRaisesThrustNearTheFloor) {
  const VehicleParams v = default_vehicle();
  SimConfig c = calm_config();
  c.ground.ground_effect = true;
  World world(v, c);
  PlantState s = world.state();
  const double pwm = hover_pwm_us(v);
  s.rotor_speed_rad_s.fill(steady_rotor_speed_rad_s(v.motor, pwm));
  world.plant().set_state(s);
  world.set_pwm(all(pwm));
  const double h = s.position_m.z() + v.rotor.height_m;
  const double ratio = v.rotor.radius_m / (4.0 * h);
  EXPECT_NEAR(world.outputs().total_thrust_N, v.weight_N() / (1.0 - ratio * ratio),
              1e-9 * v.weight_N());
}

PwmUs wobble(const VehicleParams& v, int k) {
  const double base = hover_pwm_us(v);
  PwmUs p{};
  for (int i = 0; i < 4; ++i) {
    p[i] = base + 15.0 * std::sin(0.01 * k + i);
  }
  return p;
}

PlantState run_seeded(std::uint64_t seed, int steps) {
  const VehicleParams v = default_vehicle();
  SimConfig c;  // crosswind and relative Dryden turbulence on
  c.seed = seed;
  c.wind.crosswind.window = {0.0, 100.0};
  World world(v, c);
  world.plant().set_state(airborne(v, 1.0, hover_pwm_us(v)));
  for (int k = 0; k < steps; ++k) {
    world.step(wobble(v, k));
  }
  return world.state();
}

TEST(Determinism, SeededRunsAreBitwiseIdentical) {
  const PlantState a = run_seeded(42, 5000);
  const PlantState b = run_seeded(42, 5000);
  const PlantState c = run_seeded(43, 5000);
  EXPECT_TRUE(bitwise_equal(a, b));
  EXPECT_FALSE(bitwise_equal(a, c));
  EXPECT_GT((a.position_m - c.position_m).norm(), 1e-6);  // turbulence differs
}

TEST(Battery, SagsWithCurrentAndDrainsCharge) {
  VehicleParams v = default_vehicle();
  SimConfig c = calm_config();
  World world(v, c);
  const double pwm = hover_pwm_us(v);
  world.plant().set_state(airborne(v, 2.0, pwm));
  world.set_pwm(all(pwm));
  const PlantOutputs out = world.outputs();
  const double omega = steady_rotor_speed_rad_s(v.motor, pwm);
  const double shaft = 4.0 * v.rotor.torque_coefficient_N_m_s2 * omega * omega * omega;
  EXPECT_NEAR(out.shaft_power_W, shaft, 1e-9 * shaft);
  const double voc = v.battery.cells * v.battery.full_cell_V;
  EXPECT_NEAR(out.battery_voltage_V,
              voc - v.battery.internal_resistance_ohm * out.battery_current_A, 1e-9);
  EXPECT_NEAR(out.battery_voltage_V * out.battery_current_A,
              shaft / v.battery.drive_efficiency + v.battery.avionics_power_W, 1e-6);
  EXPECT_GT(out.battery_current_A, 1.0);
  world.run_until(10.0);
  EXPECT_NEAR(world.state().charge_used_C, out.battery_current_A * 10.0,
              0.01 * out.battery_current_A * 10.0);
  EXPECT_LT(world.outputs().state_of_charge, 1.0);

  // With sag feeding the motors, the same PWM spins the rotors slower than the map.
  c.battery.sag_affects_motors = true;
  World sag(v, c);
  sag.plant().set_state(airborne(v, 2.0, pwm));
  sag.set_pwm(all(pwm));
  sag.run_until(1.0);
  const double scale =
      sag.outputs().battery_voltage_V / (v.battery.cells * v.battery.nominal_cell_V);
  EXPECT_NEAR(sag.state().rotor_speed_rad_s[0], omega * scale, 1e-3 * omega);
}

}  // namespace
}  // namespace hoverlink::sim
