// Test rig for the firmware shim: a virtual vehicle (host HAL) and a ground endpoint built
// from the real protocol library, on a virtual millisecond clock.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <memory>
#include <stdexcept>
#include <vector>

#include "hoverlink/protocol.h"
#include "hoverlink/shim/host_hal.h"
#include "hoverlink/shim/shim.h"

namespace shimtest {

using Bytes = std::vector<std::uint8_t>;
constexpr float kG = HL_STANDARD_GRAVITY;

inline const std::array<std::uint8_t, 16> kKey = {0x3a, 0x91, 0x07, 0xc4, 0x5e, 0x22, 0xf0, 0x18,
                                                  0x6b, 0xd3, 0x4c, 0x8e, 0x01, 0x77, 0xa9, 0x5d};
constexpr std::uint32_t kBootId = 0x00000101u;

// A consistent parameter set for the lab vehicle of config/vehicle.json (0.5 kg, X, 178 mm
// arms; thrust curve from k_f and the motor map written over the stop pulse).
inline std::array<float, HL_PARAM_COUNT> default_params() {
  std::array<float, HL_PARAM_COUNT> p{};
  p[HL_P_PSI_K_ANGLE] = 0.3917f;  // DARE with the paper's Q_psi = diag(18, 171, 0.1), R = 180
  p[HL_P_PSI_K_RATE] = 1.3017f;
  p[HL_P_PSI_K_INTEGRAL] = 0.0228f;
  p[HL_P_PSI_PERIOD_S] = 0.05f;
  p[HL_P_PSI_INTEGRAL_LIMIT] = 1.0f;
  p[HL_P_PSI_TAU_LIMIT] = 20.0f;
  p[HL_P_PSI_REF] = 0.0f;
  p[HL_P_ATT_KP_ROLL] = 20.0f;
  p[HL_P_ATT_KD_ROLL] = 4.0f;
  p[HL_P_ATT_KP_PITCH] = 20.0f;
  p[HL_P_ATT_KD_PITCH] = 4.0f;
  p[HL_P_ATT_TAU_LIMIT] = 30.0f;
  p[HL_P_TORQUE_LIMIT] = 60.0f;
  p[HL_P_TILT_LIMIT] = 0.6f;
  p[HL_P_LINK_TIMEOUT_S] = 0.5f;
  p[HL_P_FAILSAFE_CUTOFF_S] = 5.0f;
  p[HL_P_DESCENT_RATE] = 0.3f;
  p[HL_P_DESCENT_VEL_GAIN] = 2.0f;
  p[HL_P_HOVER_THRUST_TAU_S] = 1.0f;
  p[HL_P_TOUCHDOWN_TIME_S] = 0.3f;
  p[HL_P_ARM_THRUST_MAX_N] = 0.2f;
  p[HL_P_RECOVERY_TIME_S] = 0.1f;
  p[HL_P_MASS_KG] = 0.5f;
  p[HL_P_INERTIA_XX] = 0.0023f;
  p[HL_P_INERTIA_YY] = 0.0028f;
  p[HL_P_INERTIA_ZZ] = 0.0050f;
  p[HL_P_ARM_LENGTH_M] = 0.178f;
  p[HL_P_YAW_MOMENT_RATIO] = 0.01707f;
  p[HL_P_MIXER_LAYOUT] = 0.0f;
  p[HL_P_THRUST_MAX_N] = 8.0f;
  p[HL_P_PWM_OFF_US] = 1000.0f;
  p[HL_P_PWM_IDLE_US] = 1100.0f;
  p[HL_P_PWM_MAX_US] = 2000.0f;
  p[HL_P_THRUST_C0] = 0.0576f;
  p[HL_P_THRUST_C1] = 0.5756f;
  p[HL_P_THRUST_C2] = 1.4383f;
  p[HL_P_RADIO_SCALE_THRUST] = 1.0f;
  p[HL_P_RADIO_SCALE_ROLL] = 2.0f;
  p[HL_P_RADIO_SCALE_PITCH] = 2.0f;
  p[HL_P_RADIO_SCALE_YAW] = 2.0f;
  p[HL_P_RADIO_ENABLE] = 0.0f;
  p[HL_P_TELEMETRY_RATE_HZ] = 20.0f;
  return p;
}

inline hl_imu_sample level_imu() {
  hl_imu_sample s{};
  s.fz = kG;
  return s;
}

// Per-motor thrust a pulse gives on the parameter set's curve (the plant's view).
inline float thrust_of_pulse(const std::array<float, HL_PARAM_COUNT>& p, std::uint16_t pulse) {
  const float off = p[HL_P_PWM_OFF_US], idle = p[HL_P_PWM_IDLE_US], max = p[HL_P_PWM_MAX_US];
  if (static_cast<float>(pulse) < idle) return 0.0f;
  const float d = (static_cast<float>(pulse) - off) / (max - off);
  return p[HL_P_THRUST_C0] + p[HL_P_THRUST_C1] * d + p[HL_P_THRUST_C2] * d * d;
}

struct DownFrame {
  std::uint32_t t_ms;
  std::uint8_t type;
  std::uint16_t seq;
  Bytes payload;
  std::size_t wire_len;
};

// The vehicle (host HAL) and a ground endpoint; every tick moves downlink bytes to the ground.
class Rig {
 public:
  explicit Rig(std::uint32_t start_ms = 10000u, std::uint32_t boot_id = kBootId,
               const std::array<std::uint8_t, 16>& key = kKey)
      : v_(std::make_unique<hl_host_vehicle>()) {
    hl_host_init(v_.get(), key.data(), boot_id, start_ms);
    hl_link_init(&ground_, HL_ROLE_GROUND, key.data(), 0u);
    imu_ = level_imu();
  }

