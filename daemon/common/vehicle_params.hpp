// The "vehicle" configuration section: the physical facts about the quadrotor that the
// simulator's plant, the controllers (mass, inertia, g) and the shim's mixer and thrust curve
// (uploaded by the daemon) all share. Values and their sources: config/vehicle.json and
// config/README-vehicle.md. SI units throughout; PWM pulse widths in microseconds.
//
// There are deliberately no defaults in code for the physical values: config/vehicle.json is the
// one place they are stated. Only a few optional keys (products of inertia, spin-down time
// constant, rotational drag) have neutral defaults.
#pragma once

#include <array>
#include <string>

#include "common/config_reader.hpp"

namespace hoverlink {

enum class AirframeLayout { kX, kPlus };  // numbering and geometry: shim/airframe.h

struct VehicleParams {
  std::string name;
  double mass_kg = 0;
  // Local gravity where the vehicle flies (the plant and the controllers use the same value).
  double gravity_m_s2 = 0;

  // Inertia tensor about the centre of gravity in the body frame (FLU). The off-diagonal entries
  // are the tensor elements J_xy = -integral(x y dm) etc. (not the "products of inertia"
  // +integral).
  struct Inertia {
    double xx = 0, yy = 0, zz = 0;
    double xy = 0, xz = 0, yz = 0;
  } inertia_kg_m2;

  AirframeLayout layout = AirframeLayout::kX;
  double arm_length_m = 0;  // centre of gravity to rotor axis, in the rotor plane

  struct Rotor {
    double thrust_coefficient_N_s2 = 0;    // k_f: T = k_f w^2 (w in rad/s)
    double torque_coefficient_N_m_s2 = 0;  // k_m: Q = k_m w^2
    double inertia_kg_m2 = 0;              // J_r: rotor + gear + reflected motor, about the shaft
    double radius_m = 0;  // propeller radius (ground effect, momentum-theory power)
    double height_m = 0;  // rotor plane above the centre of gravity (body z)
  } rotor;

  // PWM -> steady rotor speed: w_ss = speed_per_unit * d + speed_offset,
  // d = (pwm - pwm_min) / (pwm_max - pwm_min) clamped to [0, 1]; motor stopped for pwm < pwm_min.
  struct Motor {
    double pwm_stop_us = 0;  // what the shim sends for "motors off" (must be < pwm_min_us)
    double pwm_min_us = 0;   // lowest running command (idle speed = speed_offset)
    double pwm_max_us = 0;   // full throttle
    double speed_offset_rad_s = 0;
    double speed_per_unit_rad_s = 0;
    double time_constant_up_s = 0;    // first-order lag while speeding up
    double time_constant_down_s = 0;  // ... and while slowing down (defaults to the same)
  } motor;

  // Body-frame aerodynamic drag on the air-relative velocity v_r (body axes, per component):
  // F = -linear .* v_r - quadratic .* |v_r| .* v_r;  rotational: M = -rotational .* omega.
  struct Drag {
    std::array<double, 3> linear_N_s_m{};
    std::array<double, 3> quadratic_N_s2_m2{};
    std::array<double, 3> rotational_N_m_s{};
  } drag;

  // Landing gear: four feet under the arms, at the rotor (x, y) positions scaled by
  // footprint_scale, cg_height_m below the centre of gravity.
  struct LandingGear {
    double cg_height_m = 0;
    double footprint_scale = 1;
  } landing_gear;

  struct Battery {
    int cells = 0;
    double capacity_Ah = 0;
    double full_cell_V = 0;
    double empty_cell_V = 0;
    double nominal_cell_V = 0;  // the voltage at which the PWM -> speed map was measured
    double internal_resistance_ohm = 0;
    double drive_efficiency = 0;  // shaft power / electrical power of motors + ESCs + gears
    double avionics_power_W = 0;
  } battery;

  // k = k_m / k_f (m): the drag-to-thrust ratio of shim/airframe.h's yaw-moment formula.
  [[nodiscard]] double drag_to_thrust_ratio_m() const {
    return rotor.torque_coefficient_N_m_s2 / rotor.thrust_coefficient_N_s2;
  }
  [[nodiscard]] double weight_N() const { return mass_kg * gravity_m_s2; }
};

// Per-motor steady-state thrust as a function of the normalised command d in [0, 1]:
//   T(d) = k_f (w_per_unit d + w_offset)^2 = a0 + a1 d + a2 d^2
// with a2 = k_f w_per_unit^2, a1 = 2 k_f w_per_unit w_offset, a0 = k_f w_offset^2.
// This is exactly the curve the simulator's rotors follow in steady state (no lag, no battery
// sag); the daemon uploads a0, a1, a2 so that the shim inverts the same curve.
struct ThrustCurve {
  double a0 = 0;  // N
  double a1 = 0;  // N
  double a2 = 0;  // N

  [[nodiscard]] double thrust_N(double duty) const;
  // Inverse on [T(0), T(1)]: the duty that gives `thrust_N`, clamped to [0, 1].
  [[nodiscard]] double duty(double thrust_N) const;
  [[nodiscard]] double min_thrust_N() const { return a0; }
  [[nodiscard]] double max_thrust_N() const { return a0 + a1 + a2; }
};

[[nodiscard]] ThrustCurve thrust_curve(const VehicleParams& params);

// The same physical curve written over another origin pulse:
//   T = c0 + c1 d' + c2 d'^2,  d' = (pwm - origin_us) / (pwm_max - origin_us).
// With origin = pwm_stop_us this is the shim's parameterisation (protocol params THRUST_C0..C2,
// PWM_OFF_US = pwm_stop, PWM_IDLE_US = pwm_min, PWM_MAX_US = pwm_max), valid on
// [d'(pwm_min), 1]. Exact: substitute d = alpha d' + beta into a0 + a1 d + a2 d^2.
[[nodiscard]] ThrustCurve thrust_curve_over(const VehicleParams& params, double origin_us);

// d = (pwm - pwm_min) / (pwm_max - pwm_min) clamped to [0, 1], and back.
[[nodiscard]] double duty_from_pwm(const VehicleParams::Motor& motor, double pwm_us);
[[nodiscard]] double pwm_from_duty(const VehicleParams::Motor& motor, double duty);
// Steady rotor speed for a PWM width (0 when stopped, below pwm_min).
[[nodiscard]] double steady_rotor_speed_rad_s(const VehicleParams::Motor& motor, double pwm_us);
// PWM width that holds the vehicle in hover (each motor carrying m g / 4). Throws
// std::domain_error when hover is outside the curve.
[[nodiscard]] double hover_pwm_us(const VehicleParams& params);

// Parses the "vehicle" object (every key validated, unknown keys rejected, cross-checks such as
// pwm_stop < pwm_min < pwm_max and a physically possible inertia tensor). Throws ConfigError.
[[nodiscard]] VehicleParams parse_vehicle_params(ConfigReader& vehicle);
// Reads a file whose top-level object has a "vehicle" key (e.g. config/vehicle.json).
[[nodiscard]] VehicleParams load_vehicle_params(const std::string& file_path);

}  // namespace hoverlink
