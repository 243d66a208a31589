// Configuration of the estimation module: the "estimation" section of the daemon config.
// Keys, defaults and units are documented in daemon/estimation/README.md; the defaults here
// are the ones config/control.json spells out.
#pragma once

#include <cstdint>
#include <string>

#include "common/config_reader.hpp"
#include "estimation/conventions.hpp"

namespace hoverlink::estimation {

enum class FilterKind { kalman, finite_difference };

[[nodiscard]] const char* to_string(FilterKind kind);
[[nodiscard]] const char* to_string(MotiveUpAxis up);

// Constant-acceleration Kalman filter per axis (white-noise jerk model).
struct KalmanConfig {
  double position_noise_m = 0.0005;    // measurement standard deviation per axis
  double attitude_noise_rad = 0.0035;  // per paper angle (0.2 deg)
  double position_jerk_psd = 20.0;     // jerk spectral density, m^2/s^5
  double attitude_jerk_psd = 400.0;    // angular jerk spectral density, rad^2/s^5
};

// What is physically possible between two samples; a sample beyond it is a jump.
struct GatingConfig {
  double max_speed_mps = 5.0;
  double max_accel_mps2 = 30.0;
  double max_rate_rps = 15.0;  // rotation speed (angle of the relative rotation / dt)
  double max_angular_accel_rps2 = 400.0;
  double position_margin_m = 0.02;      // added to every position bound (noise, marker slip)
  double attitude_margin_rad = 0.1;     // added to every attitude bound
  std::int64_t relocation_samples = 5;  // consistent jumped samples that prove a relocation
};

struct EstimatorConfig {
  MotiveUpAxis motive_up = MotiveUpAxis::y;
  FilterKind filter = FilterKind::kalman;
  KalmanConfig kalman;
  GatingConfig gating;
  double reinit_gap_s = 0.5;      // a gap longer than this restarts the filter
  double max_sample_age_s = 0.2;  // older than this: the estimate is not fresh
  double max_prediction_s = 0.1;  // estimate(now) extrapolates at most this far
  bool predict_to_now = true;     // estimate(now) extrapolates from the last sample to now
};

// Reads the "estimation" object (every key optional, defaults above) and rejects unknown keys.
// Throws ConfigError naming the key path.
[[nodiscard]] EstimatorConfig parse_estimation_config(ConfigReader& section);

}  // namespace hoverlink::estimation
