// Every state transition of the shim and its timing, on the virtual clock, through the real link.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "shim_rig.hpp"

using shimtest::default_params;
using shimtest::Rig;

namespace {

constexpr std::uint8_t ARM = HL_CMD_FLAG_ARM;
constexpr std::uint8_t KILL = HL_CMD_FLAG_KILL;

// In the air: the accelerometer reads what the thrust explains (no ground contact), so only
// the timers end a failsafe.
void airborne_plant(Rig& rig) {
  rig.plant = [](Rig& r) {
    hl_imu_sample s = r.imu_;
    float t = 0.0f;
    const auto p = r.shim().cfg.p;
    std::array<float, HL_PARAM_COUNT> pa{};
    std::copy(p, p + HL_PARAM_COUNT, pa.begin());
    for (auto pulse : r.pwm()) t += shimtest::thrust_of_pulse(pa, pulse);
    s.fz = t / 0.5f;
    return s;
  };
}

void fly(Rig& rig, float thrust = 4.9f) {
  rig.arm();
  ASSERT_EQ(rig.state(), HL_SHIM_ARMED);
  airborne_plant(rig);
  rig.run(100, thrust, ARM);
  ASSERT_EQ(rig.state(), HL_SHIM_FLYING);
}

bool all_pwm(const Rig& rig, std::uint16_t v) {
  for (auto p : rig.pwm()) {
    if (p != v) return false;
  }
  return true;
}

}  // namespace

TEST(ShimStates, BootsDisarmedWithMotorsOff) {
  Rig rig;
  EXPECT_EQ(rig.state(), HL_SHIM_DISARMED);
  EXPECT_EQ(rig.reason(), HL_REASON_BOOT);
  EXPECT_TRUE(all_pwm(rig, HL_SHIM_DEFAULT_PWM_OFF_US));
  rig.run(500, 3.0f, ARM);  // commands without a session are refused by the receiver
  EXPECT_EQ(rig.state(), HL_SHIM_DISARMED);
  EXPECT_TRUE(all_pwm(rig, HL_SHIM_DEFAULT_PWM_OFF_US));
}

TEST(ShimStates, ArmingIsRefusedWithoutParameters) {
  Rig rig;
  ASSERT_TRUE(rig.connect());
  rig.run(200, 0.0f, 0);
  rig.run(200, 0.0f, ARM);
  EXPECT_EQ(rig.state(), HL_SHIM_DISARMED);
  EXPECT_EQ(rig.reason(), HL_REASON_NO_PARAMS);
  EXPECT_GE(rig.shim().counters.arm_refusals, 1u);
  EXPECT_EQ(rig.shim().counters.last_fault, HL_REASON_NO_PARAMS);
  // the request stays pending while ARM is held: the set arriving arms the vehicle
  const auto p = default_params();
  for (std::uint8_t page = 0; page < HL_PARAM_PAGES; ++page) {
    rig.feed(rig.set_page_frame(1, page, p));
    rig.run(50, 0.0f, ARM);
  }
  EXPECT_EQ(rig.state(), HL_SHIM_ARMED);
}

TEST(ShimStates, ArmingNeedsArmToBeRaisedAfterBeingDropped) {
  Rig rig;
  ASSERT_TRUE(rig.connect());
  ASSERT_TRUE(rig.upload(default_params()));
  rig.run(500, 0.0f, ARM);  // ARM from the very first command: not an explicit arm
  EXPECT_EQ(rig.state(), HL_SHIM_DISARMED);
  rig.run(100, 0.0f, 0);
  rig.run(100, 0.0f, ARM);
  EXPECT_EQ(rig.state(), HL_SHIM_ARMED);
  EXPECT_EQ(rig.reason(), HL_REASON_ARM_COMMAND);
}

