// Encode and decode cost of the protocol (scripts/bench): ns per frame for COMMAND and TELEMETRY
// (pack + MAC + CRC + COBS; and byte-at-a-time receive of an accepted frame), decoder throughput
// on valid frames and on garbage, and the primitives.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "helpers.hpp"
#include "hoverlink/protocol.h"
#include "hoverlink/protocol.hpp"

namespace {

using hltest::Bytes;

hl_command command_of(int i) {
  return hl_command{4.9f + 0.001f * static_cast<float>(i % 100), 0.01f * static_cast<float>(i % 7),
                    -0.01f * static_cast<float>(i % 5), HL_CMD_FLAG_ARM};
}

hl_telemetry telemetry_of(int i) {
  hl_telemetry t{};
  t.roll = 0.001f * static_cast<float>(i % 50);
  t.pitch = -0.001f * static_cast<float>(i % 30);
  t.yaw = 1.0f;
  t.rate_p = 0.1f;
  t.rate_q = -0.2f;
  t.rate_r = 0.05f;
  for (auto& p : t.pwm_us) {
    p = static_cast<std::uint16_t>(1400 + i % 100);
  }
  t.battery_v = 11.8f;
  t.state = HL_SHIM_FLYING;
  t.last_command_seq = static_cast<std::uint16_t>(i);
  return t;
}

void BM_CommandEncode(benchmark::State& state) {
  hltest::Pair p;
  std::uint8_t payload[HL_COMMAND_PAYLOAD];
  std::uint8_t out[HL_MAX_WIRE_FRAME + 1];
  int i = 0;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark idiom
    const hl_command c = command_of(i++);
    hl_command_pack(&c, payload);
    benchmark::DoNotOptimize(
        hl_link_seal(&p.ground, HL_MSG_COMMAND, payload, sizeof payload, out, sizeof out));
    if (p.ground.tx_counter > 0x70000000u) {
      p.ground.tx_counter = 1;
    }
  }
  state.SetItemsProcessed(state.iterations());
  state.SetBytesProcessed(state.iterations() * HL_WIRE_SIZE(HL_COMMAND_PAYLOAD));
}
BENCHMARK(BM_CommandEncode);

void BM_TelemetryEncode(benchmark::State& state) {
  hltest::Pair p;
  std::uint8_t payload[HL_TELEMETRY_PAYLOAD];
  std::uint8_t out[HL_MAX_WIRE_FRAME + 1];
  int i = 0;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark idiom
    const hl_telemetry t = telemetry_of(i++);
    hl_telemetry_pack(&t, payload);
    benchmark::DoNotOptimize(
        hl_link_seal(&p.vehicle, HL_MSG_TELEMETRY, payload, sizeof payload, out, sizeof out));
    if (p.vehicle.tx_counter > 0x70000000u) {
      p.vehicle.tx_counter = 0;
    }
  }
  state.SetItemsProcessed(state.iterations());
  state.SetBytesProcessed(state.iterations() * HL_WIRE_SIZE(HL_TELEMETRY_PAYLOAD));
}
BENCHMARK(BM_TelemetryEncode);

