// The "vehicle" and "sim" configuration sections and the thrust-curve derivation.
#include <functional>
#include <string>

#include <gtest/gtest.h>

#include "common/vehicle_params.hpp"
#include "sim/config.hpp"
#include "sim/plant.hpp"

namespace hoverlink {
namespace {

const std::string kSource = HOVERLINK_SOURCE_DIR;

std::string error_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const ConfigError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("other: ") + e.what();
  }
  return "no error";
}

nlohmann::json vehicle_json() {
  return ConfigReader::load_file(kSource + "/config/vehicle.json")["vehicle"];
}

VehicleParams parse(const nlohmann::json& j) {
  ConfigReader r(j, "/vehicle");
  return parse_vehicle_params(r);
}

TEST(VehicleParams, DefaultFileParsesAndHovers) {
  const VehicleParams v = load_vehicle_params(kSource + "/config/vehicle.json");
  EXPECT_DOUBLE_EQ(v.mass_kg, 0.5);
  EXPECT_EQ(v.layout, AirframeLayout::kX);
  const double pwm = hover_pwm_us(v);
  EXPECT_GT(pwm, v.motor.pwm_min_us);
  EXPECT_LT(pwm, v.motor.pwm_max_us);
  const ThrustCurve c = thrust_curve(v);
  EXPECT_GT(4 * c.max_thrust_N(), 1.5 * v.weight_N());  // thrust to weight
  std::printf("  hover %.1f us (d = %.3f), T/W = %.2f, k_m/k_f = %.4f m\n", pwm,
              duty_from_pwm(v.motor, pwm), 4 * c.max_thrust_N() / v.weight_N(),
              v.drag_to_thrust_ratio_m());
}

TEST(VehicleParams, ThrustCurveIsTheRotorModelAndInvertsExactly) {
  const VehicleParams v = load_vehicle_params(kSource + "/config/vehicle.json");
  const ThrustCurve c = thrust_curve(v);
  for (int k = 0; k <= 8; ++k) {
    const double d = 0.125 * k;
    const double pwm = pwm_from_duty(v.motor, d);
    const double w = steady_rotor_speed_rad_s(v.motor, pwm);
    EXPECT_NEAR(c.thrust_N(d), v.rotor.thrust_coefficient_N_s2 * w * w, 1e-12);
    EXPECT_NEAR(c.duty(c.thrust_N(d)), d, 1e-12);
  }
  EXPECT_EQ(c.duty(-1.0), 0.0);
  EXPECT_EQ(c.duty(100.0), 1.0);
  EXPECT_EQ(steady_rotor_speed_rad_s(v.motor, v.motor.pwm_stop_us), 0.0);
  // The shim's parameterisation, d' = (pwm - pwm_stop) / (pwm_max - pwm_stop): same thrust at
  // every running pulse.
  const ThrustCurve s = thrust_curve_over(v, v.motor.pwm_stop_us);
  const int pulses = static_cast<int>((v.motor.pwm_max_us - v.motor.pwm_min_us) / 50.0);
  for (int k = 0; k <= pulses; ++k) {
    const double pwm = v.motor.pwm_min_us + 50.0 * k;
    const double dp = (pwm - v.motor.pwm_stop_us) / (v.motor.pwm_max_us - v.motor.pwm_stop_us);
    EXPECT_NEAR(s.a0 + s.a1 * dp + s.a2 * dp * dp, c.thrust_N(duty_from_pwm(v.motor, pwm)), 1e-12);
  }
  // The hover pulse found through the shim's curve is the same pulse.
  const double hover = hover_pwm_us(v);
  const double dp = s.duty(v.weight_N() / 4);
  EXPECT_NEAR(v.motor.pwm_stop_us + dp * (v.motor.pwm_max_us - v.motor.pwm_stop_us), hover, 1e-9);
}

TEST(VehicleParams, RejectsInconsistentValues) {
  auto j = vehicle_json();
  j["motor"]["pwm_stop_us"] = 1200;
  EXPECT_NE(error_of([&] { (void)parse(j); }).find("/vehicle/motor/pwm_stop_us"),
            std::string::npos);
  j = vehicle_json();
  j["inertia_kg_m2"]["zz"] = 0.02;  // > xx + yy
  EXPECT_NE(error_of([&] { (void)parse(j); }).find("triangle"), std::string::npos);
  j = vehicle_json();
  j["inertia_kg_m2"]["xy"] = 0.01;  // not positive definite
  EXPECT_NE(error_of([&] { (void)parse(j); }).find("positive definite"), std::string::npos);
  j = vehicle_json();
  j["rotor"]["thrust_coeficient_N_s2"] = 1e-6;  // misspelt
  EXPECT_NE(error_of([&] { (void)parse(j); }).find("unknown key"), std::string::npos);
  j = vehicle_json();
  j.erase("mass_kg");
  EXPECT_EQ(error_of([&] { (void)parse(j); }),
            "config error at /vehicle/mass_kg: required key is missing");
}

