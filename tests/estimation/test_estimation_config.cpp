#include "estimation/config.hpp"

#include <gtest/gtest.h>

namespace hoverlink::estimation {
namespace {

using nlohmann::json;

TEST(EstimationConfig, EmptySectionGivesTheDefaults) {
  const json doc = json::object();
  ConfigReader reader(doc, "/estimation");
  const EstimatorConfig c = parse_estimation_config(reader);
  EXPECT_EQ(c.filter, FilterKind::kalman);
  EXPECT_EQ(c.motive_up, MotiveUpAxis::y);
  EXPECT_DOUBLE_EQ(c.kalman.position_jerk_psd, EstimatorConfig{}.kalman.position_jerk_psd);
}

TEST(EstimationConfig, TheDefaultFileSpellsOutTheDefaults) {
  const json doc =
      ConfigReader::load_file(std::string(HOVERLINK_SOURCE_DIR) + "/config/control.json");
  ConfigReader reader(doc.at("estimation"), "/estimation");
  const EstimatorConfig c = parse_estimation_config(reader);
  const EstimatorConfig d;
  EXPECT_EQ(c.filter, d.filter);
  EXPECT_EQ(c.motive_up, d.motive_up);
  EXPECT_EQ(c.reinit_gap_s, d.reinit_gap_s);
  EXPECT_EQ(c.max_sample_age_s, d.max_sample_age_s);
  EXPECT_EQ(c.max_prediction_s, d.max_prediction_s);
  EXPECT_EQ(c.predict_to_now, d.predict_to_now);
  EXPECT_EQ(c.kalman.position_noise_m, d.kalman.position_noise_m);
  EXPECT_EQ(c.kalman.attitude_noise_rad, d.kalman.attitude_noise_rad);
  EXPECT_EQ(c.kalman.position_jerk_psd, d.kalman.position_jerk_psd);
  EXPECT_EQ(c.kalman.attitude_jerk_psd, d.kalman.attitude_jerk_psd);
  EXPECT_EQ(c.gating.max_speed_mps, d.gating.max_speed_mps);
  EXPECT_EQ(c.gating.max_accel_mps2, d.gating.max_accel_mps2);
  EXPECT_EQ(c.gating.max_rate_rps, d.gating.max_rate_rps);
  EXPECT_EQ(c.gating.max_angular_accel_rps2, d.gating.max_angular_accel_rps2);
  EXPECT_EQ(c.gating.position_margin_m, d.gating.position_margin_m);
  EXPECT_EQ(c.gating.attitude_margin_rad, d.gating.attitude_margin_rad);
  EXPECT_EQ(c.gating.relocation_samples, d.gating.relocation_samples);
}

TEST(EstimationConfig, SelectsTheFilterAndTheUpAxis) {
  const json doc = json::parse(R"({"filter": "finite_difference", "motive_up_axis": "z"})");
  ConfigReader reader(doc, "/estimation");
  const EstimatorConfig c = parse_estimation_config(reader);
  EXPECT_EQ(c.filter, FilterKind::finite_difference);
  EXPECT_EQ(c.motive_up, MotiveUpAxis::z);
}

TEST(EstimationConfig, UnknownKeysAndBadValuesAreErrors) {
  auto error = [](const char* text) {
    const json doc = json::parse(text);
    ConfigReader reader(doc, "/estimation");
    try {
      (void)parse_estimation_config(reader);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(
      error(R"({"filtre": "kalman"})").rfind("config error at /estimation/filtre: unknown key", 0),
      0U);
  EXPECT_NE(error(R"({"kalman": {"position_noise": 0.001}})")
                .find("/estimation/kalman/position_noise: unknown key"),
            std::string::npos);
  EXPECT_NE(error(R"({"filter": "ukf"})").find("\"ukf\" is not allowed"), std::string::npos);
  EXPECT_NE(error(R"({"gating": {"relocation_samples": 1}})").find("out of range"),
            std::string::npos);
  EXPECT_NE(error(R"({"motive_up_axis": "x"})").find("/estimation/motive_up_axis"),
            std::string::npos);
}

}  // namespace
}  // namespace hoverlink::estimation
