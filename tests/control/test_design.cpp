// The corrected models, the default design (gains and poles pinned, so that a change shows up),
// the plain LQR, the PID tuning rule, the integrator clamps and the yaw upload.
#include "control/design.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "control/thrust.hpp"

namespace hoverlink::control {
namespace {

constexpr double kT = 0.05;
constexpr double kG = 9.80665;

TEST(Models, AreTheCorrectedPaperModels) {
  const LinearModel x = plant_model(Subsystem::x_theta, kT, kG);
  const LinearModel y = plant_model(Subsystem::y_phi, kT, kG);
  Eigen::MatrixXd ax(4, 4);
  ax << 1, kT, 0, 0, 0, 1, -kG * kT, 0, 0, 0, 1, kT, 0, 0, 0, 1;
  EXPECT_EQ(x.A, ax);  // -g T: m x'' = -u sin(theta)
  ax(1, 2) = kG * kT;
  EXPECT_EQ(y.A, ax);  // +g T: m y'' = u cos(theta) sin(phi)
  EXPECT_EQ(x.B, Eigen::Vector4d(0, 0, 0, kT));
  const LinearModel z = augmented_model(Subsystem::z, Augmentation::position_integral, kT, kG);
  Eigen::Matrix3d az;
  az << 1, kT, 0, 0, 1, 0, kT, 0, 1;  // sigma(k+1) = sigma(k) + T e_z(k)
  EXPECT_EQ(z.A, az);
  EXPECT_EQ(z.states, (std::vector<std::string>{"e_z", "e_zdot", "sigma_z"}));
  const LinearModel xl = augmented_model(Subsystem::x_theta, Augmentation::paper_literal, kT, kG);
  EXPECT_EQ(xl.size(), 8);
  EXPECT_EQ(xl.A.bottomLeftCorner(4, 4), kT * Eigen::Matrix4d::Identity());  // C = T I
  EXPECT_EQ(xl.A.bottomRightCorner(4, 4), Eigen::Matrix4d::Identity());
  EXPECT_EQ(state_count(Subsystem::y_phi, Augmentation::paper_literal), 8);
  EXPECT_EQ(state_count(Subsystem::psi, Augmentation::position_integral), 3);
}

TEST(Design, DefaultGainsAndPoles) {
  const ControlDesign d = design_controllers(default_control_config(), kG);
  const Eigen::RowVectorXd kz = d.oic_of(Subsystem::z).gain();
  EXPECT_NEAR(kz(0), 0.424756, 1e-6);
  EXPECT_NEAR(kz(1), 0.929776, 1e-6);
  EXPECT_NEAR(kz(2), 0.0441373, 1e-7);
  // facts/control.md: with the paper's z weights the slowest pole has |lambda| ~ 0.993.
  EXPECT_NEAR(d.oic_of(Subsystem::z).solution.spectral_radius, 0.992966, 1e-6);
  const Eigen::RowVectorXd kx = d.oic_of(Subsystem::x_theta).gain();
  const Eigen::RowVectorXd ky = d.oic_of(Subsystem::y_phi).gain();
  EXPECT_NEAR(kx(0), -13.4899, 1e-3);
  EXPECT_NEAR(kx(2), 72.3093, 1e-3);
  // y-phi: Q scaled with the paper's R ratio gives the same gains up to the coupling sign.
  for (int i : {0, 1, 4}) {
    EXPECT_NEAR(ky(i), -kx(i), 1e-9 * std::abs(kx(i)));
  }
  for (int i : {2, 3}) {
    EXPECT_NEAR(ky(i), kx(i), 1e-9 * std::abs(kx(i)));
  }
  // The x-theta poles: attitude pair ~7.5 rad/s, position pair ~1.5 rad/s, integrator ~0.37.
  std::vector<double> wn;
  for (Eigen::Index i = 0; i < 5; ++i) {
    wn.push_back(
        std::abs(std::log(d.oic_of(Subsystem::x_theta).solution.closed_loop_eigenvalues(i))) / kT);
  }
  std::sort(wn.begin(), wn.end());
  EXPECT_NEAR(wn[0], 0.37, 0.01);
  EXPECT_NEAR(wn[1], 1.49, 0.02);
  EXPECT_NEAR(wn[3], 7.47, 0.05);
  // And its margins at the plant input: at least 60 ms of extra delay.
  EXPECT_GT(d.oic_of(Subsystem::x_theta).margins.delay_margin_s, 0.060);
  EXPECT_GT(d.oic_of(Subsystem::x_theta).margins.phase_margin_deg, 40.0);
  for (const Subsystem s : kSubsystems) {
    EXPECT_LE(d.oic_of(s).solution.relative_residual, 1e-10);
    EXPECT_LE(d.lqr_of(s).solution.relative_residual, 1e-10);
    EXPECT_LT(d.lqr_of(s).solution.spectral_radius, 1.0);
  }
}

TEST(Design, PlainLqrUsesTheSameWeightsWithoutTheIntegrator) {
  const ControlConfig c = default_control_config();
  const ControlDesign d = design_controllers(c, kG);
  for (const Subsystem s : kSubsystems) {
    const SubsystemDesign& lqr = d.lqr_of(s);
    const SubsystemDesign& oic = d.oic_of(s);
    EXPECT_EQ(lqr.model.size() + 1, oic.model.size());
    EXPECT_EQ(lqr.Q, oic.Q.topLeftCorner(lqr.model.size(), lqr.model.size()));
    EXPECT_EQ(lqr.R, oic.R);
  }
}

TEST(Design, PidIsTunedToTheOicBandwidthAndAttitudePair) {
  const ControlDesign d = design_controllers(default_control_config(), kG);
  const PidDesign& pid = d.pid;
  ASSERT_TRUE(pid.tuned);
  for (const Subsystem s : {Subsystem::z, Subsystem::x_theta, Subsystem::y_phi}) {
    const auto i = static_cast<std::size_t>(s);
    EXPECT_NEAR(pid.bandwidth_rps[i], d.oic[i].bandwidth_rps, 1e-6 * d.oic[i].bandwidth_rps);
    EXPECT_LT(pid.spectral_radius[i], 1.0);
    // Not picked to lose: a resonance peak no worse than 10 % above the OIC's, every pole
    // reasonably damped (zeta >= 0.45; the cascade's interaction pair sits near 0.5), and
    // comparable delay margins.
    EXPECT_LE(pid.peak_gain[i], 1.1 * d.oic[i].peak_gain);
    for (Eigen::Index k = 0; k < pid.closed_loop_eigenvalues[i].size(); ++k) {
      const std::complex<double> sp = std::log(pid.closed_loop_eigenvalues[i](k)) / kT;
      EXPECT_GE(-sp.real() / std::abs(sp), 0.45);
    }
    EXPECT_GT(pid.margins[i].delay_margin_s, 0.6 * d.oic[i].margins.delay_margin_s);
  }
  // The rule: triple pole p, kp = 3p^2, ki = p^3, kd = 3p; attitude PD from the OIC's pair.
  const double p = pid.xy_pole_rps;
  EXPECT_NEAR(pid.gains.x.kp, 3 * p * p, 1e-12);
  EXPECT_NEAR(pid.gains.x.ki, p * p * p, 1e-12);
  EXPECT_NEAR(pid.gains.x.kd, 3 * p, 1e-12);
  EXPECT_NEAR(pid.gains.theta.kp, pid.attitude_omega_rps * pid.attitude_omega_rps, 1e-9);
  EXPECT_NEAR(pid.attitude_omega_rps, 7.47, 0.05);
  EXPECT_EQ(pid.gains.theta.ki, 0.0);
  EXPECT_EQ(pid.gains.y.kp, pid.gains.x.kp);
}

TEST(Design, PidStateGainIsTheCascadeOnTheLinearModel) {
  PidGains g;
  g.x = {2.0, 0.5, 3.0};
  g.theta = {40.0, 0.0, 9.0};
  const Eigen::RowVectorXd k = pid_state_gain(Subsystem::x_theta, g, kG);
  // tau = -40 (theta - (2 e + 3 e' + 0.5 s) / g) - 9 theta'
  EXPECT_NEAR(k(0), -40.0 * 2.0 / kG, 1e-12);
  EXPECT_NEAR(k(1), -40.0 * 3.0 / kG, 1e-12);
  EXPECT_NEAR(k(2), 40.0, 1e-12);
  EXPECT_NEAR(k(3), 9.0, 1e-12);
  EXPECT_NEAR(k(4), -40.0 * 0.5 / kG, 1e-12);
  g.phi = g.theta;
  g.y = g.x;
  const Eigen::RowVectorXd ky = pid_state_gain(Subsystem::y_phi, g, kG);
  EXPECT_NEAR(ky(0), -k(0), 1e-12);
  EXPECT_NEAR(ky(2), k(2), 1e-12);
}

TEST(Design, ManualPidGainsAreUsedAsGiven) {
  ControlConfig c = default_control_config();
  c.pid.tuning = PidTuningMode::manual;
  c.pid.gains.z = {1.0, 0.1, 1.5};
  c.pid.gains.x = {1.0, 0.1, 1.2};
  c.pid.gains.y = c.pid.gains.x;
  c.pid.gains.theta = {30.0, 0.0, 8.0};
  c.pid.gains.phi = c.pid.gains.theta;
  const ControlDesign d = design_controllers(c, kG);
  EXPECT_FALSE(d.pid.tuned);
  EXPECT_EQ(d.pid.gains.z.kp, 1.0);
  EXPECT_LT(d.pid.spectral_radius[static_cast<std::size_t>(Subsystem::x_theta)], 1.0);
}

TEST(Design, IntegratorClampsMatchTheAccelerationAuthority) {
  const ControlConfig c = default_control_config();
  const ControlDesign d = design_controllers(c, kG);
  const Eigen::RowVectorXd kz = d.oic_of(Subsystem::z).gain();
  const Eigen::RowVectorXd kx = d.oic_of(Subsystem::x_theta).gain();
  // z: k_sigma * sigma_max = the acceleration limit.
  EXPECT_NEAR(kz(2) * d.oic_sigma_limit[0], c.limits.integral_limit_z_mps2, 1e-12);
  // x: the tilt the integrator holds at its clamp is a_max / g.
  EXPECT_NEAR(std::abs(kx(4)) * d.oic_sigma_limit[1] / kx(2), c.limits.integral_limit_xy_mps2 / kG,
              1e-12);
  EXPECT_NEAR(d.pid.gains.z.ki * d.pid_sigma_limit[0], c.limits.integral_limit_z_mps2, 1e-12);
}

TEST(Design, YawUploadIsThePsiOic) {
  const ControlConfig c = default_control_config();
  const ControlDesign d = design_controllers(c, kG);
  const Eigen::RowVectorXd k = d.oic_of(Subsystem::psi).gain();
  EXPECT_EQ(d.yaw.k_angle, k(0));
  EXPECT_EQ(d.yaw.k_rate, k(1));
  EXPECT_EQ(d.yaw.k_integral, k(2));
  EXPECT_EQ(d.yaw.period_s, c.period_s);
  EXPECT_NEAR(d.yaw.integral_limit_rad_s * k(2), c.limits.yaw_integral_limit_rps2, 1e-12);
  EXPECT_EQ(d.yaw.tau_limit_rps2, c.limits.yaw_tau_limit_rps2);
}

TEST(Design, PaperLiteralIsRefusedWithTheSubsystemNamed) {
  ControlConfig c = default_control_config();
  c.form = Augmentation::paper_literal;
  for (const Subsystem s : kSubsystems) {
    c.weights[static_cast<std::size_t>(s)] = default_weights(s, Augmentation::paper_literal);
  }
  try {
    (void)design_controllers(c, kG);
    FAIL();
  } catch (const DareError& e) {
    EXPECT_EQ(e.kind(), DareError::Kind::not_stabilizable);
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("z subsystem (paper_literal): DARE: (A, B) is not stabilizable", 0), 0U)
        << what;
    for (const char* name :
         {"\nx_theta subsystem (paper_literal)", "\ny_phi subsystem (paper_literal)",
          "\npsi subsystem (paper_literal)"}) {
      EXPECT_NE(what.find(name), std::string::npos) << name;
    }
    EXPECT_EQ(e.modes().size(), 1U + 3U + 3U + 1U);
  }
}

TEST(Thrust, ExactLinearizationAndItsClamps) {
  VehicleLimits v;
  v.mass_kg = 0.5;
  v.min_thrust_n = 0.2;
  v.max_thrust_n = 8.0;
  const double hover = v.mass_kg * v.gravity;
  ThrustResult r = linearized_thrust(0.0, {}, v, 0.35);
  EXPECT_NEAR(r.thrust_n, hover, 1e-12);
  EXPECT_NEAR(r.u1_achieved, 0.0, 1e-12);
  // Tilted 10 deg each way: u = m (u1 + g) / (cos th cos ph) and z'' = u1 exactly.
  const estimation::PaperAngles tilt{0.17, -0.17, 0.4};
  r = linearized_thrust(1.0, tilt, v, 0.35);
  EXPECT_NEAR(r.thrust_n, v.mass_kg * (1.0 + v.gravity) / (std::cos(0.17) * std::cos(0.17)), 1e-12);
  EXPECT_NEAR(r.u1_achieved, 1.0, 1e-12);
  EXPECT_FALSE(r.tilt_clamped);
  // Beyond the clamp the tilt used is max_tilt: no blow-up.
  r = linearized_thrust(0.0, {1.2, 0.0, 0.0}, v, 0.35);
  EXPECT_TRUE(r.tilt_clamped);
  EXPECT_NEAR(r.thrust_n, hover / std::cos(0.35), 1e-12);
  // Saturation.
  r = linearized_thrust(20.0, {}, v, 0.35);
  EXPECT_TRUE(r.saturated_high);
  EXPECT_EQ(r.thrust_n, 8.0);
  r = linearized_thrust(-20.0, {}, v, 0.35);
  EXPECT_TRUE(r.saturated_low);
  EXPECT_EQ(r.thrust_n, 0.2);
  r = linearized_thrust(std::numeric_limits<double>::quiet_NaN(), {}, v, 0.35);
  EXPECT_TRUE(r.saturated_low);
  EXPECT_EQ(r.thrust_n, 0.2);
  r = linearized_thrust(0.0, {std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0}, v, 0.35);
  EXPECT_TRUE(std::isfinite(r.thrust_n));
}

}  // namespace
}  // namespace hoverlink::control