TEST(ShimStates, ArmingWaitsForRecoveryTimeOfValidCommands) {
  Rig rig;
  ASSERT_TRUE(rig.connect());
  ASSERT_TRUE(rig.upload(default_params()));
  rig.sync_commands();
  rig.command(0.0f, 0);  // the stream starts here
  rig.tick();
  const std::uint32_t t0 = rig.now();
  ASSERT_EQ(rig.shim().stream_start_ms, t0);
  for (int i = 0; i < 9; ++i) rig.tick();  // t0 + 45
  rig.command(0.0f, ARM);                  // ARM raised at t0 + 50
  rig.tick();
  while (rig.now() - t0 < 95u) {
    EXPECT_EQ(rig.state(), HL_SHIM_DISARMED) << rig.now() - t0;
    rig.tick();
  }
  EXPECT_EQ(rig.state(), HL_SHIM_DISARMED);  // t0 + 95
  rig.command(0.0f, ARM);                    // the stream goes on
  rig.tick();                                // t0 + 100 = RECOVERY_TIME_S
  EXPECT_EQ(rig.state(), HL_SHIM_ARMED);
  EXPECT_EQ(rig.shim().state_since_ms - t0, 100u);
}

TEST(ShimStates, ArmingNeedsZeroThrust) {
  Rig rig;
  rig.ready();
  rig.run(100, 1.0f, ARM);  // 1 N > ARM_THRUST_MAX_N (0.2 N)
  EXPECT_EQ(rig.state(), HL_SHIM_DISARMED);
  EXPECT_EQ(rig.reason(), HL_REASON_THRUST_NOT_ZERO);
  EXPECT_TRUE(all_pwm(rig, 1000));
  rig.run(50, 0.2f, ARM);  // at the threshold counts as zero
  EXPECT_EQ(rig.state(), HL_SHIM_ARMED);
}

TEST(ShimStates, ArmingIsRefusedWhenTilted) {
  Rig rig;
  rig.ready();
  rig.imu_.phi = 0.7f;  // beyond TILT_LIMIT 0.6 rad
  rig.run(100, 0.0f, ARM);
  EXPECT_EQ(rig.state(), HL_SHIM_DISARMED);
  EXPECT_EQ(rig.reason(), HL_REASON_TILT_LIMIT);
  rig.imu_.phi = 0.1f;
  rig.run(50, 0.0f, ARM);
  EXPECT_EQ(rig.state(), HL_SHIM_ARMED);
}

TEST(ShimStates, ArmedIdlesAndFliesWhenThrustIsCommanded) {
  Rig rig;
  rig.arm();
  ASSERT_EQ(rig.state(), HL_SHIM_ARMED);
  EXPECT_TRUE(all_pwm(rig, 1100));  // PWM_IDLE_US
  rig.run(200, 0.1f, ARM);          // within the zero band: stays armed at idle
  EXPECT_EQ(rig.state(), HL_SHIM_ARMED);
  rig.sync_commands();
  rig.command(3.0f, ARM);
  rig.tick();
  EXPECT_EQ(rig.state(), HL_SHIM_FLYING);
  EXPECT_EQ(rig.reason(), HL_REASON_THRUST);
  for (auto p : rig.pwm()) EXPECT_GT(p, 1100);
}

TEST(ShimStates, DroppingArmDisarmsArmedAndFlying) {
  Rig rig;
  rig.arm();
  rig.run(50, 0.0f, 0);
  EXPECT_EQ(rig.state(), HL_SHIM_DISARMED);
  EXPECT_EQ(rig.reason(), HL_REASON_DISARM_COMMAND);
  EXPECT_TRUE(all_pwm(rig, 1000));
  Rig rig2;
  fly(rig2);
  rig2.sync_commands();
  rig2.command(4.9f, 0);
  rig2.idle(1);  // acted on at reception, before the next IMU sample
  EXPECT_EQ(rig2.state(), HL_SHIM_DISARMED);
  EXPECT_TRUE(all_pwm(rig2, 1000));
}