// Frames with consecutive counters, then fed byte by byte; the receiver's `last` is rewound when
// the stream starts over, so every frame is accepted.
template <bool Uplink>
void decode_bench(benchmark::State& state) {
  hltest::Pair p;
  hl_link& tx = Uplink ? p.ground : p.vehicle;
  hl_link& rx = Uplink ? p.vehicle : p.ground;
  const hl_link rx_start = rx;
  std::vector<Bytes> frames;
  for (int i = 0; i < 4096; ++i) {
    Bytes payload(Uplink ? HL_COMMAND_PAYLOAD : HL_TELEMETRY_PAYLOAD);
    if (Uplink) {
      const hl_command c = command_of(i);
      hl_command_pack(&c, payload.data());
    } else {
      const hl_telemetry t = telemetry_of(i);
      hl_telemetry_pack(&t, payload.data());
    }
    frames.push_back(hltest::seal(tx, Uplink ? HL_MSG_COMMAND : HL_MSG_TELEMETRY, payload));
  }
  std::size_t k = 0;
  std::int64_t bytes = 0;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark idiom
    if (k == frames.size()) {
      k = 0;
      rx.rx_last = rx_start.rx_last;
      rx.rx_any = rx_start.rx_any;
    }
    hl_rx_frame f{};
    hl_rx_status s = HL_RX_NONE;
    for (const std::uint8_t b : frames[k]) {
      s = hl_link_receive_byte(&rx, b, &f);
    }
    if (s != HL_RX_OK) {
      state.SkipWithError("frame not accepted");
    }
    hl_command c;
    hl_telemetry t;
    if (Uplink) {
      benchmark::DoNotOptimize(hl_command_unpack(f.payload, &c));
    } else {
      benchmark::DoNotOptimize(hl_telemetry_unpack(f.payload, &t));
    }
    bytes += static_cast<std::int64_t>(frames[k].size());
    ++k;
  }
  state.SetItemsProcessed(state.iterations());
  state.SetBytesProcessed(bytes);
}
void BM_CommandDecode(benchmark::State& state) {
  decode_bench<true>(state);
}
void BM_TelemetryDecode(benchmark::State& state) {
  decode_bench<false>(state);
}
BENCHMARK(BM_CommandDecode);
BENCHMARK(BM_TelemetryDecode);

// Decoder throughput on noise (most blocks end at the CRC; some are oversize).
void BM_DecoderGarbage(benchmark::State& state) {
  hltest::Pair p;
  std::mt19937 rng(1);
  Bytes noise(1 << 16);
  for (auto& b : noise) {
    b = static_cast<std::uint8_t>(rng());
  }
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark idiom
    for (const std::uint8_t b : noise) {
      benchmark::DoNotOptimize(hl_link_receive_byte(&p.vehicle, b, nullptr));
    }
  }
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(noise.size()));
}
BENCHMARK(BM_DecoderGarbage);

// The C++ wrapper's typed path, both ends: send(Command) then feed() and decode.
void BM_EndpointCommandRoundTrip(benchmark::State& state) {
  using namespace hoverlink::protocol;
  Key key{};
  Endpoint ground(Role::ground, key), vehicle(Role::vehicle, key, 42);
  FrameBuffer buf{};
  auto hello = vehicle.send_hello(HL_SHIM_DISARMED, buf);
  std::uint32_t challenge = 0;
  ground.feed(hello.frame,
              [&](const Received& r) { challenge = std::get<Hello>(*r.message).challenge; });
  const auto sync = ground.send_sync(challenge, 0x1234u, buf);
  vehicle.feed(sync.frame, [](const Received&) {});
  int i = 0;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark idiom
    const Sent s = ground.send(command_of(i++), buf);
    vehicle.feed(s.frame, [&](const Received& r) { benchmark::DoNotOptimize(r.message); });
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_EndpointCommandRoundTrip);

void BM_SipHash23Bytes(benchmark::State& state) {  // a COMMAND's MAC input
  std::uint8_t key[16] = {};
  std::uint8_t msg[23] = {};
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark idiom
    msg[0] = static_cast<std::uint8_t>(msg[0] + 1);
    benchmark::DoNotOptimize(hl_siphash24(key, msg, sizeof msg));
  }
  state.SetBytesProcessed(state.iterations() * 23);
}
BENCHMARK(BM_SipHash23Bytes);

void BM_Crc16_44Bytes(benchmark::State& state) {  // a TELEMETRY inner frame
  std::uint8_t msg[44] = {};
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): the benchmark idiom
    msg[0] = static_cast<std::uint8_t>(msg[0] + 1);
    benchmark::DoNotOptimize(hl_crc16(msg, sizeof msg));
  }
  state.SetBytesProcessed(state.iterations() * 44);
}
BENCHMARK(BM_Crc16_44Bytes);

}  // namespace
