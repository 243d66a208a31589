#include "sim/vehicle_sim.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace hoverlink::sim {

VehicleSim::VehicleSim(const VehicleParams& vehicle, const SimConfig& config, FaultWindows faults,
                       const std::uint8_t key[HL_KEY_SIZE], std::uint32_t boot_id)
    : vehicle_(vehicle),
      config_(config),
      faults_(std::move(faults)),
      world_(vehicle, config),
      imu_(config.imu, config.seed),
      mocap_(config.mocap, vehicle, config.seed),
      radio_(config.radio),
      link_(config.link, config.seed) {
  hl_host_init(&host_, key, boot_id, static_cast<std::uint32_t>(std::llround(time() * 1e3)));
  const auto& radio = radio_.read(time());
  const float r[HL_RADIO_CHANNELS] = {static_cast<float>(radio[0]), static_cast<float>(radio[1]),
                                      static_cast<float>(radio[2]), static_cast<float>(radio[3])};
  hl_host_set_radio(&host_, r);
  const PlantOutputs out = world_.outputs();
  hl_host_set_battery(&host_, static_cast<float>(out.battery_voltage_V));
  rest_height_m_ = world_.state().position_m.z();
  newest_imu_index_ = imu_.capture(world_.state(), out).index;  // the sample at t = 0
  ++stats_.imu_samples;
  mocap_out_.reserve(8);
  down_out_.reserve(64);
  up_in_.reserve(64);
  up_bytes_.reserve(64);
  const auto& bat = vehicle_.battery;
  shaft_power_prev_W_ = out.shaft_power_W;
  electrical_power_prev_W_ = out.shaft_power_W / bat.drive_efficiency + bat.avionics_power_W;
}

bool VehicleSim::inside(const std::vector<TimeWindow>& windows, double t) {
  for (const auto& w : windows) {
    if (w.contains(t)) {
      return true;
    }
  }
  return false;
}

Eigen::Vector3d VehicleSim::true_pivot_position() const {
  const auto& s = world_.state();
  return s.position_m + s.attitude * mocap_.pivot_offset_body_m();
}

double VehicleSim::next_link_event_time() const {
  return std::min(link_.uplink().next_event_time(), link_.downlink().next_event_time());
}

void VehicleSim::integrate_energy() {
  const double dt = world_.step_s();
  const auto& s = world_.state();
  const double km = vehicle_.rotor.torque_coefficient_N_m_s2;
  double shaft = 0.0;
  for (const double w : s.rotor_speed_rad_s) {
    shaft += km * w * w * w;
  }
  const auto& bat = vehicle_.battery;
  const double electrical = shaft / bat.drive_efficiency + bat.avionics_power_W;
  energy_.shaft_energy_J += 0.5 * (shaft + shaft_power_prev_W_) * dt;
  energy_.electrical_energy_J += 0.5 * (electrical + electrical_power_prev_W_) * dt;
  shaft_power_prev_W_ = shaft;
  electrical_power_prev_W_ = electrical;

  const auto& in = world_.plant().inertia();
  const Eigen::Vector3d& w = s.body_rate_rad_s;
  const double mech =
      vehicle_.mass_kg * vehicle_.gravity_m_s2 * (s.position_m.z() - rest_height_m_) +
      0.5 * vehicle_.mass_kg * s.velocity_m_s.squaredNorm() + 0.5 * w.dot(in * w);
  energy_.mechanical_energy_J = mech;
  energy_.mechanical_energy_integral_J_s += 0.5 * (mech + mechanical_prev_J_) * dt;
  energy_.max_mechanical_energy_J = std::max(energy_.max_mechanical_energy_J, mech);
  mechanical_prev_J_ = mech;
  if (!world_.plant().on_ground()) {
    energy_.airborne_s += dt;
  }
}