TEST(ShimStates, LinkLossWhileArmedDisarmsAtTheTimeout) {
  Rig rig(0xFFFFFF00u);  // across the millisecond clock's wrap
  rig.arm();
  const std::uint32_t last = rig.shim().cmd_ms;
  while (rig.now() - last < 500u) {
    rig.tick();
    ASSERT_EQ(rig.state(), HL_SHIM_ARMED) << rig.now() - last;
  }
  rig.tick();  // last + 505: more than LINK_TIMEOUT_S without a valid COMMAND
  EXPECT_EQ(rig.state(), HL_SHIM_DISARMED);
  EXPECT_EQ(rig.reason(), HL_REASON_LINK_LOST);
  EXPECT_EQ(rig.shim().state_since_ms - last, 505u);
  // the link back with ARM still held does not re-arm
  rig.run(300, 0.0f, ARM);
  EXPECT_EQ(rig.state(), HL_SHIM_DISARMED);
}

TEST(ShimStates, LinkLossInFlightStartsTheFailsafeAtTheTimeout) {
  Rig rig(0xFFFFF000u);
  fly(rig);
  const std::uint32_t last = rig.shim().cmd_ms;
  while (rig.now() - last < 500u) {
    rig.tick();
    ASSERT_EQ(rig.state(), HL_SHIM_FLYING);
  }
  rig.tick();
  EXPECT_EQ(rig.state(), HL_SHIM_FAILSAFE);
  EXPECT_EQ(rig.reason(), HL_REASON_LINK_LOST);
  EXPECT_EQ(rig.shim().state_since_ms - last, 505u);
}

TEST(ShimStates, HeartbeatsDoNotKeepTheCommandStreamAlive) {
  Rig rig;
  fly(rig);
  const std::uint32_t last = rig.shim().cmd_ms;
  for (int i = 0; i < 120; ++i) {
    if (i % 40 == 0) rig.heartbeat(0);
    rig.tick();
  }
  EXPECT_EQ(rig.state(), HL_SHIM_FAILSAFE);
  EXPECT_EQ(rig.shim().state_since_ms - last, 505u);
  EXPECT_GE(rig.shim().counters.heartbeats, 3u);
}

TEST(ShimStates, FailsafeEndsAtTheCutoffTimeout) {
  Rig rig;
  fly(rig);
  rig.run(600, 0.0f, 0, /*send=*/false);
  ASSERT_EQ(rig.state(), HL_SHIM_FAILSAFE);
  const std::uint32_t t_fs = rig.shim().state_since_ms;
  while (rig.now() - t_fs < 4995u) {
    rig.tick();
    ASSERT_EQ(rig.state(), HL_SHIM_FAILSAFE) << rig.now() - t_fs;
  }
  rig.tick();  // FAILSAFE_CUTOFF_S = 5 s
  EXPECT_EQ(rig.state(), HL_SHIM_LANDED);
  EXPECT_EQ(rig.reason(), HL_REASON_CUTOFF_TIMEOUT);
  EXPECT_EQ(rig.shim().state_since_ms - t_fs, 5000u);
  EXPECT_TRUE(all_pwm(rig, 1000));
}

TEST(ShimStates, FailsafeIgnoresTheLinkComingBackAndArmBeingDropped) {
  Rig rig;
  fly(rig);
  rig.run(600, 0.0f, 0, false);
  ASSERT_EQ(rig.state(), HL_SHIM_FAILSAFE);
  rig.sync_commands();
  rig.run(500, 4.9f, ARM);  // the link is back: no return to FLYING
  EXPECT_EQ(rig.state(), HL_SHIM_FAILSAFE);
  rig.run(500, 0.0f, 0);  // a (restarted) daemon that has not armed: still descending
  EXPECT_EQ(rig.state(), HL_SHIM_FAILSAFE);
  for (auto p : rig.pwm()) EXPECT_GT(p, 1100);
}

