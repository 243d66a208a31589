// The controller interface the daemon and the simulator both call once per period T:
//
//   ControlOutput out = controller->step(time_s, state, reference);
//
// step() is pure in the sense of the design rules: no clock, no I/O; its only memory is the
// integrators and the time of the previous step. Call reset() when the vehicle is armed
// (integrators to zero). The output is the COMMAND structure (protocol/ hl_command):
// collective thrust u (N) and the paper's normalised torques tau_phi, tau_theta (rad/s^2);
// the yaw loop runs onboard with the gains of ControlDesign::yaw.
//
// Frames: positions, velocities and references in W; the horizontal errors are rotated into
// the heading frame (yaw psi) before the x-theta and y-phi laws, so the paper's model holds at
// any yaw; the horizontal integrators are kept in W.
#pragma once

#include <array>
#include <memory>

#include <Eigen/Dense>

#include "control/config.hpp"
#include "control/design.hpp"
#include "control/thrust.hpp"
#include "estimation/conventions.hpp"
#include "estimation/estimator.hpp"

namespace hoverlink::control {

struct VehicleState {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();     // m, W
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();     // m/s, W
  estimation::PaperAngles angles;                         // rad
  Eigen::Vector3d angle_rates = Eigen::Vector3d::Zero();  // (phi', theta', psi'), rad/s
};

[[nodiscard]] VehicleState from_estimate(const estimation::StateEstimate& e);

struct Reference {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();      // m, W
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();      // m/s, W (feed-forward)
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  // m/s^2, W (feed-forward)
  double yaw = 0.0;                                        // rad (runs onboard)
};

struct Command {
  double thrust_n = 0.0;   // u
  double tau_phi = 0.0;    // phi'', rad/s^2
  double tau_theta = 0.0;  // theta'', rad/s^2
};

struct Diagnostics {
  bool input_invalid = false;  // NaN/inf in state or reference: min thrust, no torque
  double dt_s = 0.0;           // time integrated this step
  Eigen::Vector3d position_error = Eigen::Vector3d::Zero();  // x - x_ref, W
  Eigen::Vector3d velocity_error = Eigen::Vector3d::Zero();  // v - v_ref (v if no feed-forward), W
  Eigen::Vector3d integrators =
      Eigen::Vector3d::Zero();  // sigma_x, sigma_y, sigma_z (m*s), W, after this step
  double u1 = 0.0;              // commanded vertical acceleration (m/s^2)
  double theta_ref = 0.0;       // attitude targets: PID outer loops, OIC feed-forward
  double phi_ref = 0.0;
  double tau_phi_unclamped = 0.0;
  double tau_theta_unclamped = 0.0;
  ThrustResult thrust;  // the linearization's detail and saturation flags
  bool tau_phi_saturated = false;
  bool tau_theta_saturated = false;
  bool angle_ref_clamped = false;            // PID: theta_ref or phi_ref hit max_tilt
  std::array<bool, 3> integration_frozen{};  // x, y, z: conditional integration held it
  std::array<bool, 3> integrator_clamped{};  // x, y, z: at its limit
};

struct ControlOutput {
  Command command;
  Diagnostics diagnostics;
};

class Controller {
 public:
  virtual ~Controller() = default;
  virtual ControlOutput step(double time_s, const VehicleState& state,
                             const Reference& reference) = 0;
  // Integrators to zero and forget the previous step's time: call on arming.
  virtual void reset() = 0;
  [[nodiscard]] virtual ControllerKind kind() const = 0;
  [[nodiscard]] virtual Eigen::Vector3d integrators() const = 0;
};

// The controller of config.controller (or of `kind`), from a design made from the same config.
[[nodiscard]] std::unique_ptr<Controller> make_controller(const ControlConfig& config,
                                                          const ControlDesign& design,
                                                          const VehicleLimits& vehicle);
[[nodiscard]] std::unique_ptr<Controller> make_controller(ControllerKind kind,
                                                          const ControlConfig& config,
                                                          const ControlDesign& design,
                                                          const VehicleLimits& vehicle);

}  // namespace hoverlink::control