void VehicleSim::advance() {
  mocap_out_.clear();
  down_out_.clear();
  world_.step();
  ++stats_.steps;
  const double t = world_.time();
  integrate_energy();
  if (imu_.due(t)) {
    const PlantOutputs out = world_.outputs();
    newest_imu_index_ = imu_.capture(world_.state(), out).index;
    imu_waiting_ = true;
    hl_host_set_battery(&host_, static_cast<float>(out.battery_voltage_V));
    ++stats_.imu_samples;
  }
  mocap_.observe(world_.previous_state(), world_.state());
  while (auto frame = mocap_.pop(t)) {
    if (inside(faults_.mocap_dropouts, frame->exposure_s)) {
      ++stats_.mocap_frames_dropped_window;
      continue;
    }
    ++stats_.mocap_frames_delivered;
    mocap_out_.push_back(*frame);
  }
  const std::size_t before = down_out_.size();
  link_.downlink().advance_to(t, down_out_);
  if (!faults_.downlink_cuts.empty()) {
    auto keep =
        std::remove_if(down_out_.begin() + static_cast<std::ptrdiff_t>(before), down_out_.end(),
                       [&](const TimedByte& b) { return inside(faults_.downlink_cuts, b.t_s); });
    stats_.downlink_bytes_cut += static_cast<std::uint64_t>(down_out_.end() - keep);
    down_out_.erase(keep, down_out_.end());
  }
}

void VehicleSim::uplink_write(double t_s, std::span<const std::uint8_t> bytes) {
  link_.uplink().write(t_s, bytes);
}

void VehicleSim::run_vehicle() {
  const double t = world_.time();
  // Serial in: what reached the vehicle's UART by now.
  up_in_.clear();
  link_.uplink().advance_to(t, up_in_);
  if (!up_in_.empty()) {
    up_bytes_.clear();
    for (const auto& b : up_in_) {
      if (!faults_.uplink_cuts.empty() && inside(faults_.uplink_cuts, b.t_s)) {
        ++stats_.uplink_bytes_cut;
        continue;
      }
      up_bytes_.push_back(b.byte);
    }
    stats_.uplink_bytes_to_vehicle += up_bytes_.size();
    hl_host_serial_feed(&host_, up_bytes_.data(), up_bytes_.size());
  }
  // The IMU sample available now, if new (only looked for while one is waiting to be read).
  if (auto sample = imu_waiting_ ? imu_.latest(t) : std::nullopt;
      sample && sample->index != last_imu_index_) {
    last_imu_index_ = sample->index;
    imu_waiting_ = sample->index != newest_imu_index_;
    hl_imu_sample s;
    s.phi = static_cast<float>(sample->angles.phi);
    s.theta = static_cast<float>(sample->angles.theta);
    s.psi = static_cast<float>(sample->angles.psi);
    s.p = static_cast<float>(sample->gyro_rad_s.x());
    s.q = static_cast<float>(sample->gyro_rad_s.y());
    s.r = static_cast<float>(sample->gyro_rad_s.z());
    s.fx = static_cast<float>(sample->accel_m_s2.x());
    s.fy = static_cast<float>(sample->accel_m_s2.y());
    s.fz = static_cast<float>(sample->accel_m_s2.z());
    hl_host_set_imu(&host_, &s);
  }
  // The UART's transmit buffer holds what the line has not clocked out yet.
  const std::size_t backlog = link_.downlink().sending_backlog_bytes(t);
  hl_host_set_tx_capacity(
      &host_, HL_HOST_TX_CAPACITY - std::min<std::size_t>(backlog, HL_HOST_TX_CAPACITY));
  const auto now_ms = static_cast<std::uint32_t>(std::llround(t * 1e3));
  hl_host_advance(&host_, now_ms - hl_host_now(&host_));
  hl_host_poll(&host_);
  ++stats_.shim_polls;
  std::uint16_t pwm[HL_MOTOR_COUNT];
  hl_host_pwm(&host_, pwm);
  if (std::memcmp(pwm, pwm_, sizeof pwm) != 0 || !pwm_set_) {  // held (ZOH) until changed
    std::memcpy(pwm_, pwm, sizeof pwm);
    pwm_set_ = true;
    world_.set_pwm({static_cast<double>(pwm[0]), static_cast<double>(pwm[1]),
                    static_cast<double>(pwm[2]), static_cast<double>(pwm[3])});
  }
  // Serial out: the shim writes whole frames; each frame is one write to the line model.
  const std::size_t n = hl_host_serial_take(&host_, tx_, sizeof tx_);
  std::size_t start = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (tx_[i] == 0x00) {
      link_.downlink().write(t, {tx_ + start, i + 1 - start});
      ++stats_.downlink_frames;
      start = i + 1;
    }
  }
  if (start < n) {
    link_.downlink().write(t, {tx_ + start, n - start});
  }
  stats_.downlink_bytes += n;
}

}  // namespace hoverlink::sim