TEST(ShimStates, RecoveryFromLandedNeedsArmDroppedThenRaised) {
  Rig rig;
  fly(rig);
  rig.run(6000, 0.0f, 0, false);
  ASSERT_EQ(rig.state(), HL_SHIM_LANDED);
  rig.sync_commands();
  rig.run(500, 0.0f, ARM);  // link back, ARM still held: stays landed
  EXPECT_EQ(rig.state(), HL_SHIM_LANDED);
  EXPECT_TRUE(all_pwm(rig, 1000));
  rig.run(50, 0.0f, 0);
  EXPECT_EQ(rig.state(), HL_SHIM_DISARMED);
  EXPECT_EQ(rig.reason(), HL_REASON_DISARM_COMMAND);
  rig.run(50, 0.0f, ARM);
  EXPECT_EQ(rig.state(), HL_SHIM_ARMED);
}

TEST(ShimStates, RecoveryAfterLinkLossWaitsForAFreshStream) {
  Rig rig;
  fly(rig);
  rig.run(6000, 0.0f, 0, false);
  ASSERT_EQ(rig.state(), HL_SHIM_LANDED);
  // the stream resumes with ARM dropped, then raised 20 ms later: ARMED only after 100 ms
  rig.command(0.0f, 0);
  rig.tick();
  const std::uint32_t t0 = rig.now();
  EXPECT_EQ(rig.state(), HL_SHIM_DISARMED);
  rig.tick();
  rig.tick();
  rig.tick();
  rig.command(0.0f, ARM);
  while (rig.now() - t0 < 100u) {
    rig.tick();
    if (rig.now() - t0 < 100u) {
      ASSERT_EQ(rig.state(), HL_SHIM_DISARMED) << rig.now() - t0;
    }
    if ((rig.now() - t0) % 50u == 0u) rig.command(0.0f, ARM);
  }
  EXPECT_EQ(rig.state(), HL_SHIM_ARMED);
  EXPECT_EQ(rig.shim().state_since_ms - t0, 100u);
}

TEST(ShimStates, KillStopsTheMotorsAtOnceInEveryArmedState) {
  for (int which = 0; which < 3; ++which) {
    Rig rig;
    if (which == 0) {
      rig.arm();
    } else {
      fly(rig);
      if (which == 2) rig.run(600, 0, 0, false);
    }
    const hl_shim_state before = rig.state();
    ASSERT_EQ(before, which == 0 ? HL_SHIM_ARMED : which == 1 ? HL_SHIM_FLYING : HL_SHIM_FAILSAFE);
    rig.command(4.9f, ARM | KILL);
    rig.idle(1);  // no IMU sample: the pulses change anyway
    EXPECT_EQ(rig.state(), HL_SHIM_LANDED) << which;
    EXPECT_EQ(rig.reason(), HL_REASON_KILL);
    EXPECT_TRUE(all_pwm(rig, 1000)) << which;
    EXPECT_EQ(rig.shim().counters.kills, 1u);
  }
}

TEST(ShimStates, KillIsLatchedUntilACommandWithoutArmAndANewArm) {
  Rig rig;
  fly(rig);
  rig.sync_commands();
  rig.run(50, 4.9f, ARM | KILL);
  ASSERT_EQ(rig.state(), HL_SHIM_LANDED);
  rig.run(300, 0.0f, ARM);  // KILL dropped but ARM kept: stays off
  EXPECT_EQ(rig.state(), HL_SHIM_LANDED);
  EXPECT_TRUE(all_pwm(rig, 1000));
  rig.run(50, 0.0f, KILL);  // ARM dropped with KILL still set: still killed
  EXPECT_EQ(rig.state(), HL_SHIM_LANDED);
  EXPECT_EQ(rig.reason(), HL_REASON_KILL);
  EXPECT_TRUE(rig.shim().kill_latched);
  rig.run(100, 0.0f, ARM);
  EXPECT_EQ(rig.state(), HL_SHIM_LANDED);
  rig.run(50, 0.0f, 0);  // without ARM and without KILL: latch released, disarmed
  EXPECT_EQ(rig.state(), HL_SHIM_DISARMED);
  EXPECT_FALSE(rig.shim().kill_latched);
  rig.run(50, 0.0f, ARM);
  EXPECT_EQ(rig.state(), HL_SHIM_ARMED);
}

