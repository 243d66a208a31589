// Sensor models: the onboard IMU/AHRS, the motion-capture system and the radio's calibration
// inputs. Each produces timestamped samples from the plant's states; none has a clock of its own
// (times come from the states given to it), and all random draws come from seeded streams.
//
// Composition (phase 2): after every World::step(),
//   if (imu.due(world.time())) imu.capture(world.state(), world.outputs());
//   mocap.observe(world.previous_state(), world.state());
// then the shim's host HAL reads imu.latest(t), and the Motive emulator sends every
// mocap.pop(t) -- after converting the project-frame pose (z up) to Motive's axes with
// daemon/estimation/conventions.hpp (the seam: this file never produces Motive axes).
#pragma once

#include <cstdint>
#include <deque>
#include <limits>
#include <optional>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "common/vehicle_params.hpp"
#include "estimation/conventions.hpp"
#include "sim/config.hpp"
#include "sim/plant.hpp"
#include "sim/rng.hpp"

namespace hoverlink::sim {

// The paper's angles, as the onboard AHRS reports them (the one convention:
// estimation/conventions.hpp).
using estimation::PaperAngles;

// Pose between two plant states: cubic Hermite in position (from the velocities), slerp in
// attitude, linear in velocity and body rate. t is clamped to [a.t_s, b.t_s].
struct Pose {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d body_rate_rad_s = Eigen::Vector3d::Zero();
};
[[nodiscard]] Pose interpolate_pose(const PlantState& a, const PlantState& b, double t_s);

struct ImuSample {
  std::uint64_t index = 0;
  double t_s = 0;          // sample time
  double available_s = 0;  // when the shim can read it (t_s + latency)
  PaperAngles angles;      // AHRS attitude output
  Eigen::Vector3d angle_rates_rad_s = Eigen::Vector3d::Zero();  // phi', theta', psi'
  Eigen::Vector3d gyro_rad_s = Eigen::Vector3d::Zero();         // body rates p, q, r
  Eigen::Vector3d accel_m_s2 = Eigen::Vector3d::Zero();         // specific force, body frame
};

class ImuModel {
 public:
  ImuModel(const ImuConfig& config, std::uint64_t run_seed);

  [[nodiscard]] double period_s() const { return 1.0 / config_.rate_hz; }
  [[nodiscard]] double next_sample_time() const;
  // True when the next sample is due at or before t (to within a microsecond).
  [[nodiscard]] bool due(double t_s) const { return t_s + 1e-6 >= next_sample_time(); }
  // Takes the next sample from a state and its outputs. The sample is stamped with the state's
  // time: call it at the plant step where due() turned true (with a sample rate that divides the
  // plant rate, the stamps are the exact schedule).
  const ImuSample& capture(const PlantState& state, const PlantOutputs& outputs);
  // The newest sample available at time t, if any.
  [[nodiscard]] std::optional<ImuSample> latest(double t_s) const;

  // The true error states, for tests and logs.
  [[nodiscard]] const Eigen::Vector3d& gyro_bias() const { return gyro_bias_; }
  [[nodiscard]] const Eigen::Vector3d& accel_bias() const { return accel_bias_; }
  [[nodiscard]] const Eigen::Vector3d& angle_bias() const { return angle_bias_; }

 private:
  ImuConfig config_;
  Rng rng_;
  double walk_root_;     // sqrt(sample period): bias random walks
  double rate_root_;     // sqrt(rate): white noise sigma = density sqrt(f)
  double angle_bias_a_;  // Gauss-Markov angle bias: x' = a x + b n
  double angle_bias_b_;
  std::uint64_t next_index_ = 0;
  Eigen::Vector3d gyro_bias_;
  Eigen::Vector3d accel_bias_;
  Eigen::Vector3d angle_bias_;
  std::deque<ImuSample> queue_;  // awaiting availability, plus the newest available one
};

struct MocapSample {
  std::uint64_t frame = 0;  // counts every exposure, delivered or not
  double exposure_s = 0;    // camera mid-exposure time
  double delivery_s = 0;    // when the frame leaves Motive
  bool tracking_valid = true;
  // Rigid-body pivot pose in the project frame (z up). When tracking is invalid: the last valid
  // measured pose (zeros before the first), as a stale value for a client that ignores the flag.
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();  // q_WB
};

struct MocapStats {
  std::uint64_t exposures = 0;
  std::uint64_t dropped = 0;  // never delivered
  std::uint64_t invalid = 0;  // delivered with tracking_valid = false
};

class MocapModel {
 public:
  MocapModel(const MocapConfig& config, const VehicleParams& vehicle, std::uint64_t run_seed);

  [[nodiscard]] double next_exposure_time() const;
  // Captures every exposure whose mid-exposure time lies in [before.t_s, after.t_s), the pose
  // interpolated between the two states, and queues it for delivery.
  void observe(const PlantState& before, const PlantState& after);
  // The next frame delivered by time t, in delivery order.
  std::optional<MocapSample> pop(double t_s);
  [[nodiscard]] double next_delivery_time() const {
    return queue_.empty() ? std::numeric_limits<double>::infinity() : queue_.front().delivery_s;
  }
  [[nodiscard]] const MocapStats& stats() const { return stats_; }
  [[nodiscard]] const Eigen::Vector3d& pivot_offset_body_m() const { return pivot_; }

 private:
  bool occluded(double t);

  MocapConfig config_;
  Rng rng_;
  Eigen::Vector3d pivot_;
  std::uint64_t next_frame_ = 0;
  double random_occlusion_until_ = -1;
  bool have_valid_ = false;
  Eigen::Vector3d last_position_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond last_attitude_ = Eigen::Quaterniond::Identity();
  std::deque<MocapSample> queue_;
  MocapStats stats_;
};

// The radio's four calibration inputs (the paper's u_c, tau_phi_c, tau_theta_c, tau_psi_c):
// constant offsets set on the transmitter's trims, normalised to [-1, 1] in the HAL's channel
// order (HL_RADIO_THRUST, _ROLL, _PITCH, _YAW of hoverlink/shim/hal.h).
class RadioModel {
 public:
  explicit RadioModel(const RadioConfig& config) : inputs_(config.inputs) {}
  [[nodiscard]] const std::array<double, 4>& read(double /*t_s*/) const { return inputs_; }

 private:
  std::array<double, 4> inputs_;
};

}  // namespace hoverlink::sim
