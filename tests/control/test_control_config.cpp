#include "control/config.hpp"

#include <gtest/gtest.h>

namespace hoverlink::control {
namespace {

using nlohmann::json;

std::string error_of(const char* text) {
  const json doc = json::parse(text);
  ConfigReader reader(doc, "/control");
  try {
    (void)parse_control_config(reader);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

void expect_same(const ControlConfig& a, const ControlConfig& b) {
  EXPECT_EQ(a.controller, b.controller);
  EXPECT_EQ(a.period_s, b.period_s);
  EXPECT_EQ(a.form, b.form);
  EXPECT_EQ(a.velocity_feedforward, b.velocity_feedforward);
  EXPECT_EQ(a.acceleration_feedforward, b.acceleration_feedforward);
  for (const Subsystem s : kSubsystems) {
    EXPECT_EQ(a.weights_of(s).q, b.weights_of(s).q) << to_string(s);
    EXPECT_EQ(a.weights_of(s).r, b.weights_of(s).r) << to_string(s);
  }
  EXPECT_EQ(a.limits.max_tilt_rad, b.limits.max_tilt_rad);
  EXPECT_EQ(a.limits.tau_limit_rps2, b.limits.tau_limit_rps2);
  EXPECT_EQ(a.limits.integral_limit_z_mps2, b.limits.integral_limit_z_mps2);
  EXPECT_EQ(a.limits.integral_limit_xy_mps2, b.limits.integral_limit_xy_mps2);
  EXPECT_EQ(a.limits.yaw_tau_limit_rps2, b.limits.yaw_tau_limit_rps2);
  EXPECT_EQ(a.limits.yaw_integral_limit_rps2, b.limits.yaw_integral_limit_rps2);
  EXPECT_EQ(a.limits.conditional_integration, b.limits.conditional_integration);
  EXPECT_EQ(a.pid.tuning, b.pid.tuning);
  EXPECT_EQ(a.reference.hover_height_m, b.reference.hover_height_m);
  EXPECT_EQ(a.reference.climb_rate_mps, b.reference.climb_rate_mps);
  EXPECT_EQ(a.reference.descent_rate_mps, b.reference.descent_rate_mps);
  EXPECT_EQ(a.reference.horizontal_speed_mps, b.reference.horizontal_speed_mps);
  EXPECT_EQ(a.reference.max_accel_mps2, b.reference.max_accel_mps2);
  EXPECT_EQ(a.reference.touchdown_margin_m, b.reference.touchdown_margin_m);
  EXPECT_EQ(a.reference.yaw_rad, b.reference.yaw_rad);
}

TEST(ControlConfig, EmptySectionGivesTheDefaults) {
  const json doc = json::object();
  ConfigReader reader(doc, "/control");
  expect_same(parse_control_config(reader), default_control_config());
  EXPECT_EQ(default_control_config().weights_of(Subsystem::z).q, (std::vector<double>{50, 1, 1}));
  EXPECT_EQ(default_control_config().weights_of(Subsystem::z).r, 490.0);
  EXPECT_EQ(default_control_config().weights_of(Subsystem::psi).q,
            (std::vector<double>{18, 171, 0.1}));
  EXPECT_EQ(default_control_config().weights_of(Subsystem::x_theta).r, 40.0);
  EXPECT_EQ(default_control_config().weights_of(Subsystem::y_phi).r, 31.0);
}

TEST(ControlConfig, TheDefaultFileSpellsOutTheDefaults) {
  const json doc =
      ConfigReader::load_file(std::string(HOVERLINK_SOURCE_DIR) + "/config/control.json");
  ConfigReader reader(doc.at("control"), "/control");
  expect_same(parse_control_config(reader), default_control_config());
}

TEST(ControlConfig, SelectsControllerAndForm) {
  const json doc = json::parse(R"({"controller": "pid", "form": "paper_literal"})");
  ConfigReader reader(doc, "/control");
  const ControlConfig c = parse_control_config(reader);
  EXPECT_EQ(c.controller, ControllerKind::pid);
  EXPECT_EQ(c.form, Augmentation::paper_literal);
  // The literal form has 2n weights; defaults follow the form.
  EXPECT_EQ(c.weights_of(Subsystem::z).q, (std::vector<double>{50, 1, 1, 1}));
  EXPECT_EQ(c.weights_of(Subsystem::x_theta).q.size(), 8U);
}

TEST(ControlConfig, ErrorsNameTheKeyPath) {
  EXPECT_NE(
      error_of(R"({"controller": "mpc"})").find("/control/controller: \"mpc\" is not allowed"),
      std::string::npos);
  EXPECT_NE(error_of(R"({"weights": {"z": {"q": [50, 1]}}})")
                .find("/control/weights/z/q: expected an array of 3 numbers"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"weights": {"z": {"q": [50, -1, 1]}}})").find("/control/weights/z/q/1"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"weights": {"zz": {}}})").find("/control/weights/zz: unknown key"),
            std::string::npos);
  EXPECT_NE(
      error_of(R"({"limits": {"max_tilt": 0.3}})").find("/control/limits/max_tilt: unknown key"),
      std::string::npos);
  EXPECT_NE(error_of(R"({"weights": {"z": {"r": 0}}})").find("/control/weights/z/r"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"pid": {"tuning": "manual"}})")
                .find("/control/pid/gains: required key is missing"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"pid": {"gains": {}}})").find("only read with \"tuning\": \"manual\""),
            std::string::npos);
  EXPECT_NE(error_of(R"({"period": 0.05})").find("/control/period: unknown key"),
            std::string::npos);
}

TEST(ControlConfig, ManualPidGains) {
  const json doc = json::parse(R"({"pid": {"tuning": "manual", "gains": {
      "z": {"kp": 1, "ki": 0.1, "kd": 1.5}, "x": {"kp": 1, "ki": 0.1, "kd": 1.2},
      "y": {"kp": 1, "ki": 0.1, "kd": 1.2}, "theta": {"kp": 30, "ki": 0, "kd": 8},
      "phi": {"kp": 30, "ki": 0, "kd": 8}}}})");
  ConfigReader reader(doc, "/control");
  const ControlConfig c = parse_control_config(reader);
  EXPECT_EQ(c.pid.tuning, PidTuningMode::manual);
  EXPECT_EQ(c.pid.gains.theta.kp, 30.0);
  EXPECT_EQ(c.pid.gains.z.kd, 1.5);
}

}  // namespace
}  // namespace hoverlink::control
