// The simulated vehicle as the ground station sees it from the outside: the world (plant, wind),
// the IMU feeding the real firmware shim (host HAL, virtual millisecond clock), the radio's
// calibration inputs, the battery, the motion-capture model and the serial + XBee link model,
// plus the run-level fault windows (mocap dropouts, link cuts). Pure: no sockets, threads or
// clocks; the batch runner and loopback mode both drive it.
//
// One plant step is two phases, so that the ground side can act at exact times in between:
//
//   sim.advance();                       // plant step to t; IMU, mocap and downlink up to t
//   for (auto& f : sim.mocap_delivered()) ...      // frames Motive sends in (t - dt, t]
//   for (auto& b : sim.downlink_delivered()) ...   // bytes the ground's UART gets in (t - dt, t]
//   sim.uplink_write(t_event, frame);    // what the ground writes, t_event in (t - dt, t]
//   sim.run_vehicle();                   // uplink bytes that reached the vehicle by t, shim poll,
//                                        // PWM to the plant, the shim's frames to the downlink
//
// The shim is polled once per plant step, its clock at the step's time rounded to the
// millisecond (one poll per millisecond with the default 1 ms step: the firmware loop spins).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "common/vehicle_params.hpp"
#include "hoverlink/shim/host_hal.h"
#include "sim/config.hpp"
#include "sim/link_model.hpp"
#include "sim/sensors.hpp"
#include "sim/world.hpp"

namespace hoverlink::sim {

// Faults of a run that the sensor and link models do not have: whole windows of time.
struct FaultWindows {
  // Motive delivers no frame whose exposure lies in a window (the frame counter advances).
  std::vector<TimeWindow> mocap_dropouts;
  // The radio link is cut: bytes that would reach the far side inside a window are lost.
  std::vector<TimeWindow> uplink_cuts;
  std::vector<TimeWindow> downlink_cuts;
};

struct VehicleSimStats {
  std::uint64_t steps = 0;
  std::uint64_t shim_polls = 0;
  std::uint64_t imu_samples = 0;
  std::uint64_t mocap_frames_delivered = 0;
  std::uint64_t mocap_frames_dropped_window = 0;  // by a dropout window
  std::uint64_t uplink_bytes_cut = 0;             // lost in a link-cut window
  std::uint64_t downlink_bytes_cut = 0;
  std::uint64_t uplink_bytes_to_vehicle = 0;
  std::uint64_t downlink_frames = 0;  // frames the shim wrote
  std::uint64_t downlink_bytes = 0;
};

// Energy figures integrated over the run at the plant rate (trapezoidal rule).
struct EnergyTotals {
  double shaft_energy_J = 0;       // integral of sum_i k_m Omega_i^3 (aerodynamic shaft power)
  double electrical_energy_J = 0;  // integral of shaft power / drive efficiency + avionics
  // The paper's metric: E(t) = m g (z - z_rest) + 1/2 m |v|^2 + 1/2 w^T J w (potential plus
  // kinetic energy of the vehicle, a function of the state only), and its time integral.
  double mechanical_energy_J = 0;  // E at the current time
  double mechanical_energy_integral_J_s = 0;
  double max_mechanical_energy_J = 0;
  double airborne_s = 0;  // time with no foot on the floor
};

class VehicleSim {
 public:
  VehicleSim(const VehicleParams& vehicle, const SimConfig& config, FaultWindows faults,
             const std::uint8_t key[HL_KEY_SIZE], std::uint32_t boot_id);
  VehicleSim(const VehicleSim&) = delete;
  VehicleSim& operator=(const VehicleSim&) = delete;

  // Phase 1: one plant step (the PWM of the last run_vehicle() held), the sensors sample,
  // mocap frames and downlink bytes delivered by the new time are collected.
  void advance();
  // What the ground side receives during the last advance(), in time order.
  [[nodiscard]] const std::vector<MocapSample>& mocap_delivered() const { return mocap_out_; }
  [[nodiscard]] const std::vector<TimedByte>& downlink_delivered() const { return down_out_; }
  // One write of the ground station's serial port at `t_s` (not before the last advance()'s
  // previous time, not after its new time).
  void uplink_write(double t_s, std::span<const std::uint8_t> bytes);
  // Phase 2: the vehicle reads the uplink bytes that reached it, runs one pass of the shim,
  // writes its pulses to the plant and its frames to the downlink.
  void run_vehicle();
  void step() {
    advance();
    run_vehicle();
  }

  [[nodiscard]] double time() const { return world_.time(); }
  [[nodiscard]] double step_s() const { return world_.step_s(); }
  [[nodiscard]] const World& world() const { return world_; }
  [[nodiscard]] World& world() { return world_; }
  [[nodiscard]] const hl_shim& shim() const { return *hl_host_shim(&host_); }
  [[nodiscard]] const hl_host_vehicle& host() const { return host_; }
  [[nodiscard]] const ImuModel& imu() const { return imu_; }
  [[nodiscard]] const MocapModel& mocap() const { return mocap_; }
  [[nodiscard]] const LinkModel& link() const { return link_; }
  [[nodiscard]] const VehicleSimStats& stats() const { return stats_; }
  [[nodiscard]] const EnergyTotals& energy() const { return energy_; }
  [[nodiscard]] const FaultWindows& faults() const { return faults_; }
  [[nodiscard]] const VehicleParams& vehicle() const { return vehicle_; }
  // Height of the centre of gravity when resting on the floor (the zero of the potential energy).
  [[nodiscard]] double rest_height_m() const { return rest_height_m_; }
  // The rigid-body pivot the mocap reports (no noise): p + R_WB o.
  [[nodiscard]] Eigen::Vector3d true_pivot_position() const;
  // Contact events of the plant since the last call.
  std::vector<ContactEvent> take_contact_events() { return world_.plant().take_events(); }
  // The next time something happens on the link (for a real-time driver).
  [[nodiscard]] double next_link_event_time() const;

 private:
  static bool inside(const std::vector<TimeWindow>& windows, double t);
  void integrate_energy();

  VehicleParams vehicle_;
  SimConfig config_;
  FaultWindows faults_;
  World world_;
  ImuModel imu_;
  MocapModel mocap_;
  RadioModel radio_;
  LinkModel link_;
  hl_host_vehicle host_{};

  std::vector<MocapSample> mocap_out_;
  std::vector<TimedByte> down_out_;
  std::vector<TimedByte> up_in_;
  std::vector<std::uint8_t> up_bytes_;
  std::uint8_t tx_[HL_HOST_TX_CAPACITY]{};
  std::uint64_t last_imu_index_ = UINT64_MAX;
  bool imu_waiting_ = true;  // a captured sample has not been handed to the shim yet
  std::uint64_t newest_imu_index_ = 0;
  std::uint16_t pwm_[HL_MOTOR_COUNT]{};
  bool pwm_set_ = false;
  double rest_height_m_ = 0;
  double shaft_power_prev_W_ = 0;
  double electrical_power_prev_W_ = 0;
  double mechanical_prev_J_ = 0;
  VehicleSimStats stats_;
  EnergyTotals energy_;
};

}  // namespace hoverlink::sim
