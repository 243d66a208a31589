// Wind: a steady wind, a constant crosswind over a time window (the paper's fan), and Dryden
// turbulence from exactly discretised shaping filters. Formulas: daemon/sim/README.md, "Wind".
#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>

#include "sim/config.hpp"
#include "sim/rng.hpp"

namespace hoverlink::sim {

// Unit-variance Dryden shaping filters for the three components (u longitudinal, v lateral,
// w vertical), stepped exactly: the discrete processes have the Dryden spectra's autocovariance
// at the sample times, for any step, speed and scale length.
//   u: H(s) ~ 1 / (1 + tau s)                        (first order, tau = L_u / V)
//   v, w: H(s) ~ (1 + sqrt(3) tau s) / (1 + tau s)^2   (tau = L_v / V, L_w / V)
class DrydenFilters {
 public:
  explicit DrydenFilters(std::uint64_t seed);

  // Advances all three filters by dt with frozen-field speed V and the scale lengths; returns
  // the three unit-variance outputs.
  Eigen::Vector3d step(double dt, double speed_m_s, const std::array<double, 3>& scale_m);

 private:
  struct First {
    double a = 0, b = 0;  // x' = a x + b n
  };
  struct Second {
    Eigen::Matrix2d a = Eigen::Matrix2d::Zero();  // x' = A x + L n
    Eigen::Matrix2d l = Eigen::Matrix2d::Zero();
  };
  static First first_order(double dt, double tau);
  static Second second_order(double dt, double tau);

  Rng rng_;
  double x_u_ = 0;
  Eigen::Vector2d x_v_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d x_w_ = Eigen::Vector2d::Zero();
  // Coefficients cached for the last (dt, V, L).
  double cached_dt_ = -1, cached_speed_ = -1;
  std::array<double, 3> cached_scale_{-1, -1, -1};
  First cu_;
  Second cv_, cw_;
};

// Dryden intensities and scale lengths in force at a moment.
struct TurbulenceParams {
  std::array<double, 3> sigma_m_s{0, 0, 0};  // u, v, w
  std::array<double, 3> scale_m{1, 1, 1};    // L_u, L_v, L_w
  double speed_m_s = 0;                      // frozen-field speed used
};

// MIL-F-8785C low-altitude model (h in ft inside): L_w = h, L_u = L_v = h / (0.177 + 0.000823
// h)^1.2, sigma_w = 0.1 W20, sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4, h clamped to
// 10..1000 ft. SI in and out.
[[nodiscard]] TurbulenceParams mil_f_8785c_low_altitude(double altitude_m, double w20_m_s);

class WindField {
 public:
  WindField(const WindConfig& config, std::uint64_t run_seed);

  // Steady wind plus the crosswind schedule at time t (no turbulence).
  [[nodiscard]] Eigen::Vector3d mean(double t) const;
  // Turbulence parameters for the mean wind at time t.
  [[nodiscard]] TurbulenceParams turbulence_params(double t) const;
  // Returns the air velocity (world frame) to hold over [t, t + dt). Call with consecutive t.
  // The turbulence filters advance (by whole update periods) when t reaches their next update.
  const Eigen::Vector3d& step(double t, double dt);
  [[nodiscard]] const Eigen::Vector3d& current() const { return current_; }
  [[nodiscard]] const Eigen::Vector3d& turbulence() const { return turbulence_; }

 private:
  [[nodiscard]] TurbulenceParams turbulence_params_for(const Eigen::Vector3d& mean_wind) const;

  WindConfig config_;
  DrydenFilters filters_;
  Eigen::Vector3d current_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d turbulence_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d unit_ = Eigen::Vector3d::Zero();  // unit-variance filter outputs, held
  std::uint64_t next_update_ = 0;                   // index of the next filter update
  Eigen::Vector2d direction_;                       // (cos, sin) of the crosswind's azimuth
  Eigen::Vector3d turbulence_mean_ = Eigen::Vector3d::Zero();  // mean wind turbulence_ is for
  bool have_turbulence_ = false;
};

}  // namespace hoverlink::sim
