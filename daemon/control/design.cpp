#include "control/design.hpp"

#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

namespace hoverlink::control {
namespace {

bool has_integrator(const LinearModel& model) {
  return !model.states.empty() && model.states.back().rfind("sigma_", 0) == 0;
}

std::complex<double> frequency_response(const Eigen::MatrixXcd& a_cl, const Eigen::VectorXcd& e,
                                        double omega, double T) {
  const Eigen::Index n = a_cl.rows();
  const std::complex<double> z = std::polar(1.0, omega * T);
  const Eigen::VectorXcd x = (z * Eigen::MatrixXcd::Identity(n, n) - a_cl).partialPivLu().solve(e);
  return x(0);
}

double spectral_radius(const Eigen::MatrixXd& m) {
  return m.eigenvalues().cwiseAbs().maxCoeff();
}

Eigen::MatrixXd closed_loop(const LinearModel& model, const Eigen::RowVectorXd& K) {
  return model.A - model.B * K;
}

// Bisection on a monotone increasing function f(p) to reach `target`, p in [lo, hi].
template <typename F>
double solve_increasing(F f, double target, double lo, double hi) {
  for (int i = 0; i < 100; ++i) {
    const double mid = std::sqrt(lo * hi);
    if (f(mid) < target) {
      lo = mid;
    } else {
      hi = mid;
    }
    if (hi / lo < 1.0 + 1e-10) {
      break;
    }
  }
  return std::sqrt(lo * hi);
}

PidGains gains_for(double z_pole, double xy_pole, double attitude_omega, double damping) {
  PidGains g;
  g.z = {3.0 * z_pole * z_pole, z_pole * z_pole * z_pole, 3.0 * z_pole};
  g.x = {3.0 * xy_pole * xy_pole, xy_pole * xy_pole * xy_pole, 3.0 * xy_pole};
  g.y = g.x;
  g.theta = {attitude_omega * attitude_omega, 0.0, 2.0 * damping * attitude_omega};
  g.phi = g.theta;
  return g;
}

// The closed loop from the position reference: x(k+1) = A_cl x + e r, y = x_1.
struct ReferenceLoop {
  Eigen::MatrixXcd a;
  Eigen::VectorXcd e;
  bool stable = false;
};

ReferenceLoop reference_loop(const LinearModel& model, const Eigen::RowVectorXd& K, double T) {
  const Eigen::Index n = model.size();
  const Eigen::MatrixXd a_cl = closed_loop(model, K);
  Eigen::VectorXd e = model.B * K(0);
  if (has_integrator(model)) {
    e(n - 1) -= T;
  }
  return {a_cl.cast<std::complex<double>>(), e.cast<std::complex<double>>(),
          spectral_radius(a_cl) < 1.0};
}

}  // namespace

LoopMargins input_margins(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                          const Eigen::RowVectorXd& K, double period_s) {
  const double T = period_s;
  const Eigen::Index n = A.rows();
  const Eigen::MatrixXcd a = A.cast<std::complex<double>>();
  const Eigen::VectorXcd b = B.col(0).cast<std::complex<double>>();
  const Eigen::RowVectorXcd k = K.cast<std::complex<double>>();
  auto loop = [&](double omega) {
    const std::complex<double> z = std::polar(1.0, omega * T);
    const Eigen::VectorXcd x = (z * Eigen::MatrixXcd::Identity(n, n) - a).partialPivLu().solve(b);
    return (k * x)(0);
  };
  LoopMargins m;
  const double nyquist = std::numbers::pi / T;
  constexpr int kSteps = 20000;
  double previous = std::abs(loop(1e-4));
  double previous_omega = 1e-4;
  for (int i = 1; i <= kSteps; ++i) {
    const double omega = 1e-4 * std::pow(nyquist / 1e-4, static_cast<double>(i) / kSteps);
    const double magnitude = std::abs(loop(omega));
    if (previous > 1.0 && magnitude <= 1.0) {
      double lo = previous_omega;
      double hi = omega;
      for (int j = 0; j < 60; ++j) {
        const double mid = 0.5 * (lo + hi);
        (std::abs(loop(mid)) > 1.0 ? lo : hi) = mid;
      }
      const double wc = 0.5 * (lo + hi);
      // u = -L u: the phase margin is the distance of arg(L) from -180 deg.
      const double pm = std::numbers::pi - std::abs(std::arg(loop(wc)));
      m.crossover_rps = wc;
      m.phase_margin_deg = pm * 180.0 / std::numbers::pi;
      m.delay_margin_s = pm / wc;
      break;
    }
    previous = magnitude;
    previous_omega = omega;
  }
  return m;
}

double position_peak_gain(const LinearModel& model, const Eigen::RowVectorXd& K, double period_s) {
  const double T = period_s;
  const ReferenceLoop loop = reference_loop(model, K, T);
  if (!loop.stable) {
    return std::numeric_limits<double>::infinity();
  }
  const double nyquist = std::numbers::pi / T;
  double peak = 0.0;
  constexpr int kSteps = 4000;
  for (int i = 0; i <= kSteps; ++i) {
    const double omega = 1e-4 * std::pow(nyquist / 1e-4, static_cast<double>(i) / kSteps);
    peak = std::max(peak, std::abs(frequency_response(loop.a, loop.e, omega, T)));
  }
  return peak;
}

double position_bandwidth(const LinearModel& model, const Eigen::RowVectorXd& K, double period_s) {
  const double T = period_s;
  const ReferenceLoop loop = reference_loop(model, K, T);
  if (!loop.stable) {
    return 0.0;  // unstable: no bandwidth
  }
  const Eigen::MatrixXcd& a = loop.a;
  const Eigen::VectorXcd& ec = loop.e;
  const double nyquist = std::numbers::pi / T;
  const double threshold = 1.0 / std::sqrt(2.0);
  double previous = 1e-4;
  constexpr int kSteps = 500;  // coarse scan; the crossing is then bisected
  for (int i = 1; i <= kSteps; ++i) {
    const double omega = 1e-4 * std::pow(nyquist / 1e-4, static_cast<double>(i) / kSteps);
    if (std::abs(frequency_response(a, ec, omega, T)) < threshold) {
      double lo = previous;
      double hi = omega;
      for (int k = 0; k < 60; ++k) {
        const double mid = 0.5 * (lo + hi);
        if (std::abs(frequency_response(a, ec, mid, T)) < threshold) {
          hi = mid;
        } else {
          lo = mid;
        }
      }
      return 0.5 * (lo + hi);
    }
    previous = omega;
  }
  return nyquist;
}

Eigen::RowVectorXd pid_state_gain(Subsystem s, const PidGains& gains, double g) {
  Eigen::RowVectorXd k;
  switch (s) {
    case Subsystem::z:
      k.resize(3);
      k << gains.z.kp, gains.z.kd, gains.z.ki;
      return k;
    case Subsystem::x_theta: {
      // theta_ref = (kp e + kd e' + ki sigma) / g;  tau = -kp_t (theta - theta_ref) - kd_t theta'
      const double a = gains.theta.kp / g;
      k.resize(5);
      k << -a * gains.x.kp, -a * gains.x.kd, gains.theta.kp, gains.theta.kd, -a * gains.x.ki;
      return k;
    }
    case Subsystem::y_phi: {
      // phi_ref = -(kp e + kd e' + ki sigma) / g
      const double a = gains.phi.kp / g;
      k.resize(5);
      k << a * gains.y.kp, a * gains.y.kd, gains.phi.kp, gains.phi.kd, a * gains.y.ki;
      return k;
    }
    case Subsystem::psi:
      break;
  }
  return Eigen::RowVectorXd::Zero(3);
}

SubsystemDesign design_subsystem(Subsystem s, Augmentation form, const SubsystemWeights& weights,
                                 double period_s, double gravity) {
  const double T = period_s;  // the paper's names
  const double g = gravity;
  SubsystemDesign d;
  d.subsystem = s;
  d.form = form;
  d.model = augmented_model(s, form, T, g);
  const Eigen::Index n = d.model.size();
  if (static_cast<Eigen::Index>(weights.q.size()) != n) {
    throw DareError(DareError::Kind::bad_dimensions,
                    std::string(to_string(s)) + " (" + to_string(form) + "): q has " +
                        std::to_string(weights.q.size()) + " entries, the model has " +
                        std::to_string(n) + " states");
  }
  d.Q = Eigen::Map<const Eigen::VectorXd>(weights.q.data(), n).asDiagonal();
  d.R = Eigen::MatrixXd::Constant(1, 1, weights.r);
  DareOptions options;
  options.state_names = d.model.states;
  try {
    d.solution = solve_dare(d.model.A, d.model.B, d.Q, d.R, options);
  } catch (const DareError& e) {
    throw DareError(e.kind(),
                    std::string(to_string(s)) + " subsystem (" + to_string(form) + "): " + e.what(),
                    e.modes());
  }
  d.bandwidth_rps = position_bandwidth(d.model, d.gain(), T);
  d.peak_gain = position_peak_gain(d.model, d.gain(), T);
  d.margins = input_margins(d.model.A, d.model.B, d.gain(), T);
  return d;
}

PidDesign tune_pid_to_bandwidth(const std::array<SubsystemDesign, 4>& oic, double period_s,
                                double gravity) {
  const double T = period_s;  // the paper's names
  const double g = gravity;
  const LinearModel z_model = augmented_model(Subsystem::z, Augmentation::position_integral, T, g);
  const LinearModel x_model =
      augmented_model(Subsystem::x_theta, Augmentation::position_integral, T, g);
  const double nyquist = std::numbers::pi / T;

  // The OIC's attitude pair: the fastest complex pair of x-theta (else its fastest pole).
  const Eigen::VectorXcd& eig =
      oic[static_cast<std::size_t>(Subsystem::x_theta)].solution.closed_loop_eigenvalues;
  std::complex<double> attitude = eig(eig.size() - 1);
  for (Eigen::Index i = eig.size() - 1; i >= 0; --i) {
    if (std::abs(eig(i).imag()) > 1e-9) {
      attitude = eig(i);
      break;
    }
  }
  const std::complex<double> s_att = std::log(attitude) / T;
  const double omega_a = std::abs(s_att);
  const double zeta_a =
      std::abs(eig(eig.size() - 1).imag()) > 0.0 || std::abs(attitude.imag()) > 1e-9
          ? -s_att.real() / omega_a
          : 1.0;

  auto z_bandwidth = [&](double p) {
    return position_bandwidth(z_model, pid_state_gain(Subsystem::z, gains_for(p, 1.0, 1.0, 1.0), g),
                              T);
  };
  auto x_bandwidth = [&](double p) {
    return position_bandwidth(
        x_model, pid_state_gain(Subsystem::x_theta, gains_for(1.0, p, omega_a, zeta_a), g), T);
  };
  // The bisection stays where the discrete loop is stable: the bandwidth is 0 past that, so the
  // upper end is the largest pole that is still stable and gives a higher bandwidth.
  auto upper = [&](auto bandwidth) {
    double hi = 1e-3;
    double best = 0.0;
    while (hi < nyquist) {
      const double bw = bandwidth(hi * 1.1);
      if (bw <= best) {
        break;
      }
      best = bw;
      hi *= 1.1;
    }
    return hi;
  };

  PidDesign pid;
  pid.tuned = true;
  const double z_target = oic[static_cast<std::size_t>(Subsystem::z)].bandwidth_rps;
  const double x_target = oic[static_cast<std::size_t>(Subsystem::x_theta)].bandwidth_rps;
  const double z_hi = upper(z_bandwidth);
  const double x_hi = upper(x_bandwidth);
  if (!(z_bandwidth(z_hi) >= z_target) || !(x_bandwidth(x_hi) >= x_target)) {
    throw std::runtime_error(
        "PID tuning: no stable PID of the tuning family reaches the OIC bandwidth (z target " +
        std::to_string(z_target) + " rad/s, x target " + std::to_string(x_target) + " rad/s)");
  }
  pid.z_pole_rps = solve_increasing(z_bandwidth, z_target, 1e-3, z_hi);
  pid.xy_pole_rps = solve_increasing(x_bandwidth, x_target, 1e-3, x_hi);
  pid.attitude_omega_rps = omega_a;
  pid.attitude_damping = zeta_a;
  pid.gains = gains_for(pid.z_pole_rps, pid.xy_pole_rps, omega_a, zeta_a);
  return pid;
}

ControlDesign design_controllers(const ControlConfig& config, double g) {
  if (!(g > 0.0) || !std::isfinite(g)) {
    throw std::invalid_argument("design_controllers: gravity must be positive and finite");
  }
  ControlDesign d;
  d.period_s = config.period_s;
  d.gravity = g;
  const double T = config.period_s;
  // Every subsystem is designed before a refusal is thrown, so that the error names all of
  // them (the paper_literal form fails in all four).
  std::string refusals;
  std::vector<Mode> refused_modes;
  std::optional<DareError::Kind> first_kind;
  for (const Subsystem s : kSubsystems) {
    const auto i = static_cast<std::size_t>(s);
    try {
      d.oic[i] = design_subsystem(s, config.form, config.weights_of(s), T, g);
      // Plain LQR: the same weights without the integrator's.
      SubsystemWeights plain = config.weights_of(s);
      plain.q.resize(static_cast<std::size_t>(state_count(s, Augmentation::none)));
      d.lqr[i] = design_subsystem(s, Augmentation::none, plain, T, g);
    } catch (const DareError& e) {
      refusals += (refusals.empty() ? "" : "\n") + std::string(e.what());
      refused_modes.insert(refused_modes.end(), e.modes().begin(), e.modes().end());
      if (!first_kind) {
        first_kind = e.kind();
      }
    }
  }
  if (first_kind) {
    throw DareError(*first_kind, refusals, std::move(refused_modes));
  }

  if (config.pid.tuning == PidTuningMode::match_oic_bandwidth) {
    d.pid = tune_pid_to_bandwidth(d.oic, T, g);
  } else {
    d.pid.gains = config.pid.gains;
  }
  for (const Subsystem s : {Subsystem::z, Subsystem::x_theta, Subsystem::y_phi}) {
    const auto i = static_cast<std::size_t>(s);
    const LinearModel model = augmented_model(s, Augmentation::position_integral, T, g);
    const Eigen::RowVectorXd k = pid_state_gain(s, d.pid.gains, g);
    const Eigen::MatrixXd a_cl = model.A - model.B * k;
    d.pid.closed_loop_eigenvalues[i] = sorted_eigenvalues(a_cl);
    d.pid.spectral_radius[i] = std::abs(d.pid.closed_loop_eigenvalues[i](0));
    d.pid.bandwidth_rps[i] = position_bandwidth(model, k, T);
    d.pid.peak_gain[i] = position_peak_gain(model, k, T);
    d.pid.margins[i] = input_margins(model.A, model.B, k, T);
  }

  // Integrator clamps: the steady state that holds a constant acceleration a has
  //   z:        u1 = -k_sigma sigma = a        ->  sigma = a / k_sigma
  //   x-theta:  theta = a / g, k_theta theta + k_sigma sigma = 0 -> sigma = k_theta a / (g k_sigma)
  constexpr double kInfinite = std::numeric_limits<double>::infinity();
  auto safe_ratio = [&](double num, double den) {
    return std::abs(den) > 0.0 ? std::abs(num / den) : kInfinite;
  };
  const auto& l = config.limits;
  if (config.form == Augmentation::position_integral) {
    const Eigen::RowVectorXd kz = d.oic_of(Subsystem::z).gain();
    const Eigen::RowVectorXd kx = d.oic_of(Subsystem::x_theta).gain();
    const Eigen::RowVectorXd ky = d.oic_of(Subsystem::y_phi).gain();
    const Eigen::RowVectorXd kpsi = d.oic_of(Subsystem::psi).gain();
    d.oic_sigma_limit[static_cast<std::size_t>(Subsystem::z)] =
        safe_ratio(l.integral_limit_z_mps2, kz(2));
    d.oic_sigma_limit[static_cast<std::size_t>(Subsystem::x_theta)] =
        safe_ratio(kx(2) * l.integral_limit_xy_mps2 / g, kx(4));
    d.oic_sigma_limit[static_cast<std::size_t>(Subsystem::y_phi)] =
        safe_ratio(ky(2) * l.integral_limit_xy_mps2 / g, ky(4));
    d.oic_sigma_limit[static_cast<std::size_t>(Subsystem::psi)] =
        safe_ratio(l.yaw_integral_limit_rps2, kpsi(2));
    d.yaw.k_angle = kpsi(0);
    d.yaw.k_rate = kpsi(1);
    d.yaw.k_integral = kpsi(2);
  }
  d.pid_sigma_limit[static_cast<std::size_t>(Subsystem::z)] =
      safe_ratio(l.integral_limit_z_mps2, d.pid.gains.z.ki);
  d.pid_sigma_limit[static_cast<std::size_t>(Subsystem::x_theta)] =
      safe_ratio(l.integral_limit_xy_mps2, d.pid.gains.x.ki);
  d.pid_sigma_limit[static_cast<std::size_t>(Subsystem::y_phi)] =
      safe_ratio(l.integral_limit_xy_mps2, d.pid.gains.y.ki);
  d.pid_sigma_limit[static_cast<std::size_t>(Subsystem::psi)] = kInfinite;
  d.yaw.period_s = T;
  d.yaw.integral_limit_rad_s = d.oic_sigma_limit[static_cast<std::size_t>(Subsystem::psi)];
  d.yaw.tau_limit_rps2 = l.yaw_tau_limit_rps2;
  d.yaw.psi_ref_rad = config.reference.yaw_rad;
  return d;
}

}  // namespace hoverlink::control
