// Gain design from the config: the OIC (position-integral LQR) and the plain LQR for every
// subsystem by the DARE, the PID baseline tuned to the same closed-loop bandwidth, the
// integrator clamps in state units, and the yaw gains the vehicle runs.
#pragma once

#include <array>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>

#include "control/config.hpp"
#include "control/dare.hpp"
#include "control/models.hpp"

namespace hoverlink::control {

// Stability margins of the loop broken at the plant input, L(z) = K (zI - A)^-1 B: the phase
// margin at the (lowest) gain crossover, and the extra pure delay the loop tolerates there.
struct LoopMargins {
  double crossover_rps = 0.0;
  double phase_margin_deg = 0.0;
  double delay_margin_s = 0.0;
};
[[nodiscard]] LoopMargins input_margins(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                        const Eigen::RowVectorXd& K, double period_s);

struct SubsystemDesign {
  Subsystem subsystem = Subsystem::z;
  Augmentation form = Augmentation::position_integral;
  LinearModel model;
  Eigen::MatrixXd Q;
  Eigen::MatrixXd R;
  DareSolution solution;
  double bandwidth_rps = 0.0;  // position-reference -> position, -3 dB (see position_bandwidth)
  double peak_gain = 0.0;      // max |H| of the same response (resonance; 1 = none)
  LoopMargins margins;         // loop broken at the plant input

  [[nodiscard]] Eigen::RowVectorXd gain() const { return solution.K.row(0); }
};

struct PidDesign {
  PidGains gains;
  bool tuned = false;               // computed by match_oic_bandwidth (else: the manual gains)
  double z_pole_rps = 0.0;          // triple real pole of the altitude PID (tuned)
  double xy_pole_rps = 0.0;         // triple real pole of the position PIDs (tuned)
  double attitude_omega_rps = 0.0;  // natural frequency of the attitude PD (tuned)
  double attitude_damping = 0.0;    // damping ratio of the attitude PD (tuned)
  // z, x_theta, y_phi on the linear model (index Subsystem; psi unused)
  std::array<double, 4> bandwidth_rps{};
  std::array<double, 4> peak_gain{};
  std::array<LoopMargins, 4> margins{};
  std::array<Eigen::VectorXcd, 4> closed_loop_eigenvalues{};
  std::array<double, 4> spectral_radius{};
};

// Parameters of the onboard yaw OIC (protocol/include/hoverlink/params.h page 0).
struct YawUpload {
  double k_angle = 0.0;               // PSI_K_ANGLE
  double k_rate = 0.0;                // PSI_K_RATE
  double k_integral = 0.0;            // PSI_K_INTEGRAL
  double period_s = 0.0;              // PSI_PERIOD_S
  double integral_limit_rad_s = 0.0;  // PSI_INTEGRAL_LIMIT
  double tau_limit_rps2 = 0.0;        // PSI_TAU_LIMIT
  double psi_ref_rad = 0.0;           // PSI_REF
};

struct ControlDesign {
  double period_s = 0.05;
  double gravity = 9.80665;
  std::array<SubsystemDesign, 4> oic;  // index Subsystem
  std::array<SubsystemDesign, 4> lqr;
  PidDesign pid;
  // Integrator clamps in state units (m*s), from the limits' acceleration authority.
  std::array<double, 4> oic_sigma_limit{};
  std::array<double, 4> pid_sigma_limit{};
  YawUpload yaw;

  [[nodiscard]] const SubsystemDesign& oic_of(Subsystem s) const {
    return oic[static_cast<std::size_t>(s)];
  }
  [[nodiscard]] const SubsystemDesign& lqr_of(Subsystem s) const {
    return lqr[static_cast<std::size_t>(s)];
  }
};

// Designs everything, or throws: DareError when a subsystem has no stabilizing solution, e.g.
// the paper_literal form; its message names every refused subsystem (one paragraph each, with
// its modes; kind() is the first one's, modes() all of them); std::runtime_error when the PID
// tuning cannot meet its target.
[[nodiscard]] ControlDesign design_controllers(const ControlConfig& config, double gravity);

// One subsystem (throws DareError, message prefixed with the subsystem and form).
[[nodiscard]] SubsystemDesign design_subsystem(Subsystem s, Augmentation form,
                                               const SubsystemWeights& weights, double period_s,
                                               double gravity);

// -3 dB bandwidth (rad/s) from a position reference r to the position, on the discrete linear
// model with state feedback u = -K xi, the reference entering through the position error only
// (no feed-forward): xi_1 = x - r, sigma(k+1) = sigma(k) + T (x - r) when the model's last state
// is an integrator. The smallest frequency at which |H(e^{jwT})| < 1/sqrt(2); pi/T if none.
[[nodiscard]] double position_bandwidth(const LinearModel& model, const Eigen::RowVectorXd& K,
                                        double period_s);

// max over frequency of |H| for the same response (1 when there is no resonance peak).
[[nodiscard]] double position_peak_gain(const LinearModel& model, const Eigen::RowVectorXd& K,
                                        double period_s);

// The PID of `gains` written as state feedback on the position_integral model of subsystem s
// (exact on the linear model when the attitude loop has no integral term).
[[nodiscard]] Eigen::RowVectorXd pid_state_gain(Subsystem s, const PidGains& gains, double gravity);

// The fair PID tuning (README.md "PID baseline"): the attitude PD (kp = w^2, kd = 2 zeta w)
// takes w and zeta of the OIC x-theta design's attitude pole pair (its fastest complex pair);
// the altitude and position loops get a triple real pole p (kp = 3p^2, ki = p^3, kd = 3p),
// p found by bisection so that the PID's position bandwidth on the linear model equals the
// OIC's.
[[nodiscard]] PidDesign tune_pid_to_bandwidth(const std::array<SubsystemDesign, 4>& oic,
                                              double period_s, double gravity);

}  // namespace hoverlink::control
