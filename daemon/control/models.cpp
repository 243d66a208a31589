#include "control/models.hpp"

namespace hoverlink::control {

const char* to_string(Subsystem s) {
  switch (s) {
    case Subsystem::z:
      return "z";
    case Subsystem::x_theta:
      return "x_theta";
    case Subsystem::y_phi:
      return "y_phi";
    case Subsystem::psi:
      return "psi";
  }
  return "?";
}

const char* to_string(Augmentation a) {
  switch (a) {
    case Augmentation::none:
      return "none";
    case Augmentation::position_integral:
      return "position_integral";
    case Augmentation::paper_literal:
      return "paper_literal";
  }
  return "?";
}

LinearModel plant_model(Subsystem s, double period_s, double gravity) {
  const double T = period_s;  // the paper's names
  const double g = gravity;
  LinearModel m;
  if (s == Subsystem::z || s == Subsystem::psi) {
    m.A.resize(2, 2);
    m.A << 1.0, T,  //
        0.0, 1.0;
    m.B.resize(2, 1);
    m.B << 0.0, T;
    if (s == Subsystem::z) {
      m.states = {"e_z", "e_zdot"};
      m.input = "u1";
    } else {
      m.states = {"e_psi", "e_psidot"};
      m.input = "tau_psi";
    }
    return m;
  }
  // x-theta: m x'' = -u sin(theta) -> x'' = -g theta;  y-phi: y'' = +g phi.
  const double coupling = s == Subsystem::x_theta ? -g * T : g * T;
  m.A.resize(4, 4);
  m.A << 1.0, T, 0.0, 0.0,      //
      0.0, 1.0, coupling, 0.0,  //
      0.0, 0.0, 1.0, T,         //
      0.0, 0.0, 0.0, 1.0;
  m.B.resize(4, 1);
  m.B << 0.0, 0.0, 0.0, T;
  if (s == Subsystem::x_theta) {
    m.states = {"e_x", "e_xdot", "theta", "theta_dot"};
    m.input = "tau_theta";
  } else {
    m.states = {"e_y", "e_ydot", "phi", "phi_dot"};
    m.input = "tau_phi";
  }
  return m;
}

LinearModel augmented_model(Subsystem s, Augmentation form, double period_s, double gravity) {
  const double T = period_s;
  LinearModel plant = plant_model(s, period_s, gravity);
  if (form == Augmentation::none) {
    return plant;
  }
  const Eigen::Index n = plant.size();
  const Eigen::Index integrators = form == Augmentation::position_integral ? 1 : n;
  LinearModel m;
  m.A = Eigen::MatrixXd::Zero(n + integrators, n + integrators);
  m.A.topLeftCorner(n, n) = plant.A;
  m.A.bottomRightCorner(integrators, integrators).setIdentity();
  // C: the integrated outputs, times T.
  m.A.bottomLeftCorner(integrators, n) = T * Eigen::MatrixXd::Identity(integrators, n);
  m.B = Eigen::MatrixXd::Zero(n + integrators, 1);
  m.B.topRows(n) = plant.B;
  m.states = plant.states;
  m.input = plant.input;
  for (Eigen::Index i = 0; i < integrators; ++i) {
    // sigma of the position error e_* is "sigma_*"; the literal form's others "sigma_<state>".
    std::string name = plant.states[static_cast<std::size_t>(i)];
    if (name.rfind("e_", 0) == 0) {
      name = name.substr(2);
    }
    m.states.push_back("sigma_" + name);
  }
  return m;
}

Eigen::Index state_count(Subsystem s, Augmentation form) {
  const Eigen::Index n = (s == Subsystem::z || s == Subsystem::psi) ? 2 : 4;
  switch (form) {
    case Augmentation::none:
      return n;
    case Augmentation::position_integral:
      return n + 1;
    case Augmentation::paper_literal:
      return 2 * n;
  }
  return n;
}

}  // namespace hoverlink::control
