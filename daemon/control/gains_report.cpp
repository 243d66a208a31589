#include "control/gains_report.hpp"

#include <cmath>
#include <complex>
#include <limits>

#include <fmt/format.h>

#include "common/config_reader.hpp"

namespace hoverlink::control {
namespace {

using nlohmann::json;

json matrix_json(const Eigen::MatrixXd& m) {
  json rows = json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    json row = json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) {
      row.push_back(m(i, j));
    }
    rows.push_back(row);
  }
  return rows;
}

json vector_json(const Eigen::RowVectorXd& v) {
  json out = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    out.push_back(v(i));
  }
  return out;
}

json number_or_null(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

json eigen_json(const Eigen::VectorXcd& eig, double T) {
  json out = json::array();
  for (Eigen::Index i = 0; i < eig.size(); ++i) {
    const PoleInfo p = pole_info(eig(i), T);
    out.push_back({{"re", eig(i).real()},
                   {"im", eig(i).imag()},
                   {"abs", p.modulus},
                   {"natural_frequency_rps", p.natural_frequency_rps},
                   {"damping", p.damping},
                   {"time_constant_s", number_or_null(p.time_constant_s)}});
  }
  return out;
}

std::string matrix_text(const Eigen::MatrixXd& m, const std::string& indent) {
  std::string text;
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    text += indent + "[";
    for (Eigen::Index j = 0; j < m.cols(); ++j) {
      text += fmt::format("{:>13.6g}", m(i, j));
    }
    text += " ]\n";
  }
  return text;
}

std::string eigen_text(const Eigen::VectorXcd& eig, double T, const std::string& indent) {
  std::string text;
  for (Eigen::Index i = 0; i < eig.size(); ++i) {
    const std::complex<double> z = eig(i);
    const PoleInfo p = pole_info(z, T);
    const std::string value = std::abs(z.imag()) < 1e-12
                                  ? fmt::format("{:.6f}", z.real())
                                  : fmt::format("{:.6f} {} {:.6f}i", z.real(),
                                                z.imag() < 0 ? '-' : '+', std::abs(z.imag()));
    text += indent +
            fmt::format("{:<28} |z| {:.6f}  w_n {:7.4f} rad/s  zeta {:5.3f}  tau {:8.3f} s\n",
                        value, p.modulus, p.natural_frequency_rps, p.damping, p.time_constant_s);
  }
  return text;
}

std::string names_text(const std::vector<std::string>& names) {
  std::string text;
  for (const auto& n : names) {
    text += (text.empty() ? "" : ", ") + n;
  }
  return text;
}

const char* tuning_name(PidTuningMode mode) {
  return mode == PidTuningMode::manual ? "manual" : "match_oic_bandwidth";
}

json margins_json(const LoopMargins& m) {
  return {{"crossover_rps", m.crossover_rps},
          {"phase_margin_deg", m.phase_margin_deg},
          {"delay_margin_s", m.delay_margin_s}};
}

std::string margins_text(const LoopMargins& m) {
  return fmt::format("phase margin {:.1f} deg at {:.3f} rad/s, delay margin {:.0f} ms",
                     m.phase_margin_deg, m.crossover_rps, m.delay_margin_s * 1000.0);
}

json pid_axis_json(const PidAxisGains& g) {
  return {{"kp", g.kp}, {"ki", g.ki}, {"kd", g.kd}};
}

}  // namespace

PoleInfo pole_info(std::complex<double> z, double period_s) {
  const double T = period_s;
  PoleInfo p;
  p.modulus = std::abs(z);
  if (p.modulus == 0.0) {
    p.natural_frequency_rps = std::numeric_limits<double>::infinity();
    p.damping = 1.0;
    p.time_constant_s = 0.0;
    return p;
  }
  const std::complex<double> s = std::log(z) / T;
  p.natural_frequency_rps = std::abs(s);
  p.damping = p.natural_frequency_rps > 0.0 ? -s.real() / p.natural_frequency_rps : 1.0;
  p.time_constant_s = s.real() < 0.0 ? -1.0 / s.real() : std::numeric_limits<double>::infinity();
  return p;
}

