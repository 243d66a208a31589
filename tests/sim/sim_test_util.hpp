// Shared helpers for the simulator tests.
#pragma once

#include <string>

#include "common/vehicle_params.hpp"
#include "sim/config.hpp"
#include "sim/plant.hpp"

namespace hoverlink::sim::testing {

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
