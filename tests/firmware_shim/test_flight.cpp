// The shim in flight: the paper's merge (PC + radio calibration + IMU loop + yaw OIC), the
// signs from a command to the motors, and the failsafe descent, cut-off and touchdown against a
// vertical plant with a floor.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "shim_rig.hpp"

using shimtest::default_params;
using shimtest::kG;
using shimtest::Rig;

namespace {

constexpr std::uint8_t ARM = HL_CMD_FLAG_ARM;
constexpr std::uint8_t LAND = HL_CMD_FLAG_LAND;

// Vertical motion of a level vehicle with a floor at z = 0. The accelerometer reads the specific
// force: thrust / m in the air, plus the floor's reaction when standing on it.
struct VerticalPlant {
  std::array<float, HL_PARAM_COUNT> p = default_params();
  double mass = 0.5;
  double z = 0.0, vz = 0.0;
  bool on_floor = true;
  double touchdown_t = -1.0, t = 0.0;
  double thrust = 0.0;
  double accel_range = 1e9;  // m/s^2: the 3DM-GX3-25 reads +-5 g

  hl_imu_sample step(const std::array<std::uint16_t, 4>& pwm, hl_imu_sample s) {
    const double dt = 0.005;
    t += dt;
    thrust = 0.0;
    for (auto pulse : pwm) thrust += shimtest::thrust_of_pulse(p, pulse);
    const double a = thrust / mass - kG;
    if (on_floor && a <= 0.0) {
      vz = 0.0;
      s.fz = static_cast<float>(kG);  // the floor carries the rest of the weight
      return s;
    }
    on_floor = false;
    vz += a * dt;
    z += vz * dt;
    s.fz = static_cast<float>(thrust / mass);
    if (z <= 0.0) {
      // the floor stops the vehicle within this sample: its impulse m dv is what the
      // accelerometer sees (a specific force of -vz / dt on top of the thrust's)
      s.fz += static_cast<float>(-vz / dt);
      z = 0.0;
      vz = 0.0;
      on_floor = true;
      if (touchdown_t < 0) touchdown_t = t;
    }
    s.fz = static_cast<float>(std::clamp(static_cast<double>(s.fz), -accel_range, accel_range));
    return s;
  }
};

// A height controller standing in for the daemon: thrust for z_ref.
float pc_thrust(const VerticalPlant& v, double z_ref) {
  const double a = 4.0 * (z_ref - v.z) - 3.0 * v.vz;
  return static_cast<float>(std::clamp(v.mass * (kG + a), 0.0, 7.5));
}

// Arms on the floor and climbs to z_ref under the PC's control for `hover_ms`.
void take_off(Rig& rig, VerticalPlant& v, double z_ref, std::uint32_t hover_ms) {
  rig.arm();
  ASSERT_EQ(rig.state(), HL_SHIM_ARMED);
  rig.plant = [&v](Rig& r) { return v.step(r.pwm(), r.imu_); };
  rig.sync_commands();
  for (std::uint32_t t = 0; t < hover_ms; t += 5) {
    if (t % 50 == 0) rig.command(pc_thrust(v, z_ref), ARM);
    rig.tick();
  }
  ASSERT_EQ(rig.state(), HL_SHIM_FLYING);
  ASSERT_NEAR(v.z, z_ref, 0.05);
}

}  // namespace

TEST(ShimFlight, MergeAddsPcRadioAndImuTerms) {
  auto p = default_params();
  p[HL_P_RADIO_ENABLE] = 1.0f;
  Rig rig;
  rig.arm(p);
  const float radio[4] = {0.5f, 0.5f, -0.25f, 0.1f};
  hl_host_set_radio(rig.v(), radio);
  rig.imu_.phi = 0.05f;
  rig.imu_.theta = -0.02f;
  rig.imu_.q = 0.1f;  // body rate about y: theta' = -q at level roll
  rig.sync_commands();
  rig.run(50, 4.0f, ARM, true, 50, 1.5f, -0.5f);
  ASSERT_EQ(rig.state(), HL_SHIM_FLYING);
  const hl_shim& s = rig.shim();
  // tau_phi = PC + radio + IMU = 1.5 + 2 * 0.5 - 20 * 0.05
  EXPECT_NEAR(s.tau_cmd[0], 1.5f + 1.0f - 1.0f, 1e-4f);
  // tau_theta = -0.5 + 2 * -0.25 - (20 * -0.02 + 4 * theta'), theta' = -q - tan(phi) (...)
  float paper[3];
  const float body[3] = {0.0f, 0.1f, 0.0f};
  hl_body_rates_to_paper_rates(0.05f, -0.02f, body, paper);
  EXPECT_NEAR(s.tau_cmd[1], -0.5f - 0.5f - (20.0f * -0.02f + 4.0f * paper[1]), 1e-4f);
  // tau_psi = yaw OIC (psi = 0, psi' from the rates) + radio 2 * 0.1
  EXPECT_NEAR(s.tau_cmd[2], -(1.3017f * paper[2]) + 0.2f, 1e-3f);
  // u = u_PC + u_c: the collective the motors produce (no saturation here)
  EXPECT_NEAR(s.collective_n, 4.0f + 0.5f, 0.02f);
}