json gains_json(const ControlConfig& config, const ControlDesign& design,
                const VehicleLimits& vehicle) {
  const double T = design.period_s;
  json j;
  j["controller"] = to_string(config.controller);
  j["period_s"] = T;
  j["form"] = to_string(config.form);
  j["vehicle"] = {{"mass_kg", vehicle.mass_kg},
                  {"gravity_mps2", design.gravity},
                  {"min_thrust_n", vehicle.min_thrust_n},
                  {"max_thrust_n", vehicle.max_thrust_n},
                  {"hover_thrust_n", vehicle.mass_kg * design.gravity}};
  json oic = json::object();
  json lqr = json::object();
  for (const Subsystem s : kSubsystems) {
    const auto i = static_cast<std::size_t>(s);
    const SubsystemDesign& d = design.oic[i];
    oic[to_string(s)] = {
        {"states", d.model.states},
        {"input", d.model.input},
        {"A", matrix_json(d.model.A)},
        {"B", matrix_json(d.model.B)},
        {"Q", matrix_json(d.Q)},
        {"R", matrix_json(d.R)},
        {"K", vector_json(d.gain())},
        {"P", matrix_json(d.solution.P)},
        {"closed_loop_eigenvalues", eigen_json(d.solution.closed_loop_eigenvalues, T)},
        {"spectral_radius", d.solution.spectral_radius},
        {"relative_residual", d.solution.relative_residual},
        {"rcond", d.solution.rcond},
        {"bandwidth_rps", d.bandwidth_rps},
        {"peak_gain", d.peak_gain},
        {"input_margins", margins_json(d.margins)},
        {"integrator_limit", number_or_null(design.oic_sigma_limit[i])}};
    const SubsystemDesign& p = design.lqr[i];
    lqr[to_string(s)] = {
        {"states", p.model.states},
        {"Q", matrix_json(p.Q)},
        {"R", matrix_json(p.R)},
        {"K", vector_json(p.gain())},
        {"P", matrix_json(p.solution.P)},
        {"closed_loop_eigenvalues", eigen_json(p.solution.closed_loop_eigenvalues, T)},
        {"relative_residual", p.solution.relative_residual},
        {"bandwidth_rps", p.bandwidth_rps},
        {"peak_gain", p.peak_gain},
        {"input_margins", margins_json(p.margins)}};
  }
  j["oic"] = oic;
  j["lqr"] = lqr;
  const PidDesign& pid = design.pid;
  json pid_j = {{"tuning", tuning_name(config.pid.tuning)},
                {"gains",
                 {{"z", pid_axis_json(pid.gains.z)},
                  {"x", pid_axis_json(pid.gains.x)},
                  {"y", pid_axis_json(pid.gains.y)},
                  {"theta", pid_axis_json(pid.gains.theta)},
                  {"phi", pid_axis_json(pid.gains.phi)}}}};
  if (pid.tuned) {
    pid_j["z_pole_rps"] = pid.z_pole_rps;
    pid_j["xy_pole_rps"] = pid.xy_pole_rps;
    pid_j["attitude_omega_rps"] = pid.attitude_omega_rps;
    pid_j["attitude_damping"] = pid.attitude_damping;
  }
  for (const Subsystem s : {Subsystem::z, Subsystem::x_theta, Subsystem::y_phi}) {
    const auto i = static_cast<std::size_t>(s);
    pid_j["linear_model"][to_string(s)] = {
        {"equivalent_state_gain", vector_json(pid_state_gain(s, pid.gains, design.gravity))},
        {"closed_loop_eigenvalues", eigen_json(pid.closed_loop_eigenvalues[i], T)},
        {"spectral_radius", pid.spectral_radius[i]},
        {"bandwidth_rps", pid.bandwidth_rps[i]},
        {"peak_gain", pid.peak_gain[i]},
        {"input_margins", margins_json(pid.margins[i])},
        {"integrator_limit", number_or_null(design.pid_sigma_limit[i])}};
  }
  j["pid"] = pid_j;
  j["yaw_upload"] = {{"PSI_K_ANGLE", design.yaw.k_angle},
                     {"PSI_K_RATE", design.yaw.k_rate},
                     {"PSI_K_INTEGRAL", design.yaw.k_integral},
                     {"PSI_PERIOD_S", design.yaw.period_s},
                     {"PSI_INTEGRAL_LIMIT", number_or_null(design.yaw.integral_limit_rad_s)},
                     {"PSI_TAU_LIMIT", design.yaw.tau_limit_rps2},
                     {"PSI_REF", design.yaw.psi_ref_rad}};
  return j;
}