TEST(ShimStates, HeartbeatKillIsHonoured) {
  Rig rig;
  fly(rig);
  rig.heartbeat(KILL);
  rig.idle(1);
  EXPECT_EQ(rig.state(), HL_SHIM_LANDED);
  EXPECT_EQ(rig.reason(), HL_REASON_KILL);
  EXPECT_TRUE(all_pwm(rig, 1000));
}

TEST(ShimStates, KillWhileDisarmedLatches) {
  Rig rig;
  rig.ready();
  rig.run(50, 0.0f, KILL);
  EXPECT_EQ(rig.state(), HL_SHIM_DISARMED);
  EXPECT_EQ(rig.reason(), HL_REASON_KILL);
  rig.run(100, 0.0f, ARM);
  EXPECT_EQ(rig.state(), HL_SHIM_DISARMED);
}

TEST(ShimStates, TiltBeyondTheLimit) {
  Rig rig;
  fly(rig);
  rig.imu_.theta = -0.65f;  // TILT_LIMIT 0.6
  rig.run(5, 4.9f, ARM);
  EXPECT_EQ(rig.state(), HL_SHIM_FAILSAFE);
  EXPECT_EQ(rig.reason(), HL_REASON_TILT_LIMIT);
  Rig rig2;
  rig2.arm();
  rig2.imu_.phi = 0.62f;
  rig2.run(5, 0.0f, ARM);
  EXPECT_EQ(rig2.state(), HL_SHIM_DISARMED);
  EXPECT_EQ(rig2.reason(), HL_REASON_TILT_LIMIT);
  EXPECT_TRUE(all_pwm(rig2, 1000));
}

TEST(ShimStates, InvalidImuSamplesHoldTheOutputThenStopTheMotors) {
  Rig rig;
  fly(rig);
  rig.plant = nullptr;
  rig.run(20, 4.9f, ARM);
  const auto before = rig.pwm();
  rig.imu_.q = std::numeric_limits<float>::quiet_NaN();
  rig.tick();
  EXPECT_EQ(rig.pwm(), before);  // held
  EXPECT_EQ(rig.state(), HL_SHIM_FLYING);
  EXPECT_EQ(rig.shim().counters.bad_imu, 1u);
  EXPECT_EQ(rig.shim().counters.last_fault, HL_REASON_BAD_INPUT);
  rig.imu_ = shimtest::level_imu();
  rig.tick();  // one good sample ends the run
  rig.imu_.fz = std::numeric_limits<float>::infinity();
  for (int i = 0; i < 10; ++i) {  // 10 bad samples: 45 ms after the first
    rig.tick();
    EXPECT_EQ(rig.state(), HL_SHIM_FLYING) << i;
  }
  rig.tick();  // 50 ms of nothing but bad samples
  EXPECT_EQ(rig.state(), HL_SHIM_LANDED);
  EXPECT_EQ(rig.reason(), HL_REASON_BAD_INPUT);
  EXPECT_TRUE(all_pwm(rig, 1000));
  EXPECT_EQ(rig.shim().counters.bad_imu, 12u);
  // implausible (finite) values count too
  Rig rig2;
  fly(rig2);
  rig2.plant = nullptr;
  rig2.imu_.r = 100.0f;  // rad/s
  rig2.tick();
  EXPECT_EQ(rig2.shim().counters.bad_imu, 1u);
}

TEST(ShimStates, SilentImuStopsTheMotors) {
  Rig rig;
  fly(rig);
  rig.idle(50);
  EXPECT_EQ(rig.state(), HL_SHIM_FLYING);
  rig.idle(1);  // 51 ms without a sample
  EXPECT_EQ(rig.state(), HL_SHIM_LANDED);
  EXPECT_EQ(rig.reason(), HL_REASON_BAD_INPUT);
  EXPECT_EQ(rig.shim().counters.imu_timeouts, 1u);
  EXPECT_TRUE(all_pwm(rig, 1000));
}

