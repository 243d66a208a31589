// The vehicle plant: a 6-DOF rigid body with four lagged rotors, drag on the air-relative
// velocity, gravity and a compliant floor contact, integrated by fixed-step RK4.
//
// Pure: no clocks, threads or I/O. Inputs are four PWM pulse widths (us) and the air velocity
// (world frame), both held constant over a step (zero-order hold); step() advances the state by
// the fixed step. The equations are in daemon/sim/README.md.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "common/vehicle_params.hpp"
#include "sim/config.hpp"

namespace hoverlink::sim {

inline constexpr int kRotors = 4;
using PwmUs = std::array<double, kRotors>;

struct PlantState {
  double t_s = 0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();          // centre of gravity, world (z up)
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();        // world
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();  // q_WB: body -> world
  Eigen::Vector3d body_rate_rad_s = Eigen::Vector3d::Zero();     // omega in the body frame
  std::array<double, kRotors> rotor_speed_rad_s{};               // magnitudes, >= 0
  double charge_used_C = 0;                                      // battery charge drawn
};

// Quantities derived from a state and the held inputs (no integration).
struct PlantOutputs {
  std::array<double, kRotors> rotor_thrust_N{};
  double total_thrust_N = 0;
  Eigen::Vector3d drag_force_body_N = Eigen::Vector3d::Zero();
  Eigen::Vector3d contact_force_world_N = Eigen::Vector3d::Zero();
  Eigen::Vector3d moment_body_N_m = Eigen::Vector3d::Zero();  // all moments about the CG
  Eigen::Vector3d acceleration_world_m_s2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular_acceleration_body_rad_s2 = Eigen::Vector3d::Zero();
  // What an ideal accelerometer at the CG measures: (non-gravitational force) / m, body frame.
  Eigen::Vector3d specific_force_body_m_s2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d air_velocity_body_m_s = Eigen::Vector3d::Zero();  // v - wind, body frame
  double shaft_power_W = 0;                                         // sum of k_m w^3
  double battery_current_A = 0;
  double battery_voltage_V = 0;
  double state_of_charge = 1;
  int feet_in_contact = 0;
};

enum class ContactEventKind { kTouchdown, kLiftoff };

struct ContactEvent {
  ContactEventKind kind = ContactEventKind::kTouchdown;
  double t_s = 0;
  // CG velocity at the event: for a touchdown, at the start of the step in which the first foot
  // touched (the impact velocity); for a liftoff, when liftoff is declared.
  double vertical_speed_m_s = 0;  // negative: descending
  double horizontal_speed_m_s = 0;
};

class Plant {
 public:
  Plant(const VehicleParams& vehicle, const SimConfig& config);

  // Puts the vehicle at the configured initial state (resting on its feet when on_ground).
  void reset(const InitialConfig& initial);
  // Any state; rotor speeds too. Feet in contact get their friction anchors at their positions.
  void set_state(const PlantState& state);

  // Held until changed. A NaN or infinite width counts as "stopped".
  void set_pwm(const PwmUs& pwm_us);
  void set_wind(const Eigen::Vector3d& air_velocity_world_m_s) { wind_ = air_velocity_world_m_s; }

  // One RK4 step of step_s(); the quaternion is normalised afterwards.
  void step();

  [[nodiscard]] const PlantState& state() const { return state_; }
  [[nodiscard]] double time() const { return state_.t_s; }
  [[nodiscard]] double step_s() const { return dt_; }
  [[nodiscard]] std::uint64_t steps() const { return steps_; }
  [[nodiscard]] const PwmUs& pwm() const { return pwm_us_; }
  [[nodiscard]] const Eigen::Vector3d& wind() const { return wind_; }
  [[nodiscard]] const VehicleParams& vehicle() const { return vehicle_; }

  // Derived quantities at the current state with the held inputs.
  [[nodiscard]] PlantOutputs outputs() const;

  // Ground status and the touchdown / liftoff events since the last take_events().
  [[nodiscard]] bool on_ground() const { return on_ground_; }
  [[nodiscard]] const std::vector<ContactEvent>& events() const { return events_; }
  std::vector<ContactEvent> take_events();

  // Body-frame positions of the rotors (from shim/airframe.h) and the feet.
  [[nodiscard]] const std::array<Eigen::Vector3d, kRotors>& rotor_positions() const {
    return rotor_pos_;
  }
  [[nodiscard]] const std::array<Eigen::Vector3d, kRotors>& foot_positions() const {
    return foot_pos_;
  }
  [[nodiscard]] const std::array<double, kRotors>& rotor_spin() const { return spin_; }
  [[nodiscard]] const Eigen::Matrix3d& inertia() const { return inertia_; }
  // Total angular momentum (body + rotors) in the world frame, and the body's rotational
  // kinetic energy: conserved by the free, undamped, unpowered body.
  [[nodiscard]] Eigen::Vector3d angular_momentum_world() const;
  [[nodiscard]] double rotational_energy_J() const;

  using Vec = Eigen::Matrix<double, 18, 1>;

 private:
  void derivative(const Vec& x, Vec& dx, PlantOutputs* out) const;
  [[nodiscard]] Vec pack() const;
  void unpack(const Vec& x);
  void update_contacts_after_step();
  void check_contact_stability() const;

  VehicleParams vehicle_;
  GroundConfig ground_;
  BatteryConfig battery_cfg_;
  double dt_;

  Eigen::Matrix3d inertia_;
  Eigen::Matrix3d inertia_inv_;
  std::array<Eigen::Vector3d, kRotors> rotor_pos_;
  std::array<Eigen::Vector3d, kRotors> foot_pos_;
  std::array<double, kRotors> spin_{};
  double foot_k_ = 0;  // per-foot stiffness (N/m), normal and tangential
  double foot_c_ = 0;  // per-foot damping (N s/m)
  double battery_capacity_C_ = 0;
  double time_base_s_ = 0;  // time of the last reset / set_state
  double inv_tau_up_ = 0, inv_tau_down_ = 0, inv_mass_ = 0;

  PlantState state_;
  std::uint64_t steps_ = 0;
  PwmUs pwm_us_{};
  std::array<double, kRotors> target_speed_{};  // steady speeds of pwm_us_ (before battery sag)
  double max_foot_reach_ = 0;                   // no foot can touch while z_cg exceeds this
  Eigen::Vector3d wind_ = Eigen::Vector3d::Zero();

  // Friction anchors (world xy) of the feet; valid while the foot is in contact. During a step,
  // a foot that was clear uses its position at the start of the step.
  std::array<Eigen::Vector2d, kRotors> anchor_{};
  std::array<bool, kRotors> foot_contact_{};
  bool on_ground_ = false;
  bool clearing_ = false;  // all feet clear, liftoff not yet declared
  double clear_since_s_ = 0;
  Eigen::Vector3d pre_step_velocity_ = Eigen::Vector3d::Zero();
  std::vector<ContactEvent> events_;
};

}  // namespace hoverlink::sim