std::string gains_text(const ControlConfig& config, const ControlDesign& design,
                       const VehicleLimits& vehicle) {
  const double T = design.period_s;
  std::string t;
  t += fmt::format("hoverlink gains: controller {}, T = {} s, form {}\n",
                   to_string(config.controller), T, to_string(config.form));
  t += fmt::format("vehicle: m = {} kg, g = {} m/s^2, thrust {} .. {} N (hover {:.4f} N)\n",
                   vehicle.mass_kg, design.gravity, vehicle.min_thrust_n, vehicle.max_thrust_n,
                   vehicle.mass_kg * design.gravity);
  t += "DARE: P = A'PA - A'PB (R + B'PB)^-1 B'PA + Q,  K = (R + B'PB)^-1 B'PA,  u = -K xi\n";
  for (const Subsystem s : kSubsystems) {
    const auto i = static_cast<std::size_t>(s);
    const SubsystemDesign& d = design.oic[i];
    t += fmt::format("\n== OIC {} ==  xi = [{}], input {}{}\n", to_string(s),
                     names_text(d.model.states), d.model.input,
                     s == Subsystem::psi ? " (runs onboard; gains uploaded)" : "");
    t += "  A =\n" + matrix_text(d.model.A, "    ");
    t += "  B =\n" + matrix_text(d.model.B, "    ");
    t += "  Q =\n" + matrix_text(d.Q, "    ");
    t += "  R =\n" + matrix_text(d.R, "    ");
    t += "  K =\n" + matrix_text(d.solution.K, "    ");
    t += "  P =\n" + matrix_text(d.solution.P, "    ");
    t += "  closed-loop eigenvalues of A - B K:\n" +
         eigen_text(d.solution.closed_loop_eigenvalues, T, "    ");
    t += fmt::format(
        "  spectral radius {:.6f}, relative residual {:.2e}, rcond {:.2e}, "
        "position bandwidth {:.4f} rad/s (peak gain {:.3f}), integrator clamp {:.4g}\n",
        d.solution.spectral_radius, d.solution.relative_residual, d.solution.rcond, d.bandwidth_rps,
        d.peak_gain, design.oic_sigma_limit[i]);
    t += "  input loop: " + margins_text(d.margins) + "\n";
  }
  t += "\n== plain LQR (no integral action, same weights) ==\n";
  for (const Subsystem s : kSubsystems) {
    const SubsystemDesign& d = design.lqr[static_cast<std::size_t>(s)];
    t += fmt::format("  {:<8} K = [", to_string(s));
    for (Eigen::Index k = 0; k < d.gain().size(); ++k) {
      t += fmt::format(" {:.6g}", d.gain()(k));
    }
    t += fmt::format(" ]  spectral radius {:.6f}, bandwidth {:.4f} rad/s (peak gain {:.3f})\n",
                     d.solution.spectral_radius, d.bandwidth_rps, d.peak_gain);
    t += "      input loop: " + margins_text(d.margins) + "\n";
    t += eigen_text(d.solution.closed_loop_eigenvalues, T, "      ");
  }
  const PidDesign& pid = design.pid;
  t += fmt::format("\n== PID baseline (tuning {}) ==\n", tuning_name(config.pid.tuning));
  if (pid.tuned) {
    t += fmt::format(
        "  triple poles: z {:.4f} rad/s, x/y {:.4f} rad/s; attitude PD w_n {:.4f} rad/s, "
        "zeta {:.4f} (the OIC's attitude pair)\n",
        pid.z_pole_rps, pid.xy_pole_rps, pid.attitude_omega_rps, pid.attitude_damping);
  }
  auto axis = [&](const char* name, const PidAxisGains& g) {
    t += fmt::format("  {:<6} kp {:>10.5g}  ki {:>10.5g}  kd {:>10.5g}\n", name, g.kp, g.ki, g.kd);
  };
  axis("z", pid.gains.z);
  axis("x", pid.gains.x);
  axis("y", pid.gains.y);
  axis("theta", pid.gains.theta);
  axis("phi", pid.gains.phi);
  for (const Subsystem s : {Subsystem::z, Subsystem::x_theta, Subsystem::y_phi}) {
    const auto i = static_cast<std::size_t>(s);
    t += fmt::format(
        "  {} on the linear model: spectral radius {:.6f}, bandwidth {:.4f} rad/s "
        "(OIC {:.4f}), peak gain {:.3f} (OIC {:.3f}), integrator clamp {:.4g}\n",
        to_string(s), pid.spectral_radius[i], pid.bandwidth_rps[i], design.oic[i].bandwidth_rps,
        pid.peak_gain[i], design.oic[i].peak_gain, design.pid_sigma_limit[i]);
    t += "      input loop: " + margins_text(pid.margins[i]) +
         " (OIC: " + margins_text(design.oic[i].margins) + ")\n";
    t += eigen_text(pid.closed_loop_eigenvalues[i], T, "      ");
  }
  t += "\n== uploaded to the vehicle (yaw OIC, params page 0) ==\n";
  t += fmt::format("  PSI_K_ANGLE {:.6g}  PSI_K_RATE {:.6g}  PSI_K_INTEGRAL {:.6g}\n",
                   design.yaw.k_angle, design.yaw.k_rate, design.yaw.k_integral);
  t += fmt::format(
      "  PSI_PERIOD_S {}  PSI_INTEGRAL_LIMIT {:.6g} rad*s  PSI_TAU_LIMIT {} rad/s^2  "
      "PSI_REF {} rad\n",
      design.yaw.period_s, design.yaw.integral_limit_rad_s, design.yaw.tau_limit_rps2,
      design.yaw.psi_ref_rad);
  return t;
}

int run_gains_command(const std::string& config_path, bool json_output,
                      const VehicleLimits& vehicle, std::ostream& out, std::ostream& err) {
  try {
    const nlohmann::json document = ConfigReader::load_file(config_path);
    ControlConfig config = default_control_config();
    if (!document.is_object()) {
      throw ConfigError("", "the top level of '" + config_path + "' must be an object");
    }
    if (document.contains("control")) {
      ConfigReader section(document.at("control"), "/control");
      config = parse_control_config(section);
    }
    const ControlDesign design = design_controllers(config, vehicle.gravity);
    if (json_output) {
      out << gains_json(config, design, vehicle).dump(2) << "\n";
    } else {
      out << gains_text(config, design, vehicle);
    }
    return 0;
  } catch (const std::exception& e) {
    err << "hoverlink gains: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace hoverlink::control