TEST(ShimStates, RefusedCommandsDoNotRefreshTheLink) {
  Rig rig;
  fly(rig);
  const std::uint32_t last = rig.shim().cmd_ms;
  rig.sync_commands();
  rig.run(600, 9.0f, ARM);  // above THRUST_MAX_N (8 N): authentic but refused
  EXPECT_EQ(rig.state(), HL_SHIM_FAILSAFE);
  EXPECT_EQ(rig.shim().state_since_ms - last, 505u);
  EXPECT_EQ(rig.shim().counters.bad_command, 12u);
  EXPECT_EQ(rig.shim().counters.last_fault, HL_REASON_BAD_INPUT);
}

TEST(ShimStates, DisarmedOutputIsOffForAnyInput) {
  Rig rig;
  rig.ready();
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> any(-1e3f, 1e3f);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int k = 0; k < 2000; ++k) {
    hl_imu_sample s{};
    float* f = &s.phi;
    for (int i = 0; i < 9; ++i) f[i] = (k % 7 == 0 && i == k % 9) ? nan : any(rng);
    rig.imu_ = s;
    const float radio[4] = {any(rng), nan, any(rng), 0.0f};
    hl_host_set_radio(rig.v(), radio);
    hl_host_set_battery(rig.v(), any(rng));
    if (k % 10 == 0) rig.command(any(rng) > 0 ? 3.0f : 0.0f, 0);
    rig.tick();
    ASSERT_TRUE(all_pwm(rig, 1000)) << k;
    ASSERT_EQ(rig.state(), HL_SHIM_DISARMED);
  }
  EXPECT_GT(rig.shim().counters.bad_imu, 0u);
  EXPECT_GT(rig.shim().counters.bad_radio, 0u);
  EXPECT_GT(rig.shim().counters.bad_battery, 0u);
}

TEST(ShimStates, YawIntegratorIsResetOnArming) {
  Rig rig;
  fly(rig);
  rig.imu_.psi = 0.3f;
  rig.run(1000, 4.9f, ARM);
  EXPECT_GT(rig.shim().yaw.sigma, 0.1f);
  rig.run(50, 0.0f, 0);
  rig.run(50, 0.0f, ARM);
  ASSERT_EQ(rig.state(), HL_SHIM_ARMED);
  EXPECT_EQ(rig.shim().yaw.sigma, 0.0f);
}

TEST(ShimStates, BadOrSilentImuWhileArmedDisarms) {
  Rig rig;
  rig.arm();
  rig.imu_.phi = std::numeric_limits<float>::quiet_NaN();
  for (int i = 0; i < 10; ++i) rig.tick();
  EXPECT_EQ(rig.state(), HL_SHIM_ARMED);  // 45 ms of bad samples: still armed, idle held
  EXPECT_TRUE(all_pwm(rig, 1100));
  rig.tick();
  EXPECT_EQ(rig.state(), HL_SHIM_DISARMED);
  EXPECT_EQ(rig.reason(), HL_REASON_BAD_INPUT);
  EXPECT_TRUE(all_pwm(rig, 1000));
  Rig rig2;
  rig2.arm();
  rig2.idle(51);
  EXPECT_EQ(rig2.state(), HL_SHIM_DISARMED);
  EXPECT_EQ(rig2.reason(), HL_REASON_BAD_INPUT);
  // a lock-out: ARM must drop and rise again
  rig2.run(200, 0.0f, ARM);
  EXPECT_EQ(rig2.state(), HL_SHIM_DISARMED);
  rig2.run(50, 0.0f, 0);
  rig2.run(50, 0.0f, ARM);
  EXPECT_EQ(rig2.state(), HL_SHIM_ARMED);
}
