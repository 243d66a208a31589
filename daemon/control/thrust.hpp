// Exact linearization of the thrust (the paper's section 2.3):
//   u = m (u1 + g) / (cos(theta) cos(phi))
// makes z'' = u1 whatever the tilt. It divides by the cosine of the tilt, so the tilt used is
// clamped (cos(theta) cos(phi) >= cos(max_tilt)) and u is saturated to the vehicle's range.
#pragma once

#include "estimation/conventions.hpp"

namespace hoverlink::control {

// What the controllers need to know of the vehicle (from the "vehicle" config section: mass,
// gravity, and the collective thrust range of the thrust curve).
struct VehicleLimits {
  double mass_kg = 0.5;
  double gravity = estimation::kStandardGravity;
  double min_thrust_n = 0.0;
  double max_thrust_n = 10.0;
};

struct ThrustResult {
  double thrust_n = 0.0;       // u sent to the vehicle, in [min_thrust_n, max_thrust_n]
  double cos_tilt = 1.0;       // cos(theta) cos(phi) of the state
  double cos_tilt_used = 1.0;  // after the clamp
  bool tilt_clamped = false;   // the tilt was beyond max_tilt_rad
  bool saturated_high = false;
  bool saturated_low = false;
  double u1_achieved = 0.0;  // the vertical acceleration u gives at the true tilt, u cos/m - g
};

[[nodiscard]] ThrustResult linearized_thrust(double u1, const estimation::PaperAngles& angles,
                                             const VehicleLimits& vehicle, double max_tilt_rad);

}  // namespace hoverlink::control
