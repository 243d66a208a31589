// Fuzz target: the whole shim through the host HAL. The input is a script of actions: raw
// serial bytes, authenticated frames with arbitrary payloads (so the fuzzer reaches the message
// layer and the state machine, not only the MAC check), arbitrary IMU, radio and battery floats,
// clock steps. After every action the outputs must be safe: motors-off pulse unless armed,
// within [idle, max] when armed, a valid state, and nothing sent but whole frames.
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "shim_rig.hpp"

namespace {

struct Reader {
  const std::uint8_t* p;
  std::size_t n;
  bool take(void* out, std::size_t k) {
    if (k == 0) return true;
    if (n < k) return false;
    std::memcpy(out, p, k);
    p += k;
    n -= k;
    return true;
  }
  std::uint8_t byte() {
    std::uint8_t b = 0;
    take(&b, 1);
    return b;
  }
};

void check(shimtest::Rig& rig) {
  const hl_shim& s = rig.shim();
  if (s.state > HL_SHIM_LANDED || s.reason > HL_REASON_THRUST_NOT_ZERO) std::abort();
  const auto pwm = rig.pwm();
  const bool armed =
      s.state == HL_SHIM_ARMED || s.state == HL_SHIM_FLYING || s.state == HL_SHIM_FAILSAFE;
  const std::uint16_t off = s.cfg.generation ? s.cfg.mixer.pwm_off : HL_SHIM_DEFAULT_PWM_OFF_US;
  for (auto v : pwm) {
    if (!armed && v != off) std::abort();
    if (armed && (v < s.cfg.mixer.pwm_lo || v > s.cfg.mixer.pwm_hi)) std::abort();
  }
  if (!rig.down_rejects.empty()) std::abort();  // the shim only ever sends whole, valid frames
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Reader in{data, size};
  const std::uint8_t setup = in.byte();
  shimtest::Rig rig(0xFFFFF000u + setup);  // start near the clock's wrap
  if (setup & 1u) {
    if (!rig.connect()) std::abort();
    if (setup & 2u) {
      auto p = shimtest::default_params();
      p[HL_P_RADIO_ENABLE] = (setup & 4u) ? 1.0f : 0.0f;
      p[HL_P_MIXER_LAYOUT] = (setup & 8u) ? 1.0f : 0.0f;
      if (!rig.upload(p)) std::abort();
    }
  }
  check(rig);
  int steps = 0;
  while (in.n > 0 && steps++ < 4000) {
    const std::uint8_t op = in.byte();
    switch (op % 8) {
      case 0: {  // an IMU tick with arbitrary floats
        hl_imu_sample s = rig.imu_;
        in.take(&s, sizeof s);
        rig.imu_ = s;
        rig.tick(1u + (op >> 3) % 20u);
        break;
      }
      case 1: {  // raw bytes on the line
        const std::size_t len = in.byte() % 80u;
        shimtest::Bytes b(len);
        if (!in.take(b.data(), len)) b.clear();
        rig.feed(b);
        rig.tick();
        break;
      }
      case 2: {  // an authentic COMMAND with an arbitrary payload
        shimtest::Bytes pl(HL_COMMAND_PAYLOAD);
        in.take(pl.data(), pl.size());
        rig.feed(rig.seal(HL_MSG_COMMAND, pl));
        rig.tick();
        break;
      }
      case 3: {  // an authentic PARAMS page with an arbitrary payload
        shimtest::Bytes pl(HL_PARAMS_PAYLOAD);
        in.take(pl.data(), pl.size());
        rig.feed(rig.seal(HL_MSG_PARAMS, pl));
        rig.tick();
        break;
      }
      case 4: {  // an authentic HEARTBEAT
        shimtest::Bytes pl(1, in.byte());
        rig.feed(rig.seal(HL_MSG_HEARTBEAT, pl));
        rig.tick();
        break;
      }
      case 5: {  // radio and battery
        float r[HL_RADIO_CHANNELS] = {0, 0, 0, 0};
        float v = 11.1f;
        in.take(r, sizeof r);
        in.take(&v, sizeof v);
        hl_host_set_radio(rig.v(), r);
        hl_host_set_battery(rig.v(), v);
        rig.tick();
        break;
      }
      case 6:  // time passes without IMU samples
        rig.idle(1u + in.byte() % 100u);
        break;
      default: {  // a well-formed command stream for a while (arms, flies, fails safe)
        const std::uint8_t flags = static_cast<std::uint8_t>(in.byte() & 7u);
        const float thrust = static_cast<float>(in.byte()) * 0.04f;
        rig.run(5u * (1u + in.byte() % 64u), thrust, flags);
        break;
      }
    }
    check(rig);
  }
  return 0;
}
