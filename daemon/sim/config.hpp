// The "sim" configuration section: integrator, initial state, ground contact, wind and
// turbulence, sensors, radio calibration inputs, battery and the serial/XBee link model.
// The defaults below are the documented defaults (daemon/sim/README.md); config/sim.json states
// every key for the paper's crosswind scenario. The vehicle itself is the "vehicle" section
// (common/vehicle_params.hpp). SI units inside; config keys carry their unit in their name, and
// angles are given in degrees in the file (converted on reading).
#pragma once

#include <array>
#include <cstdint>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "common/config_reader.hpp"

namespace hoverlink::sim {

inline constexpr double kDegToRad = std::numbers::pi / 180.0;

struct TimeWindow {
  double start_s = 0;
  double end_s = 0;
  [[nodiscard]] bool contains(double t) const { return t >= start_s && t < end_s; }
};

struct InitialConfig {
  // Centre of gravity. With on_ground, z is ignored and the vehicle starts resting on its feet.
  std::array<double, 3> position_m{0, 0, 0};
  bool on_ground = true;
  double yaw_rad = 0;
};

struct GroundConfig {
  bool enabled = true;
  // Vertical natural frequency and damping ratio of the vehicle on its four feet; per-foot
  // stiffness and damping follow from the vehicle mass. The same values act tangentially.
  // Slightly overdamped by default: an underdamped linear contact "bounces" because its damper
  // would have to pull on the way up, which a floor cannot do.
  double natural_frequency_hz = 25.0;
  double damping_ratio = 1.5;
  double friction_coefficient = 0.8;  // Coulomb, static = kinetic
  double liftoff_debounce_s = 0.02;   // all feet clear this long before "liftoff" is declared
  bool ground_effect = false;         // Cheeseman-Bennett thrust gain near the floor
};

struct CrosswindConfig {
  bool enabled = true;
  double speed_m_s = 4.3;       // the paper's fan
  TimeWindow window{50, 150};   // the paper: from 50 s to 150 s
  double blows_toward_rad = 0;  // direction the air moves, from +x toward +y (0: toward +x)
  double ramp_s = 0;            // linear ramp at both ends of the window (fan spin-up/down)
};

enum class TurbulenceModel {
  kNone,
  // Dryden spectra with sigma_i = intensity_i * |mean wind| and configured scale lengths.
  kRelative,
  // Dryden spectra with the MIL-F-8785C low-altitude intensities and scale lengths computed from
  // W20 and a reference altitude.
  kMilF8785C,
};

struct TurbulenceConfig {
  TurbulenceModel model = TurbulenceModel::kRelative;
  std::array<double, 3> intensity{0.1, 0.1, 0.1};       // relative model: u, v, w
  std::array<double, 3> scale_length_m{0.5, 0.5, 0.5};  // relative model: L_u, L_v, L_w
  double altitude_m = 3.048;        // MIL model reference altitude (clamped to 10..1000 ft)
  std::optional<double> w20_m_s;    // MIL model: wind at 20 ft; absent: the mean wind speed
  double airspeed_floor_m_s = 0.5;  // Taylor's frozen-field speed never below this
  // The filters are stepped (exactly) at this rate and held in between: the turbulence
  // bandwidth V/L is a few Hz, so the plant rate would only cost time.
  double update_rate_hz = 200;
};

struct WindConfig {
  std::array<double, 3> steady_m_s{0, 0, 0};  // always-on mean wind (air velocity, world frame)
  CrosswindConfig crosswind;
  TurbulenceConfig turbulence;
};

// IMU: the MicroStrain 3DM-GX3-25 class AHRS of the paper's vehicle.
struct ImuConfig {
  double rate_hz = 200;
  double latency_s = 0.0;  // from sample time to availability to the shim
  // Rate gyro: white noise density, bias random walk, initial bias (1 sigma per axis).
  double gyro_noise_density_rad_s_rthz = 5.24e-4;  // 0.03 deg/s/sqrt(Hz)
  double gyro_bias_random_walk_rad_s_rts = 1.0e-5;
  double gyro_bias_initial_rad_s = 8.7e-4;  // 0.05 deg/s
  // Accelerometer (specific force).
  double accel_noise_density_m_s2_rthz = 7.85e-4;  // 80 ug/sqrt(Hz)
  double accel_bias_random_walk_m_s2_rts = 1.0e-4;
  double accel_bias_initial_m_s2 = 0.01;
  // Attitude output (phi, theta, psi): white noise per sample and a slowly wandering bias
  // (first-order Gauss-Markov with this sigma and time constant).
  std::array<double, 3> angle_noise_rad{0.05 * kDegToRad, 0.05 * kDegToRad, 0.1 * kDegToRad};
  std::array<double, 3> angle_bias_sigma_rad{0.25 * kDegToRad, 0.25 * kDegToRad, 1.0 * kDegToRad};
  double angle_bias_time_constant_s = 30.0;
};

struct MocapConfig {
  double rate_hz = 100;
  double phase_s = 0.0;                            // first mid-exposure time
  double latency_s = 0.006;                        // mid-exposure to delivery
  double latency_jitter_s = 0.0005;                // uniform on [0, jitter)
  double position_noise_m = 0.0005;                // 1 sigma per axis
  double orientation_noise_rad = 0.2 * kDegToRad;  // 1 sigma per axis (small rotation)
  double dropout_probability = 0.0;                // frame not delivered at all
  std::vector<TimeWindow> occlusions;              // tracking-invalid windows
  double random_occlusion_rate_hz = 0.0;           // random tracking-invalid episodes ...
  double random_occlusion_mean_s = 0.2;            // ... with exponential durations of this mean
  // Rigid-body pivot in the body frame relative to the centre of gravity. Absent: on the floor
  // plane under the centre of gravity, (0, 0, -cg_height), so that z = 0 on the ground.
  std::optional<std::array<double, 3>> pivot_offset_body_m;
};

// The four calibration inputs of the Futaba radio (the paper's u_c, tau_phi_c, tau_theta_c,
// tau_psi_c) as the receiver delivers them: normalised to [-1, 1], in the shim HAL's channel
// order (thrust, roll, pitch, yaw); constant offsets (trims). The shim scales them to N and
// rad/s^2 with its RADIO_SCALE_* parameters.
struct RadioConfig {
  std::array<double, 4> inputs{0, 0, 0, 0};
};

struct BatteryConfig {
  bool enabled = true;
  // When true, rotor speed scales with terminal voltage / nominal voltage (a real ESC without
  // voltage compensation); when false, the PWM -> speed map holds at any charge.
  bool sag_affects_motors = false;
  double initial_state_of_charge = 1.0;
};

enum class Parity { kNone, kEven, kOdd };

// Faults injected on one direction of the link.
struct LinkFaults {
  double write_loss_probability = 0;  // a whole write() call lost (one frame per write)
  double bit_flip_probability = 0;    // per delivered byte: one random bit flipped
  double insert_probability = 0;      // per delivered byte: a random byte inserted after it
  double delete_probability = 0;      // per delivered byte: the byte lost
};

// XBee Pro S1 (802.15.4) in transparent mode.
struct XbeeConfig {
  int ro_chars = 3;                      // packetization timeout, in character times of silence
  int max_packet_bytes = 100;            // RF payload per packet
  int input_buffer_bytes = 202;          // DIN buffer: overflow drops bytes (counted)
  int output_buffer_bytes = 202;         // DOUT buffer on the receiving module
  double processing_latency_s = 0.0005;  // module firmware, serial -> RF start
  double rf_bit_rate = 250000;
  int rf_overhead_bytes = 17;  // PHY (6) + MAC header and FCS (11, 16-bit addresses)
  double cca_s = 128e-6;       // clear channel assessment (8 symbols)
  double ack_s = 544e-6;       // turnaround (12 symbols) + ACK frame (11 bytes)
  double ack_wait_s = 864e-6;  // macAckWaitDuration (54 symbols) on a lost attempt
  double backoff_slot_s = 320e-6;
  int mac_retries = 3;
  double attempt_loss_probability = 0;  // per RF attempt; a packet is lost after 1 + retries
};

struct LinkConfig {
  double baud = 38400;
  int data_bits = 8;
  Parity parity = Parity::kNone;
  double stop_bits = 1;
  XbeeConfig xbee;
  LinkFaults uplink;    // ground station -> vehicle
  LinkFaults downlink;  // vehicle -> ground station
  [[nodiscard]] double bits_per_char() const {
    return 1.0 + data_bits + (parity == Parity::kNone ? 0.0 : 1.0) + stop_bits;
  }
  [[nodiscard]] double char_time_s() const { return bits_per_char() / baud; }
};

struct SimConfig {
  std::uint64_t seed = 1;
  double step_s = 0.001;  // fixed RK4 step
  InitialConfig initial;
  GroundConfig ground;
  WindConfig wind;
  ImuConfig imu;
  MocapConfig mocap;
  RadioConfig radio;
  BatteryConfig battery;
  LinkConfig link;
};

// Parses the "sim" object; every key optional (defaults above), validated, unknown keys rejected.
[[nodiscard]] SimConfig parse_sim_config(ConfigReader& section);
[[nodiscard]] LinkConfig parse_link_config(ConfigReader& section);
// Reads a file whose top-level object has a "sim" key (e.g. config/sim.json).
[[nodiscard]] SimConfig load_sim_config(const std::string& file_path);

}  // namespace hoverlink::sim