TEST(SimConfig, ExampleFileParsesToThePapersScenario) {
  const sim::SimConfig c = sim::load_sim_config(kSource + "/config/sim.json");
  EXPECT_DOUBLE_EQ(c.step_s, 0.001);
  EXPECT_TRUE(c.wind.crosswind.enabled);
  EXPECT_DOUBLE_EQ(c.wind.crosswind.speed_m_s, 4.3);
  EXPECT_DOUBLE_EQ(c.wind.crosswind.window.start_s, 50.0);
  EXPECT_DOUBLE_EQ(c.wind.crosswind.window.end_s, 150.0);
  EXPECT_DOUBLE_EQ(c.imu.rate_hz, 200.0);
  EXPECT_DOUBLE_EQ(c.mocap.rate_hz, 100.0);
  EXPECT_NEAR(c.mocap.orientation_noise_rad, 0.2 * 3.14159265358979 / 180.0, 1e-12);
  EXPECT_DOUBLE_EQ(c.link.baud, 38400.0);
  EXPECT_EQ(c.link.xbee.ro_chars, 3);
  // The file states the defaults: parsing {} gives the same values.
  const nlohmann::json empty = nlohmann::json::object();
  ConfigReader r(empty, "/sim");
  const sim::SimConfig d = sim::parse_sim_config(r);
  EXPECT_EQ(d.seed, c.seed);
  EXPECT_EQ(d.ground.damping_ratio, c.ground.damping_ratio);
  EXPECT_EQ(d.wind.turbulence.intensity, c.wind.turbulence.intensity);
  EXPECT_NEAR(d.imu.angle_noise_rad[2], c.imu.angle_noise_rad[2], 1e-15);
  EXPECT_EQ(d.link.xbee.input_buffer_bytes, c.link.xbee.input_buffer_bytes);
}

sim::SimConfig parse_sim(const std::string& text) {
  const nlohmann::json j = nlohmann::json::parse(text);
  ConfigReader r(j, "/sim");
  return sim::parse_sim_config(r);
}

TEST(SimConfig, ValidatesKeys) {
  EXPECT_NE(error_of([] {
              (void)parse_sim(R"({"wind": {"crosswnd": {}}})");
            }).find("/sim/wind/crosswnd: unknown key"),
            std::string::npos);
  EXPECT_NE(
      error_of([] {
        (void)parse_sim(R"({"wind": {"crosswind": {"start_s": 10, "end_s": 12, "ramp_s": 2}}})");
      }).find("ramps do not fit"),
      std::string::npos);
  EXPECT_NE(error_of([] { (void)parse_sim(R"({"link": {"stop_bits": 1.2}})"); }).find("stop_bits"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              (void)parse_sim(R"({"mocap": {"occlusions": [{"start_s": 3, "end_s": 1}]}})");
            }).find("/sim/mocap/occlusions/0/end_s"),
            std::string::npos);
  const auto c = parse_sim(
      R"({"seed": 7, "wind": {"turbulence": {"model": "mil_f_8785c", "w20_m_s": 5}},
          "mocap": {"occlusions": [{"start_s": 1, "end_s": 2}], "pivot_offset_body_m": [0, 0, 0.1]},
          "radio": {"inputs": [0.1, 0, 0, -0.2]}})");
  EXPECT_EQ(c.seed, 7u);
  EXPECT_EQ(c.wind.turbulence.model, sim::TurbulenceModel::kMilF8785C);
  ASSERT_TRUE(c.wind.turbulence.w20_m_s.has_value());
  EXPECT_EQ(c.mocap.occlusions.size(), 1u);
  ASSERT_TRUE(c.mocap.pivot_offset_body_m.has_value());
  EXPECT_EQ(c.radio.inputs[3], -0.2);
}

TEST(SimConfig, StepTooLongForTheContactIsRefused) {
  const VehicleParams v = load_vehicle_params(kSource + "/config/vehicle.json");
  sim::SimConfig c;
  c.step_s = 0.005;
  EXPECT_NE(error_of([&] { sim::Plant p(v, c); }).find("too long for the ground contact"),
            std::string::npos);
  c.ground.enabled = false;
  EXPECT_EQ(error_of([&] { sim::Plant p(v, c); }), "no error");
}

}  // namespace
}  // namespace hoverlink
