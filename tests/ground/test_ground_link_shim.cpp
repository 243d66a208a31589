// The ground link against the real onboard shim (host HAL): handshake, parameter upload,
// telemetry, round trip, reboot, refusal, kill.
#include <cstdint>
#include <vector>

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

// A rebooted vehicle's HELLO is believed once its old session has been silent for
// downlink_timeout_s (the rule that keeps a replayed HELLO from breaking a live session).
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

// HELLOs of the same vehicle (same key) from another boot: authentic, so a recording of them
// is what an attacker on the radio channel could replay.
std::vector<std::uint8_t> recorded_hellos(std::uint32_t boot_id) {
  hl_host_vehicle other{};
  hl_host_init(&other, testing::kTestKey.data(), boot_id, 0);
  hl_imu_sample imu{};
  imu.fz = HL_STANDARD_GRAVITY;
  std::vector<std::uint8_t> bytes;
  for (int ms = 0; ms < 600; ++ms) {
    hl_host_step(&other, 1, &imu);
    std::uint8_t buffer[512];
    const std::size_t n = hl_host_serial_take(&other, buffer, sizeof buffer);
    bytes.insert(bytes.end(), buffer, buffer + n);
  }
  return bytes;
}

TEST(GroundLinkShim, AReplayedHelloDoesNotBreakALiveSession) {
  LinkedVehicle rig;
  rig.ground().set_params(default_params());
  rig.run_commanding_ms(2000, protocol::Command{});
  ASSERT_TRUE(rig.ground().health(rig.now_s()).alive);
  const std::uint32_t auth_failures = rig.shim().link.counters.auth_failures;
  const auto hellos = recorded_hellos(7);
  for (int burst = 0; burst < 5; ++burst) {  // replayed now and then, in flight
    rig.inject_downlink(hellos);
    rig.run_commanding_ms(400, protocol::Command{});
  }
  const auto& health = rig.ground().health(rig.now_s());
  EXPECT_GE(health.hellos_ignored, 5U);
  EXPECT_EQ(health.sessions, 1U) << "a replayed HELLO started a session";
  EXPECT_TRUE(health.alive);
  // The vehicle never heard a frame it could not authenticate: the ground kept sealing in the
  // session the vehicle is in.
  EXPECT_EQ(rig.shim().link.counters.auth_failures, auth_failures);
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
