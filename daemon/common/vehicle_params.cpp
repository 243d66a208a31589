#include "common/vehicle_params.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hoverlink {

double ThrustCurve::thrust_N(double duty) const {
  const double d = std::clamp(duty, 0.0, 1.0);
  return a0 + (a1 + a2 * d) * d;
}

double ThrustCurve::duty(double thrust) const {
  if (!(thrust > a0)) {  // also catches NaN
    return 0.0;
  }
  if (thrust >= max_thrust_N()) {
    return 1.0;
  }
  double d = 0.0;
  if (a2 > 0.0) {
    // Root of a2 d^2 + a1 d + (a0 - T) = 0 in the citardauq form, stable when a1^2 >> a2 (T - a0).
    const double c = thrust - a0;
    d = 2.0 * c / (a1 + std::sqrt(a1 * a1 + 4.0 * a2 * c));
  } else if (a1 > 0.0) {
    d = (thrust - a0) / a1;
  }
  return std::clamp(d, 0.0, 1.0);
}

ThrustCurve thrust_curve(const VehicleParams& params) {
  const double kf = params.rotor.thrust_coefficient_N_s2;
  const double wu = params.motor.speed_per_unit_rad_s;
  const double w0 = params.motor.speed_offset_rad_s;
  return ThrustCurve{kf * w0 * w0, 2.0 * kf * wu * w0, kf * wu * wu};
}

ThrustCurve thrust_curve_over(const VehicleParams& params, double origin_us) {
  const ThrustCurve c = thrust_curve(params);
  const auto& m = params.motor;
  const double span = m.pwm_max_us - m.pwm_min_us;
  const double alpha = (m.pwm_max_us - origin_us) / span;
  const double beta = (origin_us - m.pwm_min_us) / span;
  return ThrustCurve{c.a0 + c.a1 * beta + c.a2 * beta * beta,
                     c.a1 * alpha + 2.0 * c.a2 * alpha * beta, c.a2 * alpha * alpha};
}

double duty_from_pwm(const VehicleParams::Motor& motor, double pwm_us) {
  const double span = motor.pwm_max_us - motor.pwm_min_us;
  if (!std::isfinite(pwm_us) || span <= 0.0) {
    return 0.0;
  }
  return std::clamp((pwm_us - motor.pwm_min_us) / span, 0.0, 1.0);
}

double pwm_from_duty(const VehicleParams::Motor& motor, double duty) {
  const double d = std::isfinite(duty) ? std::clamp(duty, 0.0, 1.0) : 0.0;
  return motor.pwm_min_us + d * (motor.pwm_max_us - motor.pwm_min_us);
}

double steady_rotor_speed_rad_s(const VehicleParams::Motor& motor, double pwm_us) {
  if (!std::isfinite(pwm_us) || pwm_us < motor.pwm_min_us) {
    return 0.0;
  }
  return motor.speed_per_unit_rad_s * duty_from_pwm(motor, pwm_us) + motor.speed_offset_rad_s;
}

double hover_pwm_us(const VehicleParams& params) {
  const ThrustCurve curve = thrust_curve(params);
  const double per_motor = params.weight_N() / 4.0;
  if (per_motor < curve.min_thrust_N() || per_motor > curve.max_thrust_N()) {
    throw std::domain_error(
        "hover thrust " + std::to_string(per_motor) + " N per motor is outside the thrust curve [" +
        std::to_string(curve.min_thrust_N()) + ", " + std::to_string(curve.max_thrust_N()) + "] N");
  }
  return pwm_from_duty(params.motor, curve.duty(per_motor));
}

namespace {

std::array<double, 3> three(ConfigReader& reader, std::string_view key, Range range) {
  const auto v = reader.numbers(key, 3, range);
  return {v[0], v[1], v[2]};
}

std::array<double, 3> three_or(ConfigReader& reader, std::string_view key,
                               std::array<double, 3> fallback, Range range) {
  if (!reader.has(key)) {
    return fallback;
  }
  return three(reader, key, range);
}

void check_inertia(ConfigReader& reader, const VehicleParams::Inertia& j) {
  // Sylvester's criterion: positive definite.
  const double m1 = j.xx;
  const double m2 = j.xx * j.yy - j.xy * j.xy;
  const double m3 = j.xx * (j.yy * j.zz - j.yz * j.yz) - j.xy * (j.xy * j.zz - j.yz * j.xz) +
                    j.xz * (j.xy * j.yz - j.yy * j.xz);
  if (!(m1 > 0 && m2 > 0 && m3 > 0)) {
    throw reader.error_at("inertia_kg_m2", "the inertia tensor is not positive definite");
  }
  // Every diagonal element of a physical body's tensor satisfies the triangle inequality
  // (J_xx = integral(y^2 + z^2) <= J_yy + J_zz, ...).
  const double slack = 1e-12 * (j.xx + j.yy + j.zz);
  if (j.xx > j.yy + j.zz + slack || j.yy > j.xx + j.zz + slack || j.zz > j.xx + j.yy + slack) {
    throw reader.error_at("inertia_kg_m2",
                          "the diagonal violates the triangle inequality (J_xx <= J_yy + J_zz, "
                          "...): no rigid body has this tensor");
  }
}

}  // namespace