  hl_host_vehicle* v() { return v_.get(); }
  const hl_shim& shim() const { return *hl_host_shim(v_.get()); }
  hl_shim& mutable_shim() { return v_->shim; }
  hl_link& ground() { return ground_; }
  std::uint32_t now() const { return hl_host_now(v_.get()); }
  hl_shim_state state() const { return hl_shim_state_of(&shim()); }
  hl_shim_reason reason() const { return static_cast<hl_shim_reason>(shim().reason); }
  std::array<std::uint16_t, 4> pwm() const {
    std::array<std::uint16_t, 4> out{};
    hl_host_pwm(v_.get(), out.data());
    return out;
  }

  hl_imu_sample imu_ = level_imu();
  // When set, called before every tick to produce the IMU sample (a plant).
  std::function<hl_imu_sample(Rig&)> plant;
  // Downlink frames the ground accepted, and its verdicts on everything else.
  std::vector<DownFrame> down;
  std::vector<hl_rx_status> down_rejects;
  bool drain_downlink = true;

  // Bytes straight onto the vehicle's serial input.
  void feed(const Bytes& b) { hl_host_serial_feed(v_.get(), b.data(), b.size()); }

  // One IMU tick of dt ms (the vehicle's 200 Hz loop by default).
  void tick(std::uint32_t dt_ms = 5u) {
    if (plant) imu_ = plant(*this);
    hl_host_step(v_.get(), dt_ms, &imu_);
    pump();
  }
  // Loop passes without an IMU sample.
  void idle(std::uint32_t dt_ms) {
    hl_host_step(v_.get(), dt_ms, nullptr);
    pump();
  }

  void pump() {
    if (!drain_downlink) return;
    std::uint8_t buf[512];
    std::size_t n = 0;
    while ((n = hl_host_serial_take(v_.get(), buf, sizeof buf)) > 0) {
      for (std::size_t i = 0; i < n; ++i) {
        hl_rx_frame f{};
        ++wire_bytes_;
        const hl_rx_status st = hl_link_receive_byte(&ground_, buf[i], &f);
        if (st == HL_RX_OK) {
          down.push_back(
              {now(), f.type, f.seq, Bytes(f.payload, f.payload + f.payload_len), wire_bytes_});
          wire_bytes_ = 0;
          if (f.type == HL_MSG_HELLO) on_hello(f);
        } else if (st != HL_RX_NONE) {
          down_rejects.push_back(st);
          wire_bytes_ = 0;
        }
      }
    }
  }

  // Answers HELLOs that do not show our session (like the daemon) when auto_sync is set.
  bool auto_sync = true;
  std::uint32_t nonce = 0x5EED0001u;
  Bytes last_sync;
  void on_hello(const hl_rx_frame& f) {
    hl_hello h{};
    if (hl_hello_unpack(f.payload, &h) != HL_OK) return;
    last_hello_ = h;
    if (!auto_sync) return;
    if (ground_.in_session && h.session_g == ground_.session_g) return;
    Bytes sync(HL_MAX_WIRE_FRAME + 1);
    const std::size_t n = hl_link_sync(&ground_, h.challenge, nonce++, sync.data(), sync.size());
    sync.resize(n);
    last_sync = sync;
    feed(sync);
  }
  hl_hello last_hello() const { return last_hello_; }

  // Runs ticks until the vehicle is in a session with this ground (or gives up).
  bool connect(int max_ticks = 400) {
    for (int i = 0; i < max_ticks; ++i) {
      tick();
      if (shim().link.in_session && ground_.in_session &&
          shim().link.session_g == ground_.session_g) {
        return true;
      }
    }
    return false;
  }

