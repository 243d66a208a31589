// Shared helpers for the simulator tests.
#pragma once

#include <algorithm>
#include <bit>
#include <cstdint>
#include <span>
#include <string>

#include "common/vehicle_params.hpp"
#include "sim/config.hpp"
#include "sim/plant.hpp"

namespace hoverlink::sim::testing {

// Bitwise, not ==: determinism means the same bits (== would equate -0 and 0 and fail on NaN).
inline bool same_bits(std::span<const double> x, std::span<const double> y) {
  return std::ranges::equal(x, y, [](double p, double q) {
    return std::bit_cast<std::uint64_t>(p) == std::bit_cast<std::uint64_t>(q);
  });
}

template <typename Vector>
std::span<const double> values(const Vector& v) {
  return {v.data(), static_cast<std::size_t>(v.size())};
}

// The whole plant state, bit for bit.
inline bool bitwise_equal(const PlantState& a, const PlantState& b) {
  return same_bits(values(a.position_m), values(b.position_m)) &&
         same_bits(values(a.velocity_m_s), values(b.velocity_m_s)) &&
         same_bits(values(a.attitude.coeffs()), values(b.attitude.coeffs())) &&
         same_bits(values(a.body_rate_rad_s), values(b.body_rate_rad_s)) &&
         same_bits(a.rotor_speed_rad_s, b.rotor_speed_rad_s) &&
         same_bits({&a.charge_used_C, 1}, {&b.charge_used_C, 1});
}

inline VehicleParams default_vehicle() {
  return load_vehicle_params(std::string(HOVERLINK_SOURCE_DIR) + "/config/vehicle.json");
}

// No wind, no turbulence; everything else at the defaults.
inline SimConfig calm_config() {
  SimConfig c;
  c.wind.crosswind.enabled = false;
  c.wind.turbulence.model = TurbulenceModel::kNone;
  return c;
}

// The vehicle with every aerodynamic drag term removed.
inline VehicleParams dragless(VehicleParams v) {
  v.drag.linear_N_s_m = {0, 0, 0};
  v.drag.quadratic_N_s2_m2 = {0, 0, 0};
  v.drag.rotational_N_m_s = {0, 0, 0};
  return v;
}

inline PwmUs all(double pwm) {
  return {pwm, pwm, pwm, pwm};
}

// A state in the air at `height`, level, rotors at the steady speed of `pwm`.
inline PlantState airborne(const VehicleParams& v, double height, double pwm) {
  PlantState s;
  s.position_m = Eigen::Vector3d(0, 0, height);
  s.rotor_speed_rad_s.fill(steady_rotor_speed_rad_s(v.motor, pwm));
  return s;
}

}  // namespace hoverlink::sim::testing