VehicleParams parse_vehicle_params(ConfigReader& v) {
  VehicleParams p;
  p.name = v.string_or("name", "");
  p.mass_kg = v.number("mass_kg", {0.05, 50, "kg"});
  p.gravity_m_s2 = v.number("gravity_m_s2", {9.7, 9.9, "m/s^2"});

  {
    auto j = v.child("inertia_kg_m2");
    const Range diag{1e-6, 10, "kg m^2"};
    const Range off{-10, 10, "kg m^2"};
    p.inertia_kg_m2.xx = j.number("xx", diag);
    p.inertia_kg_m2.yy = j.number("yy", diag);
    p.inertia_kg_m2.zz = j.number("zz", diag);
    p.inertia_kg_m2.xy = j.number_or("xy", 0.0, off);
    p.inertia_kg_m2.xz = j.number_or("xz", 0.0, off);
    p.inertia_kg_m2.yz = j.number_or("yz", 0.0, off);
    j.finish();
    check_inertia(v, p.inertia_kg_m2);
  }

  p.layout = v.choice("layout", {"x", "plus"}) == "x" ? AirframeLayout::kX : AirframeLayout::kPlus;
  p.arm_length_m = v.number("arm_length_m", {0.02, 2, "m"});

  {
    auto r = v.child("rotor");
    p.rotor.thrust_coefficient_N_s2 = r.number("thrust_coefficient_N_s2", {1e-10, 1e-2, "N s^2"});
    p.rotor.torque_coefficient_N_m_s2 = r.number("torque_coefficient_N_m_s2", {0, 1e-3, "N m s^2"});
    p.rotor.inertia_kg_m2 = r.number("inertia_kg_m2", {0, 1e-2, "kg m^2"});
    p.rotor.radius_m = r.number("radius_m", {0.01, 1, "m"});
    p.rotor.height_m = r.number_or("height_m", 0.0, {-0.5, 0.5, "m"});
    r.finish();
  }

  {
    auto m = v.child("motor");
    const Range pwm{0, 5000, "us"};
    p.motor.pwm_stop_us = m.number("pwm_stop_us", pwm);
    p.motor.pwm_min_us = m.number("pwm_min_us", pwm);
    p.motor.pwm_max_us = m.number("pwm_max_us", pwm);
    if (!(p.motor.pwm_stop_us < p.motor.pwm_min_us)) {
      throw m.error_at("pwm_stop_us", "must be below pwm_min_us (" +
                                          std::to_string(p.motor.pwm_min_us) +
                                          " us): the stop command must stop the motors");
    }
    if (!(p.motor.pwm_min_us < p.motor.pwm_max_us)) {
      throw m.error_at("pwm_max_us", "must be above pwm_min_us");
    }
    p.motor.speed_offset_rad_s = m.number("speed_offset_rad_s", {0, 1e5, "rad/s"});
    p.motor.speed_per_unit_rad_s = m.number("speed_per_unit_rad_s", {1, 1e5, "rad/s"});
    p.motor.time_constant_up_s = m.number("time_constant_up_s", {1e-4, 2, "s"});
    p.motor.time_constant_down_s =
        m.number_or("time_constant_down_s", p.motor.time_constant_up_s, {1e-4, 2, "s"});
    m.finish();
  }

  {
    auto d = v.child("drag");
    p.drag.linear_N_s_m = three(d, "linear_N_s_m", {0, 100, "N s/m"});
    p.drag.quadratic_N_s2_m2 = three(d, "quadratic_N_s2_m2", {0, 100, "N s^2/m^2"});
    p.drag.rotational_N_m_s = three_or(d, "rotational_N_m_s", {0, 0, 0}, {0, 10, "N m s"});
    d.finish();
  }

  {
    auto g = v.child("landing_gear");
    p.landing_gear.cg_height_m = g.number("cg_height_m", {0, 1, "m"});
    p.landing_gear.footprint_scale = g.number_or("footprint_scale", 1.0, {0.1, 3, ""});
    g.finish();
  }

  {
    auto b = v.child("battery");
    p.battery.cells = static_cast<int>(b.integer("cells", 1, 12));
    p.battery.capacity_Ah = b.number("capacity_Ah", {0.01, 100, "Ah"});
    p.battery.full_cell_V = b.number("full_cell_V", {1, 5, "V"});
    p.battery.empty_cell_V = b.number("empty_cell_V", {1, 5, "V"});
    p.battery.nominal_cell_V = b.number("nominal_cell_V", {1, 5, "V"});
    if (!(p.battery.empty_cell_V < p.battery.full_cell_V)) {
      throw b.error_at("empty_cell_V", "must be below full_cell_V");
    }
    p.battery.internal_resistance_ohm = b.number("internal_resistance_ohm", {0, 10, "ohm"});
    p.battery.drive_efficiency = b.number("drive_efficiency", {0.05, 1, ""});
    p.battery.avionics_power_W = b.number("avionics_power_W", {0, 1000, "W"});
    b.finish();
  }

  v.finish();
  return p;
}

VehicleParams load_vehicle_params(const std::string& file_path) {
  const nlohmann::json doc = ConfigReader::load_file(file_path);
  ConfigReader root(doc, "");
  ConfigReader vehicle = root.child("vehicle");
  return parse_vehicle_params(vehicle);
}

}  // namespace hoverlink