TEST(ShimFlight, CommandedTorquesReachTheRightMotors) {
  // +tau_phi: body -x moment, motors 2 and 3 (right, -y) above 0 and 1; +tau_theta: body -y,
  // front motors 0 and 3 up; yaw from the onboard OIC: psi > 0 gives tau_psi < 0, body -z:
  // counter-clockwise motors 1 and 3 up.
  struct Case {
    float tau_phi, tau_theta, psi;
    int up[2];
  };
  const Case cases[] = {
      {5.0f, 0.0f, 0.0f, {2, 3}}, {0.0f, 5.0f, 0.0f, {0, 3}}, {0.0f, 0.0f, 0.5f, {1, 3}}};
  for (const Case& c : cases) {
    auto p = default_params();
    p[HL_P_ATT_KP_ROLL] = p[HL_P_ATT_KD_ROLL] = p[HL_P_ATT_KP_PITCH] = p[HL_P_ATT_KD_PITCH] = 0.0f;
    Rig rig;
    rig.arm(p);
    rig.imu_.psi = c.psi;
    rig.sync_commands();
    rig.run(50, 4.0f, ARM, true, 50, c.tau_phi, c.tau_theta);
    ASSERT_EQ(rig.state(), HL_SHIM_FLYING);
    const auto pwm = rig.pwm();
    const int lo = *std::min_element(pwm.begin(), pwm.end());
    for (int i = 0; i < 4; ++i) {
      const bool up = i == c.up[0] || i == c.up[1];
      EXPECT_EQ(pwm[static_cast<std::size_t>(i)] > lo, up)
          << "motor " << i << " tau " << c.tau_phi << "," << c.tau_theta << " psi " << c.psi;
    }
  }
}

TEST(ShimFlight, HoverThrustIsLearnedWhileFlying) {
  Rig rig;
  VerticalPlant v;
  take_off(rig, v, 1.0, 8000);
  // thrust per unit specific force: the vehicle's mass in the curve's newtons
  EXPECT_NEAR(hl_shim_hover_thrust(&rig.shim()), 0.5 * kG, 0.05);
}

TEST(ShimFlight, FailsafeDescendsFromHoverAtABoundedRateAndCutsAtTouchdown) {
  Rig rig;
  VerticalPlant v;
  take_off(rig, v, 1.0, 8000);
  const float hover = hl_shim_hover_thrust(&rig.shim());
  // the link goes quiet
  std::vector<float> collective;
  std::vector<double> speed;
  bool failsafe_seen = false;
  std::uint32_t t_fs = 0;
  for (int i = 0; i < 2000 && rig.state() != HL_SHIM_LANDED; ++i) {
    rig.tick();
    if (rig.state() == HL_SHIM_FAILSAFE) {
      if (!failsafe_seen) t_fs = rig.now();
      failsafe_seen = true;
      collective.push_back(rig.shim().collective_n);
      speed.push_back(v.vz);
    }
  }
  ASSERT_TRUE(failsafe_seen);
  ASSERT_EQ(rig.state(), HL_SHIM_LANDED);
  EXPECT_EQ(rig.reason(), HL_REASON_TOUCHDOWN);
  for (auto pulse : rig.pwm()) EXPECT_EQ(pulse, 1000);
  // starts from the hover thrust and never moves faster than the slew limit allows
  EXPECT_NEAR(collective.front(), hover, 0.02f * hover);
  const float max_step = HL_SHIM_FAILSAFE_SLEW_PER_S * hover * 0.005f;
  for (std::size_t i = 1; i < collective.size(); ++i) {
    ASSERT_LE(std::fabs(collective[i] - collective[i - 1]), max_step * 1.05f + 0.01f) << i;
  }
  // it goes below hover (descends), and the vehicle comes down near DESCENT_RATE
  EXPECT_LT(*std::min_element(collective.begin(), collective.end()), 0.95f * hover);
  EXPECT_GT(v.touchdown_t, 0.0);
  const double fastest = *std::min_element(speed.begin(), speed.end());
  EXPECT_LT(fastest, -0.25);  // DESCENT_RATE = 0.3 m/s
  EXPECT_GT(fastest, -0.45);
  // the touchdown cut-off came after TOUCHDOWN_TIME_S on the floor, well before the timeout
  const double landed_after_touchdown = v.t - v.touchdown_t;
  EXPECT_GE(landed_after_touchdown, 0.3);
  EXPECT_LT(landed_after_touchdown, 3.0);
  EXPECT_LT(rig.shim().state_since_ms - t_fs, 5000u);
}

