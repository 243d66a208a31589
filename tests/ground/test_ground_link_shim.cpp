// The ground link against the real onboard shim (host HAL): handshake, parameter upload,
// telemetry, round trip, reboot, refusal, kill.
#include <gtest/gtest.h>

#include "ground/onboard_params.hpp"
#include "ground_fixture.hpp"

namespace hoverlink {
namespace {

using testing::LinkedVehicle;

link::OnboardParams default_params() {
  const auto config = testing::default_flight_config();
  const auto design = control::design_controllers(config.control, config.vehicle.gravity_m_s2);
  return ground::build_onboard_params(config.onboard, config.vehicle, design.yaw);
}

TEST(GroundLinkShim, HandshakeParamsAndTelemetry) {
  LinkedVehicle rig;
  rig.ground().set_params(default_params());
  rig.run_commanding_ms(2000, protocol::Command{});
  const auto& health = rig.ground().health(rig.now_s());
  EXPECT_TRUE(health.in_session);
  EXPECT_TRUE(health.alive);
  EXPECT_EQ(health.sessions, 1U);
  EXPECT_TRUE(health.params.applied) << health.params.refusal;
  EXPECT_EQ(rig.shim().cfg.generation, health.params.generation);
  ASSERT_TRUE(health.telemetry.has_value());
  EXPECT_EQ(health.telemetry->params_generation, health.params.generation);
  EXPECT_EQ(health.telemetry->state, HL_SHIM_DISARMED);
  EXPECT_NEAR(health.telemetry->battery_v, 11.1, 0.01);
  // 20 Hz telemetry over ~1.9 s in session
  EXPECT_GT(health.telemetry_received, 30U);
  EXPECT_GT(health.rtt.samples, 10U);
  EXPECT_LT(health.rtt.max_s, 0.1);
  // A perfect wire: nothing lost, nothing refused, either way.
  EXPECT_EQ(health.ground_rx.crc_failures + health.ground_rx.auth_failures +
                health.ground_rx.replays + health.ground_rx.malformed,
            0U);
  EXPECT_EQ(
      health.vehicle_rx.crc_failures + health.vehicle_rx.auth_failures + health.vehicle_rx.replays,
      0U);
  EXPECT_EQ(health.vehicle_rx.gaps, 0U);
  EXPECT_DOUBLE_EQ(health.uplink_loss, 0.0);
}

TEST(GroundLinkShim, HeartbeatsKeepTheSessionWithoutCommands) {
  LinkedVehicle rig;
  rig.ground().set_params(default_params());
  rig.run_ms(3000);
  const auto& health = rig.ground().health(rig.now_s());
  EXPECT_TRUE(health.alive);
  EXPECT_EQ(health.commands_sent, 0U);
  EXPECT_GE(health.heartbeats_sent, 10U);  // 5 Hz
  EXPECT_TRUE(health.params.applied);
}

TEST(GroundLinkShim, VehicleRebootStartsANewSessionAndReuploads) {
  LinkedVehicle rig(1);
  rig.ground().set_params(default_params());
  rig.run_commanding_ms(2000, protocol::Command{});
  ASSERT_TRUE(rig.ground().health(rig.now_s()).params.applied);
  rig.reboot(2);
  rig.run_commanding_ms(3000, protocol::Command{});
  const auto& health = rig.ground().health(rig.now_s());
  EXPECT_EQ(health.sessions, 2U);
  EXPECT_TRUE(health.alive);
  EXPECT_TRUE(health.params.applied);
  EXPECT_EQ(rig.shim().cfg.generation, health.params.generation);
}

TEST(GroundLinkShim, RefusedParameterIsNamedAndNotRetried) {
  LinkedVehicle rig;
  auto params = default_params();
  params[HL_P_PWM_IDLE_US] = params[HL_P_PWM_OFF_US] - 50.0f;  // idle below off: inconsistent
  rig.ground().set_params(params);
  rig.run_commanding_ms(2000, protocol::Command{});
  const auto& health = rig.ground().health(rig.now_s());
  EXPECT_FALSE(health.params.applied);
  EXPECT_TRUE(health.params.refused);
  EXPECT_NE(health.params.refusal.find("PWM_"), std::string::npos) << health.params.refusal;
  const auto sent = health.params_sent;
  rig.run_commanding_ms(1000, protocol::Command{});
  EXPECT_EQ(rig.ground().health(rig.now_s()).params_sent, sent);
}

TEST(GroundLinkShim, KillInAHeartbeatStopsTheMotors) {
  LinkedVehicle rig;
  rig.ground().set_params(default_params());
  rig.run_commanding_ms(1000, protocol::Command{});
  protocol::Command arm{};
  arm.flags = HL_CMD_FLAG_ARM;
  rig.run_commanding_ms(500, arm);
  ASSERT_EQ(rig.shim().state, HL_SHIM_ARMED);
  rig.ground().set_kill(true);
  rig.run_ms(400);  // no commands: heartbeats only
  EXPECT_EQ(rig.shim().state, HL_SHIM_LANDED);
  EXPECT_EQ(rig.shim().reason, HL_REASON_KILL);
  std::uint16_t pwm[HL_MOTOR_COUNT];
  hl_host_pwm(&rig.vehicle(), pwm);
  for (const auto p : pwm) {
    EXPECT_EQ(p, static_cast<std::uint16_t>(default_params()[HL_P_PWM_OFF_US]));
  }
}

TEST(GroundLinkShim, LinkIsDownWhenTheVehicleGoesSilent) {
  LinkedVehicle rig;
  rig.ground().set_params(default_params());
  rig.run_commanding_ms(1500, protocol::Command{});
  ASSERT_TRUE(rig.ground().health(rig.now_s()).alive);
  // Nothing heard for longer than downlink_timeout_s (1 s).
  EXPECT_TRUE(rig.ground().health(rig.now_s() + 0.9).alive);
  EXPECT_FALSE(rig.ground().health(rig.now_s() + 1.1).alive);
}

}  // namespace
}  // namespace hoverlink
