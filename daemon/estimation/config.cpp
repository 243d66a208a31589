#include "estimation/config.hpp"

namespace hoverlink::estimation {

const char* to_string(FilterKind kind) {
  return kind == FilterKind::kalman ? "kalman" : "finite_difference";
}

const char* to_string(MotiveUpAxis up) {
  return up == MotiveUpAxis::y ? "y" : "z";
}

EstimatorConfig parse_estimation_config(ConfigReader& section) {
  EstimatorConfig c;
  c.motive_up = section.choice_or("motive_up_axis", "y", {"y", "z"}) == "y" ? MotiveUpAxis::y
                                                                            : MotiveUpAxis::z;
  c.filter = section.choice_or("filter", "kalman", {"kalman", "finite_difference"}) == "kalman"
                 ? FilterKind::kalman
                 : FilterKind::finite_difference;
  c.reinit_gap_s = section.number_or("reinit_gap_s", c.reinit_gap_s, {0.02, 10.0, "s"});
  c.max_sample_age_s =
      section.number_or("max_sample_age_s", c.max_sample_age_s, {0.005, 10.0, "s"});
  c.max_prediction_s = section.number_or("max_prediction_s", c.max_prediction_s, {0.0, 1.0, "s"});
  c.predict_to_now = section.boolean_or("predict_to_now", c.predict_to_now);

  auto kalman = section.child_or_empty("kalman");
  c.kalman.position_noise_m =
      kalman.number_or("position_noise_m", c.kalman.position_noise_m, {1e-6, 0.1, "m"});
  c.kalman.attitude_noise_rad =
      kalman.number_or("attitude_noise_rad", c.kalman.attitude_noise_rad, {1e-6, 0.5, "rad"});
  c.kalman.position_jerk_psd =
      kalman.number_or("position_jerk_psd", c.kalman.position_jerk_psd, {1e-6, 1e8, "m^2/s^5"});
  c.kalman.attitude_jerk_psd =
      kalman.number_or("attitude_jerk_psd", c.kalman.attitude_jerk_psd, {1e-6, 1e10, "rad^2/s^5"});
  kalman.finish();

  auto gating = section.child_or_empty("gating");
  c.gating.max_speed_mps =
      gating.number_or("max_speed_mps", c.gating.max_speed_mps, {0.1, 100.0, "m/s"});
  c.gating.max_accel_mps2 =
      gating.number_or("max_accel_mps2", c.gating.max_accel_mps2, {0.1, 1000.0, "m/s^2"});
  c.gating.max_rate_rps =
      gating.number_or("max_rate_rps", c.gating.max_rate_rps, {0.1, 100.0, "rad/s"});
  c.gating.max_angular_accel_rps2 = gating.number_or(
      "max_angular_accel_rps2", c.gating.max_angular_accel_rps2, {0.1, 1e5, "rad/s^2"});
  c.gating.position_margin_m =
      gating.number_or("position_margin_m", c.gating.position_margin_m, {0.0, 1.0, "m"});
  c.gating.attitude_margin_rad =
      gating.number_or("attitude_margin_rad", c.gating.attitude_margin_rad, {0.0, 3.2, "rad"});
  c.gating.relocation_samples =
      gating.integer_or("relocation_samples", c.gating.relocation_samples, 2, 1000);
  gating.finish();

  section.finish();
  return c;
}

}  // namespace hoverlink::estimation