TEST(ShimFlight, FailsafeFindsTouchdownEvenWhenTheImpactClipsTheAccelerometer) {
  Rig rig;
  VerticalPlant v;
  v.accel_range = 5.0 * kG;  // the impact's spike is cut: part of the stop goes unseen
  take_off(rig, v, 1.0, 8000);
  std::uint32_t t_fs = 0;
  for (int i = 0; i < 2000 && rig.state() != HL_SHIM_LANDED; ++i) {
    rig.tick();
    if (rig.state() == HL_SHIM_FAILSAFE && t_fs == 0) t_fs = rig.now();
  }
  EXPECT_EQ(rig.state(), HL_SHIM_LANDED);
  EXPECT_EQ(rig.reason(), HL_REASON_TOUCHDOWN);
  EXPECT_GT(v.touchdown_t, 0.0);
  EXPECT_LT(v.t - v.touchdown_t, 3.0);
}

TEST(ShimFlight, FailsafeFromHighUpEndsAtTheCutoffStillInTheAir) {
  Rig rig;
  VerticalPlant v;
  take_off(rig, v, 10.0, 12000);
  std::uint32_t t_fs = 0;
  for (int i = 0; i < 1400 && rig.state() != HL_SHIM_LANDED; ++i) {
    rig.tick();
    if (rig.state() == HL_SHIM_FAILSAFE && t_fs == 0) t_fs = rig.now();
  }
  ASSERT_EQ(rig.state(), HL_SHIM_LANDED);
  EXPECT_EQ(rig.reason(), HL_REASON_CUTOFF_TIMEOUT);
  EXPECT_EQ(rig.shim().state_since_ms - t_fs, 5000u);
  EXPECT_GT(v.z, 5.0);  // it was descending, not falling
  EXPECT_LT(v.z, 9.5);
}

TEST(ShimFlight, FailsafeLevelsWithoutPcTorques) {
  Rig rig;
  VerticalPlant v;
  take_off(rig, v, 1.0, 3000);
  rig.plant = nullptr;
  rig.imu_.phi = 0.2f;
  rig.imu_.theta = -0.1f;
  rig.sync_commands();
  rig.run(50, 4.9f, ARM, true, 50, 10.0f, 10.0f);  // PC torques while still flying
  EXPECT_EQ(rig.state(), HL_SHIM_FLYING);
  EXPECT_NEAR(rig.shim().tau_cmd[0], 10.0f - 20.0f * 0.2f, 1e-3f);
  rig.run(600, 0.0f, 0, false);
  ASSERT_EQ(rig.state(), HL_SHIM_FAILSAFE);
  // the IMU loop plus the leveling term, no PC torque
  EXPECT_NEAR(rig.shim().tau_cmd[0], -(20.0f + HL_SHIM_LEVEL_KP) * 0.2f, 1e-3f);
  EXPECT_NEAR(rig.shim().tau_cmd[1], (20.0f + HL_SHIM_LEVEL_KP) * 0.1f, 1e-3f);
}

TEST(ShimFlight, LandFlagCutsTheMotorsAtTouchdownInNormalFlight) {
  Rig rig;
  VerticalPlant v;
  take_off(rig, v, 1.0, 6000);
  // the daemon lands: reference below the floor, LAND set
  rig.sync_commands();
  std::uint32_t t = 0;
  for (; t < 10000 && rig.state() == HL_SHIM_FLYING; t += 5) {
    if (t % 50 == 0) rig.command(pc_thrust(v, -0.5), ARM | LAND);
    rig.tick();
  }
  EXPECT_EQ(rig.state(), HL_SHIM_LANDED);
  EXPECT_EQ(rig.reason(), HL_REASON_TOUCHDOWN);
  EXPECT_TRUE(v.on_floor);
  EXPECT_GE(v.t - v.touchdown_t, 0.3);
  for (auto pulse : rig.pwm()) EXPECT_EQ(pulse, 1000);
}

TEST(ShimFlight, WithoutLandTheFloorDoesNotCutTheMotors) {
  Rig rig;
  VerticalPlant v;
  take_off(rig, v, 1.0, 4000);
  rig.sync_commands();
  for (std::uint32_t t = 0; t < 5000; t += 5) {
    if (t % 50 == 0) rig.command(pc_thrust(v, -0.5), ARM);
    rig.tick();
  }
  EXPECT_TRUE(v.on_floor);
  EXPECT_EQ(rig.state(), HL_SHIM_FLYING);
}
