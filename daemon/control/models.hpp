// The paper's discrete (Euler, period T) linear subsystems, corrected as in
// ../shared/facts/control.md, and their augmentations with integral action.
//
//   z:    [e_z, e_zdot],                      u1 = z'' + g   (after the exact linearization)
//   psi:  [e_psi, e_psidot],                  tau_psi = psi''
//   x-theta: [e_x, e_xdot, theta, theta_dot], tau_theta = theta'',  e_xdot(k+1) = e_xdot - g T
//   theta y-phi:   [e_y, e_ydot, phi, phi_dot],     tau_phi = phi'',      e_ydot(k+1) = e_ydot + g
//   T phi
//
// position_integral (well posed): one integrator on the position error,
//   sigma(k+1) = sigma(k) + T e_1(k)            appended as the last state.
// paper_literal (as printed, not stabilizable): one integrator per state, C = T I,
//   sigma_i(k+1) = sigma_i(k) + T e_i(k)       appended after the states.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Dense>

namespace hoverlink::control {

enum class Subsystem { z, x_theta, y_phi, psi };
inline constexpr Subsystem kSubsystems[] = {Subsystem::z, Subsystem::x_theta, Subsystem::y_phi,
                                            Subsystem::psi};
[[nodiscard]] const char* to_string(Subsystem s);

enum class Augmentation { none, position_integral, paper_literal };
[[nodiscard]] const char* to_string(Augmentation a);

struct LinearModel {
  Eigen::MatrixXd A;
  Eigen::MatrixXd B;
  std::vector<std::string> states;
  std::string input;
  [[nodiscard]] Eigen::Index size() const { return A.rows(); }
};

// The subsystem without integral action.
[[nodiscard]] LinearModel plant_model(Subsystem s, double period_s, double gravity);
// The subsystem with integral action of the given form.
[[nodiscard]] LinearModel augmented_model(Subsystem s, Augmentation form, double period_s,
                                          double gravity);

// Number of states of a subsystem with an augmentation (for config array sizes).
[[nodiscard]] Eigen::Index state_count(Subsystem s, Augmentation form);

}  // namespace hoverlink::control
