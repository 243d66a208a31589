// Pose -> state estimator: position, velocity, paper angles and their rates, body rates, from
// mocap samples stamped with the camera mid-exposure time (100 to 360 Hz). Pure: no clock of
// its own; every time is an argument, in seconds on one clock (the daemon's steady_clock or
// the simulator's virtual clock; the NatNet layer maps Motive's exposure ticks onto it).
//
// Each sample goes through a front end that rejects and counts, by reason:
//   tracking_invalid  Motive's tracking-valid bit was clear
//   non_finite        NaN/inf time, position or quaternion, or a quaternion far from unit norm
//   duplicate         same timestamp as the last accepted sample
//   out_of_order      older than the last accepted sample (reordered or late frames)
//   position_jump     further than physically possible from the last accepted sample:
//                       |p - p_last| > v_max dt + margin, or (velocity known)
//                       |p - (p_last + v dt)| > a_max dt^2 / 2 + margin
//   attitude_jump     the same for the attitude (rotation angle and paper-angle residuals)
// A real relocation (the rigid body really is elsewhere, e.g. after Motive re-acquired it)
// shows as a run of jumped samples that agree with one another: the sample that makes the run
// `relocation_samples` long is accepted and the filter restarts on the run (counted as a
// relocation; the run's earlier samples stay counted as jumps). A gap longer
// than `reinit_gap_s` restarts the filter on the next plausible sample.
// Then each of the six channels (x, y, z, phi, theta, psi) runs an AxisFilter: a
// constant-acceleration Kalman filter, or a plain finite difference for comparison.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "estimation/axis_filter.hpp"
#include "estimation/config.hpp"
#include "estimation/conventions.hpp"

namespace hoverlink::estimation {

// One rigid-body sample, already in the project frame (see motive_*_to_world and
// PoseSample::from_motive).
struct PoseSample {
  double time_s = 0.0;  // camera mid-exposure time
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // R_WB
  bool tracking_valid = true;

  // A Motive sample (Motive axes, Motive quaternion) mapped into the project frame.
  static PoseSample from_motive(MotiveUpAxis up, double time_s, const Eigen::Vector3d& p_motive,
                                const Eigen::Quaterniond& q_motive, bool tracking_valid);
};

enum class Rejection : std::uint8_t {
  none = 0,
  tracking_invalid,
  non_finite,
  duplicate,
  out_of_order,
  position_jump,
  attitude_jump,
};
inline constexpr std::size_t kRejectionCount = 7;
[[nodiscard]] const char* to_string(Rejection reason);

struct PushResult {
  bool accepted = false;
  Rejection reason = Rejection::none;
  bool initialised = false;  // this sample started the filter (first sample or after a gap)
  bool relocated = false;    // this sample completed a relocation
};

struct EstimatorHealth {
  bool initialised = false;
  bool fresh = false;         // initialised and sample_age_s <= max_sample_age_s
  double sample_age_s = 0.0;  // now - time of the last accepted sample
  double last_sample_time_s = 0.0;
  double rate_hz = 0.0;          // accepted samples per second (running mean, gaps included)
  double nominal_rate_hz = 0.0;  // the stream's own rate (running mean of regular intervals)
  std::uint64_t accepted = 0;
  std::array<std::uint64_t, kRejectionCount> rejected{};  // indexed by Rejection
  std::uint64_t dropped = 0;  // frames missing from gaps, estimated from nominal_rate_hz
  std::uint64_t relocations = 0;
  std::uint64_t reinitialisations = 0;  // restarts after a gap longer than reinit_gap_s
  bool relocating = false;              // a run of consistent jumped samples is being collected

  [[nodiscard]] std::uint64_t count(Rejection reason) const {
    return rejected[static_cast<std::size_t>(reason)];
  }
  [[nodiscard]] std::uint64_t rejected_total() const;
};

struct StateEstimate {
  double time_s = 0.0;         // the time this estimate refers to
  double sample_time_s = 0.0;  // time of the last accepted sample
  bool initialised = false;
  bool fresh = false;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();      // m, W
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();      // m/s, W
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  // m/s^2, W (0 for finite_difference)
  PaperAngles angles;                                      // rad, psi wrapped to (-pi, pi]
  Eigen::Vector3d angle_rates = Eigen::Vector3d::Zero();   // (phi', theta', psi'), rad/s
  Eigen::Vector3d body_rates = Eigen::Vector3d::Zero();    // (p, q, r), rad/s, exact W map
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // R_WB

  [[nodiscard]] bool valid() const { return initialised && fresh; }
};

class Estimator {
 public:
  explicit Estimator(const EstimatorConfig& config);

  PushResult push(const PoseSample& sample);
  // The state at `now` (extrapolated from the last accepted sample if predict_to_now, by at
  // most max_prediction_s). Before the first sample: initialised = false and zeros.
  [[nodiscard]] StateEstimate estimate(double now_s) const;
  [[nodiscard]] EstimatorHealth health(double now_s) const;
  [[nodiscard]] const EstimatorConfig& config() const { return config_; }
  // Forgets the state (counters are kept).
  void reset();

 private:
  struct Candidate {
    int count = 0;
    double first_time = 0.0;
    Eigen::Vector3d first_position = Eigen::Vector3d::Zero();
    Eigen::Vector3d first_angles = Eigen::Vector3d::Zero();
    PoseSample last;
    Eigen::Vector3d last_angles = Eigen::Vector3d::Zero();
  };

  [[nodiscard]] Rejection gate(const PoseSample& s, const Eigen::Vector3d& angles, double dt) const;
  [[nodiscard]] bool consistent(const PoseSample& from, const PoseSample& to) const;
  void start(const PoseSample& s, const Eigen::Vector3d& angles, const Eigen::Vector3d& velocity,
             const Eigen::Vector3d& angle_rates);
  void note_interval(double dt);
  PushResult reject(Rejection reason);

  EstimatorConfig config_;
  std::array<AxisFilter, 6> filters_;
  bool initialised_ = false;
  PoseSample last_;  // last accepted sample
  std::optional<Candidate> candidate_;
  double mean_interval_ = 0.0;     // running mean of accepted intervals (gaps included)
  double nominal_interval_ = 0.0;  // running mean of regular intervals
  EstimatorHealth counters_;
};

}  // namespace hoverlink::estimation
