// Batch mode: loopback minus the sockets. The simulated vehicle (sim/vehicle_sim.hpp: plant,
// wind, IMU, the real firmware shim on its host HAL, battery, link model) and the ground
// station's own pure code (ground::GroundCore, link::GroundLink) on one virtual clock, joined by
// the same protocol bytes and the same NatNet bytes as in the lab:
//
//   mocap model --FrameBuilder (Motive axes, NatNet version)--> bytes --scan_frame,
//     for_each_rigid_body, map_exposure_time--> PoseSample::from_motive --> GroundCore::on_pose
//     / step / step_overdue --COMMAND--> GroundLink::send_command --> link model uplink --> shim
//   shim --> link model downlink --> GroundLink::on_bytes;  GroundLink::poll every 10 ms
//
// Ground events (mocap deliveries, downlink bytes, the 10 ms timer, operator actions) are run
// at their exact times, in time order, between the plant steps. The scenario's operator actions
// (arm, takeoff, goto, land, kill, disarm) go through GroundCore like an operator's. The run
// writes the daemon's flight-log format (common/flight_log.hpp): GroundCore::log_columns()
// followed by the simulator-truth columns of sim_log_columns(), with a JSON sidecar (scenario,
// effective configuration, seed, gains, version, summary).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/flight_log.hpp"
#include "ground/ground_core.hpp"
#include "link/ground_link.hpp"
#include "sim/mocap_bridge.hpp"
#include "sim/scenario.hpp"
#include "sim/vehicle_sim.hpp"

namespace hoverlink::sim {

// The simulator-truth columns appended to GroundCore::log_columns(): name and meaning.
struct ColumnDoc {
  const char* name;
  const char* meaning;
};
[[nodiscard]] const std::vector<ColumnDoc>& sim_log_columns();
// GroundCore::log_columns() + the names of sim_log_columns().
[[nodiscard]] std::vector<std::string> batch_log_columns();

// Position-error statistics (true rigid-body pivot minus the reference), per axis.
struct ErrorStats {
  std::uint64_t samples = 0;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Vector3d sum_sq = Eigen::Vector3d::Zero();
  Eigen::Vector3d max_abs = Eigen::Vector3d::Zero();
  double max_norm = 0.0;
  void add(const Eigen::Vector3d& e);
  [[nodiscard]] Eigen::Vector3d mean() const;
  [[nodiscard]] Eigen::Vector3d rms() const;
  [[nodiscard]] double rms_norm() const;
  [[nodiscard]] nlohmann::json to_json() const;
};

struct ControlEffort {
  std::uint64_t steps = 0;  // control steps that ran the controller
  double sum_u2_T = 0.0;    // sum of u_k^2 T (N^2 s)
  double sum_du2_T = 0.0;   // sum of (u_k - m g)^2 T (N^2 s)
  double sum_tau2_T = 0.0;  // sum of (tau_phi^2 + tau_theta^2) T (rad^2/s^3)
};

struct BatchEvent {
  double t_s = 0.0;
  std::string what;
};

struct BatchResult {
  nlohmann::json summary;
  std::vector<BatchEvent> events;
  std::vector<ErrorStats> window_stats;  // one per scenario window, in order
  double wall_time_s = 0.0;
  std::string csv_path;  // empty if no log was written
};

class BatchRunner {
 public:
  explicit BatchRunner(BatchSetup setup);
  ~BatchRunner();
  BatchRunner(const BatchRunner&) = delete;
  BatchRunner& operator=(const BatchRunner&) = delete;

  // Runs the scenario to its end; writes the log to `csv_path` (and its sidecar) if not empty.
  BatchResult run(const std::string& csv_path = {});

  // Stepwise use (tests): one plant step with the ground events inside it.
  void step();
  [[nodiscard]] double time() const { return vehicle_.time(); }
  [[nodiscard]] const VehicleSim& vehicle() const { return vehicle_; }
  [[nodiscard]] const ground::GroundCore& core() const { return core_; }
  [[nodiscard]] const link::GroundLink& ground_link() const { return link_; }
  [[nodiscard]] const MocapBridge& mocap_bridge() const { return bridge_; }
  [[nodiscard]] const BatchSetup& setup() const { return setup_; }
  [[nodiscard]] const std::vector<BatchEvent>& events() const { return events_; }
  // The summary so far (also what run() returns).
  [[nodiscard]] nlohmann::json summary() const;
  // The sidecar header (everything but the summary).
  [[nodiscard]] nlohmann::json sidecar() const;

 private:
  void on_mocap(const MocapSample& frame);
  void on_downlink(std::span<const std::uint8_t> bytes, double t_s);
  void on_timer(double t_s);
  void control_step(double t_s);
  void run_operator(double t_s);
  [[nodiscard]] bool condition_holds(Condition c, double t_s);
  void perform(const Action& action, double t_s);
  void record(double t_s, std::string what);
  void drain_core_events(double t_s);
  void write_row(double t_s, const ground::StepResult& result);
  void note_vehicle_changes();

  BatchSetup setup_;
  std::mt19937 nonce_rng_;
  VehicleSim vehicle_;
  ground::GroundCore core_;
  link::GroundLink link_;
  MocapBridge bridge_;
  link::FrameSink sink_;
  double now_s_ = 0.0;  // the ground event being handled
  double next_timer_s_ = 0.0;
  double timer_period_s_ = 0.01;
  std::vector<std::uint8_t> down_chunk_;

  // operator script
  std::size_t next_action_ = 0;
  double condition_since_s_ = -1.0;

  // log and metrics
  std::unique_ptr<FlightLog> log_;
  std::vector<double> row_;
  std::size_t col_mode_ = 0, col_phase_ = 0, col_xref_ = 0, col_ran_ = 0;
  std::vector<std::pair<control::FlightPhase, ErrorStats>> phase_stats_;
  std::vector<ErrorStats> window_stats_;
  ControlEffort effort_;
  std::vector<BatchEvent> events_;
  std::uint8_t last_shim_state_ = 0;
  std::uint8_t last_shim_reason_ = 0;
  bool flew_ = false;
  double max_height_m_ = 0.0;
  double max_tilt_rad_ = 0.0;
  std::vector<ContactEvent> contacts_;
  std::uint64_t control_steps_ = 0;
};

// Runs a whole scenario (make_batch_setup + BatchRunner::run) and returns the result; writes
// <out_dir>/<scenario>-<controller>-seed<N>.csv (+ .json) when out_dir is not empty.
BatchResult run_batch(const std::string& config_dir, const std::string& scenario_path,
                      const RunOverrides& overrides, const std::string& out_dir);

// The file stem a run writes: <scenario>-<controller>[-<filter>]-seed<N>.
[[nodiscard]] std::string batch_log_stem(const BatchSetup& setup);

// A few lines for a terminal.
[[nodiscard]] std::string format_summary(const nlohmann::json& summary);

}  // namespace hoverlink::sim