  Bytes seal(std::uint8_t type, const Bytes& payload) {
    Bytes out(HL_MAX_WIRE_FRAME + 1);
    const std::size_t n =
        hl_link_seal(&ground_, type, payload.data(), payload.size(), out.data(), out.size());
    out.resize(n);
    return out;
  }

  Bytes command_frame(float thrust, float tau_phi, float tau_theta, std::uint8_t flags) {
    const hl_command c{thrust, tau_phi, tau_theta, flags};
    Bytes p(HL_COMMAND_PAYLOAD);
    hl_command_pack(&c, p.data());
    return seal(HL_MSG_COMMAND, p);
  }
  void command(float thrust, std::uint8_t flags, float tau_phi = 0.0f, float tau_theta = 0.0f) {
    feed(command_frame(thrust, tau_phi, tau_theta, flags));
  }
  void heartbeat(std::uint8_t flags) {
    const hl_heartbeat hb{flags};
    Bytes p(HL_HEARTBEAT_PAYLOAD);
    hl_heartbeat_pack(&hb, p.data());
    feed(seal(HL_MSG_HEARTBEAT, p));
  }
  Bytes params_frame(std::uint8_t generation, std::uint8_t page, const float* values,
                     std::uint8_t page_count = HL_PARAM_PAGES) {
    hl_params_page pg{};
    pg.generation = generation;
    pg.page = page;
    pg.page_count = page_count;
    std::memcpy(pg.values, values, sizeof pg.values);
    Bytes p(HL_PARAMS_PAYLOAD);
    hl_params_page_pack(&pg, p.data());
    return seal(HL_MSG_PARAMS, p);
  }

  // PARAMS frame carrying page `page` of the set `set`.
  Bytes set_page_frame(std::uint8_t generation, std::uint8_t page,
                       const std::array<float, HL_PARAM_COUNT>& set,
                       std::uint8_t page_count = HL_PARAM_PAGES) {
    return params_frame(generation, page, &set[std::size_t{page} * HL_PARAMS_PER_PAGE], page_count);
  }

  // PARAMS_ACKs received so far.
  std::vector<hl_params_ack> acks() const {
    std::vector<hl_params_ack> out;
    for (const auto& f : down) {
      if (f.type != HL_MSG_PARAMS_ACK) continue;
      hl_params_ack a{};
      if (hl_params_ack_unpack(f.payload.data(), &a) == HL_OK) out.push_back(a);
    }
    return out;
  }
  std::vector<hl_telemetry> telemetry() const {
    std::vector<hl_telemetry> out;
    for (const auto& f : down) {
      if (f.type != HL_MSG_TELEMETRY) continue;
      hl_telemetry t{};
      if (hl_telemetry_unpack(f.payload.data(), &t) == HL_OK) out.push_back(t);
    }
    return out;
  }

  // Uploads a whole set, one page per tick; returns true if the last ACK says APPLIED.
  bool upload(const std::array<float, HL_PARAM_COUNT>& p, std::uint8_t generation = 1) {
    for (std::uint8_t page = 0; page < HL_PARAM_PAGES; ++page) {
      feed(set_page_frame(generation, page, p));
      tick();
    }
    for (int i = 0; i < 20; ++i) tick();
    const auto a = acks();
    return !a.empty() && a.back().status == HL_ACK_APPLIED && a.back().generation == generation;
  }

  // Runs `ms` of flight: a COMMAND every `period` ms (when `send` is set), an IMU tick every 5 ms.
  void run(std::uint32_t ms, float thrust, std::uint8_t flags, bool send = true,
           std::uint32_t period = 50u, float tau_phi = 0.0f, float tau_theta = 0.0f) {
    for (std::uint32_t t = 0; t < ms; t += 5u) {
      if (send && (cmd_phase_ % period) == 0u) command(thrust, flags, tau_phi, tau_theta);
      cmd_phase_ += 5u;
      tick();
    }
  }
  // Resets the COMMAND phase so that the next run() sends at once.
  void sync_commands() { cmd_phase_ = 0; }

  // Connected, parameters applied, a zero-thrust stream running: ready to arm.
  void ready(const std::array<float, HL_PARAM_COUNT>& p = default_params()) {
    if (!connect()) throw std::runtime_error("no session");
    if (!upload(p)) throw std::runtime_error("parameter set not applied");
    run(200, 0.0f, 0u);
  }
  // ready() then ARM and wait for ARMED.
  void arm(const std::array<float, HL_PARAM_COUNT>& p = default_params()) {
    ready(p);
    run(100, 0.0f, HL_CMD_FLAG_ARM);
  }

 private:
  std::unique_ptr<hl_host_vehicle> v_;
  hl_link ground_{};
  hl_hello last_hello_{};
  std::size_t wire_bytes_ = 0;
  std::uint32_t cmd_phase_ = 0;
};

}  // namespace shimtest
