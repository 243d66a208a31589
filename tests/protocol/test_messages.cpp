// Message payloads: round trips, scaled-integer rounding and saturation, refusal of NaN and
// infinities, reserved codes, and the parameter table and its cross-checks.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "helpers.hpp"
#include "hoverlink/protocol.h"

using hltest::Bytes;

namespace {
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

std::int16_t i16_at(const std::uint8_t* p) {
  return static_cast<std::int16_t>(hl_get_u16(p));
}

hl_telemetry sample_telemetry() {
  hl_telemetry t{};
  t.roll = 0.1234f;
  t.pitch = -0.0567f;
  t.yaw = 3.1f;
  t.rate_p = 1.5f;
  t.rate_q = -2.25f;
  t.rate_r = 0.001f;
  t.pwm_us[0] = 1100;
  t.pwm_us[1] = 1200;
  t.pwm_us[2] = 1300;
  t.pwm_us[3] = 1999;
  t.battery_v = 11.842f;
  t.state = HL_SHIM_FLYING;
  t.reason = HL_REASON_THRUST;
  t.last_command_seq = 0xBEEF;
  t.frames_accepted = 60000;
  t.crc_failures = 3;
  t.auth_failures = 1;
  t.replays = 2;
  t.gaps = 7;
  t.malformed = 250;
  t.params_generation = 9;
  return t;
}
}  // namespace

// ---- sizes ------------------------------------------------------------------------------------

TEST(ProtocolSizes, BudgetAndSpecTable) {
  // The budget: COMMAND <= 20 bytes on the wire, TELEMETRY <= 48; SPEC states 18 and 48.
  EXPECT_EQ(HL_WIRE_SIZE(HL_COMMAND_PAYLOAD), 18u);
  EXPECT_EQ(HL_WIRE_SIZE(HL_TELEMETRY_PAYLOAD), 48u);
  EXPECT_LE(HL_WIRE_SIZE(HL_COMMAND_PAYLOAD), 20u);
  EXPECT_LE(HL_WIRE_SIZE(HL_TELEMETRY_PAYLOAD), 48u);

  // Every row of SPEC §5's table: | 0xTT | NAME | dir | payload | wire | when |
  std::ifstream in(HOVERLINK_SOURCE_DIR "/protocol/SPEC.md");
  ASSERT_TRUE(in) << "cannot read SPEC.md";
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string spec = ss.str();
  // (parsed by hand: GCC 12's <regex> trips -Wmaybe-uninitialized under the sanitizers)
  auto cells_of = [](const std::string& line) {
    std::vector<std::string> cells;
    std::string cell;
    for (std::size_t i = 1; i < line.size(); ++i) {
      if (line[i] == '|') {
        const auto first = cell.find_first_not_of(" *");
        const auto last = cell.find_last_not_of(" *");
        cells.push_back(first == std::string::npos ? "" : cell.substr(first, last - first + 1));
        cell.clear();
      } else {
        cell += line[i];
      }
    }
    return cells;
  };
  int rows = 0;
  std::istringstream lines(spec);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("| 0x", 0) != 0) {
      continue;
    }
    const auto cells = cells_of(line);
    ASSERT_GE(cells.size(), 5u) << line;
    const auto type = static_cast<std::uint8_t>(std::stoi(cells[0], nullptr, 16));
    const int payload = std::stoi(cells[3]);
    const int wire = std::stoi(cells[4]);
    SCOPED_TRACE(cells[1]);
    EXPECT_EQ(hl_payload_size(type), payload);
    EXPECT_EQ(HL_WIRE_SIZE(static_cast<unsigned>(payload)), static_cast<unsigned>(wire));
    EXPECT_EQ(cells[2] == "up", static_cast<bool>(HL_MSG_IS_UPLINK(type)));
    EXPECT_EQ(cells[2] == "down", static_cast<bool>(HL_MSG_IS_DOWNLINK(type)));
    ++rows;
  }
  EXPECT_EQ(rows, 7) << "SPEC §5 table not found or incomplete";
  // and nothing else has a payload size
  int known = 0;
  for (int t = 0; t < 32; ++t) {
    known += hl_payload_size(static_cast<std::uint8_t>(t)) >= 0;
  }
  EXPECT_EQ(known, 7);
  // the largest frame fits the receiver
  EXPECT_LE(HL_WIRE_SIZE(HL_PARAMS_PAYLOAD) - 1u, HL_MAX_WIRE_FRAME);
}

// ---- round trips ------------------------------------------------------------------------------

TEST(ProtocolMessages, CommandRoundTrip) {
  const hl_command in{4.905f, 0.5f, -0.25f, HL_CMD_FLAG_ARM | HL_CMD_FLAG_LAND};
  std::uint8_t buf[HL_COMMAND_PAYLOAD];
  ASSERT_EQ(hl_command_pack(&in, buf), HL_OK);
  EXPECT_EQ(hl_get_u16(buf), 4905u);
  EXPECT_EQ(i16_at(buf + 2), 250);
  EXPECT_EQ(i16_at(buf + 4), -125);
  EXPECT_EQ(buf[6], 0x03u);
  hl_command out{};
  ASSERT_EQ(hl_command_unpack(buf, &out), HL_OK);
  EXPECT_FLOAT_EQ(out.thrust_n, in.thrust_n);
  EXPECT_FLOAT_EQ(out.tau_phi, in.tau_phi);
  EXPECT_FLOAT_EQ(out.tau_theta, in.tau_theta);
  EXPECT_EQ(out.flags, in.flags);
}

TEST(ProtocolMessages, HeartbeatRoundTrip) {
  for (unsigned flags = 0; flags <= HL_CMD_FLAGS_DEFINED; ++flags) {
    const auto f = static_cast<std::uint8_t>(flags);
    const hl_heartbeat in{f};
    std::uint8_t buf[HL_HEARTBEAT_PAYLOAD];
    ASSERT_EQ(hl_heartbeat_pack(&in, buf), HL_OK);
    hl_heartbeat out{};
    ASSERT_EQ(hl_heartbeat_unpack(buf, &out), HL_OK);
    EXPECT_EQ(out.flags, f);
  }
}

TEST(ProtocolMessages, SyncRoundTrip) {
  const hl_sync in{0xDEADBEEFu, 0x01020304u};
  std::uint8_t buf[HL_SYNC_PAYLOAD];
  ASSERT_EQ(hl_sync_pack(&in, buf), HL_OK);
  EXPECT_EQ(buf[0], 0xEFu);  // little-endian
  hl_sync out{};
  ASSERT_EQ(hl_sync_unpack(buf, &out), HL_OK);
  EXPECT_EQ(out.challenge, in.challenge);
  EXPECT_EQ(out.nonce_g, in.nonce_g);
}

TEST(ProtocolMessages, ParamsPageRoundTripIsBitExact) {
  hl_params_page in{};
  in.generation = 200;
  in.page = 5;
  in.page_count = HL_PARAM_PAGES;
  const float values[8] = {1.0f, -0.0f, 1e-30f, -3.4e38f, 1.17549435e-38f / 4.0f,
                           0.1f, 42.0f, -7.5f};
  std::memcpy(in.values, values, sizeof values);
  std::uint8_t buf[HL_PARAMS_PAYLOAD];
  ASSERT_EQ(hl_params_page_pack(&in, buf), HL_OK);
  EXPECT_EQ(buf[1], (HL_PARAM_PAGES << 4) | 5u);
  hl_params_page out{};
  ASSERT_EQ(hl_params_page_unpack(buf, &out), HL_OK);
  EXPECT_EQ(out.generation, 200);
  EXPECT_EQ(out.page, 5);
  EXPECT_EQ(out.page_count, HL_PARAM_PAGES);
  for (unsigned i = 0; i < HL_PARAMS_PER_PAGE; ++i) {
    EXPECT_EQ(std::bit_cast<std::uint32_t>(out.values[i]),
              std::bit_cast<std::uint32_t>(in.values[i]))
        << i;
  }
  // 1.0f little-endian is 00 00 80 3f
  EXPECT_EQ(hltest::hex(buf + 2, 4), "0000803f");
}

TEST(ProtocolMessages, TelemetryRoundTrip) {
  const hl_telemetry in = sample_telemetry();
  std::uint8_t buf[HL_TELEMETRY_PAYLOAD];
  ASSERT_EQ(hl_telemetry_pack(&in, buf), HL_OK);
  hl_telemetry out{};
  ASSERT_EQ(hl_telemetry_unpack(buf, &out), HL_OK);
  EXPECT_NEAR(out.roll, in.roll, 0.5e-4);
  EXPECT_NEAR(out.pitch, in.pitch, 0.5e-4);
  EXPECT_NEAR(out.yaw, in.yaw, 0.5e-4);
  EXPECT_NEAR(out.rate_p, in.rate_p, 0.5e-3);
  EXPECT_NEAR(out.rate_q, in.rate_q, 0.5e-3);
  EXPECT_NEAR(out.rate_r, in.rate_r, 0.5e-3);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(out.pwm_us[i], in.pwm_us[i]);
  }
  EXPECT_NEAR(out.battery_v, in.battery_v, 0.5e-3);
  EXPECT_EQ(out.state, in.state);
  EXPECT_EQ(out.reason, in.reason);
  EXPECT_EQ(out.last_command_seq, in.last_command_seq);
  EXPECT_EQ(out.frames_accepted, in.frames_accepted);
  EXPECT_EQ(out.crc_failures, in.crc_failures);
  EXPECT_EQ(out.auth_failures, in.auth_failures);
  EXPECT_EQ(out.replays, in.replays);
  EXPECT_EQ(out.gaps, in.gaps);
  EXPECT_EQ(out.malformed, in.malformed);
  EXPECT_EQ(out.params_generation, in.params_generation);
  EXPECT_EQ(buf[22], (HL_REASON_THRUST << 4) | HL_SHIM_FLYING);
}

TEST(ProtocolMessages, ParamsAckRoundTrip) {
  const hl_params_ack in{17, 3, HL_ACK_OUT_OF_RANGE, 29, 0x2B};
  std::uint8_t buf[HL_PARAMS_ACK_PAYLOAD];
  ASSERT_EQ(hl_params_ack_pack(&in, buf), HL_OK);
  hl_params_ack out{};
  ASSERT_EQ(hl_params_ack_unpack(buf, &out), HL_OK);
  EXPECT_EQ(out.generation, 17);
  EXPECT_EQ(out.page, 3);
  EXPECT_EQ(out.status, HL_ACK_OUT_OF_RANGE);
  EXPECT_EQ(out.bad_slot, 29);
  EXPECT_EQ(out.received_mask, 0x2B);
}

TEST(ProtocolMessages, HelloRoundTrip) {
  const hl_hello in{0x89ABCDEFu, 0u, HL_SHIM_DISARMED};
  std::uint8_t buf[HL_HELLO_PAYLOAD];
  ASSERT_EQ(hl_hello_pack(&in, buf), HL_OK);
  hl_hello out{};
  ASSERT_EQ(hl_hello_unpack(buf, &out), HL_OK);
  EXPECT_EQ(out.challenge, in.challenge);
  EXPECT_EQ(out.session_g, in.session_g);
  EXPECT_EQ(out.state, in.state);
}

// Decoding then encoding any payload the decoder accepts gives the same bytes; the decoder's
// domain is exactly the encoders' image (random payloads of every type).
TEST(ProtocolMessages, DecodeEncodeIsIdentityOnRandomPayloads) {
  std::mt19937 rng(11);
  int accepted[7] = {};
  for (int trial = 0; trial < 200000; ++trial) {
    std::uint8_t p[64];
    for (auto& b : p) {
      b = static_cast<std::uint8_t>(rng());
    }
    if (rng() % 2) {  // make the domain checks pass more often
      p[0] = static_cast<std::uint8_t>(p[0] | 1u);
      p[1] = static_cast<std::uint8_t>(p[1] & 0x6Fu);
      p[2] = static_cast<std::uint8_t>(p[2] % 5u);
      p[3] = static_cast<std::uint8_t>(p[3] % 48u);
      p[5] = 0;
      p[6] = static_cast<std::uint8_t>(p[6] & 7u);
      p[8] = static_cast<std::uint8_t>(p[8] % 5u);
      p[22] = static_cast<std::uint8_t>(((p[22] >> 4) % 13u) << 4 | (p[22] & 15u) % 5u);
    }
    std::uint8_t q[64];
    std::memset(q, 0xEE, sizeof q);
    switch (trial % 7) {
      case 0: {
        hl_command m;
        if (hl_command_unpack(p, &m) != HL_OK) {
          break;
        }
        ASSERT_EQ(hl_command_pack(&m, q), HL_OK);
        ASSERT_EQ(0, std::memcmp(p, q, HL_COMMAND_PAYLOAD));
        ++accepted[0];
        break;
      }
      case 1: {
        hl_heartbeat m;
        if (hl_heartbeat_unpack(p, &m) != HL_OK) {
          break;
        }
        ASSERT_EQ(hl_heartbeat_pack(&m, q), HL_OK);
        ASSERT_EQ(0, std::memcmp(p, q, HL_HEARTBEAT_PAYLOAD));
        ++accepted[1];
        break;
      }
      case 2: {
        hl_params_page m;
        if (hl_params_page_unpack(p, &m) != HL_OK) {
          break;
        }
        ASSERT_EQ(hl_params_page_pack(&m, q), HL_OK);
        ASSERT_EQ(0, std::memcmp(p, q, HL_PARAMS_PAYLOAD));
        ++accepted[2];
        break;
      }
      case 3: {
        hl_sync m;
        if (hl_sync_unpack(p, &m) != HL_OK) {
          break;
        }
        ASSERT_EQ(hl_sync_pack(&m, q), HL_OK);
        ASSERT_EQ(0, std::memcmp(p, q, HL_SYNC_PAYLOAD));
        ++accepted[3];
        break;
      }
      case 4: {
        hl_telemetry m;
        if (hl_telemetry_unpack(p, &m) != HL_OK) {
          break;
        }
        ASSERT_EQ(hl_telemetry_pack(&m, q), HL_OK);
        ASSERT_EQ(0, std::memcmp(p, q, HL_TELEMETRY_PAYLOAD))
            << hltest::hex(p, HL_TELEMETRY_PAYLOAD);
        ++accepted[4];
        break;
      }
      case 5: {
        hl_params_ack m;
        if (hl_params_ack_unpack(p, &m) != HL_OK) {
          break;
        }
        ASSERT_EQ(hl_params_ack_pack(&m, q), HL_OK);
        ASSERT_EQ(0, std::memcmp(p, q, HL_PARAMS_ACK_PAYLOAD));
        ++accepted[5];
        break;
      }
      default: {
        hl_hello m;
        if (hl_hello_unpack(p, &m) != HL_OK) {
          break;
        }
        ASSERT_EQ(hl_hello_pack(&m, q), HL_OK);
        ASSERT_EQ(0, std::memcmp(p, q, HL_HELLO_PAYLOAD));
        ++accepted[6];
        break;
      }
    }
  }
  for (int t = 0; t < 7; ++t) {
    EXPECT_GT(accepted[t], 500) << "type index " << t;
  }
}

// Every i16 code but -32768 and every u16 code survives decode -> encode (exhaustive).
TEST(ProtocolMessages, EveryScaledCodeRoundTrips) {
  for (std::uint32_t code = 0; code <= 0xFFFF; ++code) {
    std::uint8_t p[HL_COMMAND_PAYLOAD] = {};
    hl_put_u16(p, static_cast<std::uint16_t>(code));
    hl_put_u16(p + 2, static_cast<std::uint16_t>(code));
    hl_put_u16(p + 4, static_cast<std::uint16_t>(code));
    hl_command m;
    if (code == 0x8000) {
      ASSERT_EQ(hl_command_unpack(p, &m), HL_ERR_PAYLOAD);
      continue;
    }
    ASSERT_EQ(hl_command_unpack(p, &m), HL_OK);
    std::uint8_t q[HL_COMMAND_PAYLOAD];
    ASSERT_EQ(hl_command_pack(&m, q), HL_OK) << code;
    ASSERT_EQ(0, std::memcmp(p, q, sizeof p)) << code;
    std::uint8_t t[HL_TELEMETRY_PAYLOAD] = {};
    for (int i = 0; i < 6; ++i) {
      hl_put_u16(t + static_cast<std::ptrdiff_t>(2 * i), static_cast<std::uint16_t>(code));
    }
    hl_put_u16(t + 20, static_cast<std::uint16_t>(code));
    hl_telemetry tm;
    ASSERT_EQ(hl_telemetry_unpack(t, &tm), HL_OK);
    std::uint8_t u[HL_TELEMETRY_PAYLOAD];
    ASSERT_EQ(hl_telemetry_pack(&tm, u), HL_OK);
    ASSERT_EQ(0, std::memcmp(t, u, sizeof t)) << code;
  }
}

// ---- rounding and saturation ----------------------------------------------------------------

TEST(ProtocolMessages, RoundsToNearest) {
  struct Case {
    float thrust;
    std::uint16_t code;
  };
  for (const Case c :
       {Case{0.0f, 0}, Case{0.0004f, 0}, Case{0.0006f, 1}, Case{1.2344f, 1234}, Case{1.2346f, 1235},
        Case{0.0014999f, 1}, Case{0.0015001f, 2}, Case{-0.0004f, 0}, Case{65.5349f, 65535}}) {
    const hl_command m{c.thrust, 0, 0, 0};
    std::uint8_t buf[HL_COMMAND_PAYLOAD];
    ASSERT_EQ(hl_command_pack(&m, buf), HL_OK) << c.thrust;
    EXPECT_EQ(hl_get_u16(buf), c.code) << c.thrust;
  }
  // torque: 0.002 LSB, symmetric rounding
  for (const auto& [tau, code] : std::vector<std::pair<float, int>>{{0.0009f, 0},
                                                                    {0.0011f, 1},
                                                                    {-0.0011f, -1},
                                                                    {-0.0009f, 0},
                                                                    {1.0f, 500},
                                                                    {-1.0f, -500},
                                                                    {0.003f, 2},
                                                                    {-0.005f, -3}}) {
    const hl_command m{0, tau, -tau, 0};
    std::uint8_t buf[HL_COMMAND_PAYLOAD];
    ASSERT_EQ(hl_command_pack(&m, buf), HL_OK) << tau;
    EXPECT_EQ(i16_at(buf + 2), code) << tau;
    EXPECT_EQ(i16_at(buf + 4), -code) << tau;
  }
  // a value just below one half must not round up through float addition (0.49999997 + 0.5)
  const hl_command m{0.00049999997f, 0, 0, 0};
  std::uint8_t buf[HL_COMMAND_PAYLOAD];
  ASSERT_EQ(hl_command_pack(&m, buf), HL_OK);
  EXPECT_EQ(hl_get_u16(buf), 0u);
}

TEST(ProtocolMessages, SaturatesNeverWraps) {
  struct Case {
    float thrust, tau;
    std::uint16_t thrust_code;
    std::int16_t tau_code;
    hl_status status;
  };
  const float huge = std::numeric_limits<float>::max();
  for (const Case c :
       {Case{65.535f, 65.534f, 65535, 32767, HL_OK},
        Case{65.5355f, 65.535f, 65535, 32767, HL_SATURATED},
        Case{70.0f, 100.0f, 65535, 32767, HL_SATURATED},
        Case{-1.0f, -100.0f, 0, -32767, HL_SATURATED},
        Case{-0.0006f, -65.535f, 0, -32767, HL_SATURATED},
        Case{huge, -huge, 65535, -32767, HL_SATURATED}, Case{-huge, huge, 0, 32767, HL_SATURATED},
        Case{1e30f, -1e30f, 65535, -32767, HL_SATURATED}}) {
    const hl_command m{c.thrust, c.tau, c.tau, 0};
    std::uint8_t buf[HL_COMMAND_PAYLOAD];
    ASSERT_EQ(hl_command_pack(&m, buf), c.status) << c.thrust << " " << c.tau;
    EXPECT_EQ(hl_get_u16(buf), c.thrust_code) << c.thrust;
    EXPECT_EQ(i16_at(buf + 2), c.tau_code) << c.tau;
    EXPECT_NE(hl_get_u16(buf + 2), 0x8000u);
  }
  hl_telemetry t = sample_telemetry();
  t.roll = 4.0f;
  t.pitch = -4.0f;
  t.rate_r = -40.0f;
  t.battery_v = -2.0f;
  std::uint8_t buf[HL_TELEMETRY_PAYLOAD];
  ASSERT_EQ(hl_telemetry_pack(&t, buf), HL_SATURATED);
  EXPECT_EQ(i16_at(buf + 0), 32767);
  EXPECT_EQ(i16_at(buf + 2), -32767);
  EXPECT_EQ(i16_at(buf + 10), -32767);
  EXPECT_EQ(hl_get_u16(buf + 20), 0u);
}

TEST(ProtocolMessages, RefusesNaNAndInfinityAndWritesNothing) {
  for (const float bad : {kNaN, kInf, -kInf}) {
    for (int field = 0; field < 3; ++field) {
      hl_command m{1.0f, 0.5f, 0.5f, 0};
      (field == 0 ? m.thrust_n : field == 1 ? m.tau_phi : m.tau_theta) = bad;
      std::uint8_t buf[HL_COMMAND_PAYLOAD];
      std::memset(buf, 0xA5, sizeof buf);
      EXPECT_EQ(hl_command_pack(&m, buf), HL_ERR_NOT_FINITE);
      for (const std::uint8_t b : buf) {
        EXPECT_EQ(b, 0xA5);
      }
    }
    for (int field = 0; field < 7; ++field) {
      hl_telemetry t = sample_telemetry();
      float* fields[7] = {&t.roll, &t.pitch, &t.yaw, &t.rate_p, &t.rate_q, &t.rate_r, &t.battery_v};
      *fields[field] = bad;
      std::uint8_t buf[HL_TELEMETRY_PAYLOAD];
      std::memset(buf, 0xA5, sizeof buf);
      EXPECT_EQ(hl_telemetry_pack(&t, buf), HL_ERR_NOT_FINITE);
      for (const std::uint8_t b : buf) {
        EXPECT_EQ(b, 0xA5);
      }
    }
    for (unsigned slot = 0; slot < HL_PARAMS_PER_PAGE; ++slot) {
      hl_params_page p{};
      p.generation = 1;
      p.page_count = HL_PARAM_PAGES;
      p.values[slot] = bad;
      std::uint8_t buf[HL_PARAMS_PAYLOAD];
      std::memset(buf, 0xA5, sizeof buf);
      EXPECT_EQ(hl_params_page_pack(&p, buf), HL_ERR_NOT_FINITE);
      for (const std::uint8_t b : buf) {
        EXPECT_EQ(b, 0xA5);
      }
    }
  }
}

TEST(ProtocolMessages, DecodersRefuseOutOfDomainPayloads) {
  std::uint8_t cmd[HL_COMMAND_PAYLOAD] = {0x10, 0x00, 0x00, 0x80, 0x00, 0x00, 0x00};
  hl_command c;
  EXPECT_EQ(hl_command_unpack(cmd, &c), HL_ERR_PAYLOAD);  // tau_phi = -32768
  cmd[3] = 0;
  cmd[5] = 0x80;
  EXPECT_EQ(hl_command_unpack(cmd, &c), HL_ERR_PAYLOAD);  // tau_theta = -32768
  cmd[5] = 0;
  EXPECT_EQ(hl_command_unpack(cmd, &c), HL_OK);
  for (int bit = 3; bit < 8; ++bit) {
    cmd[6] = static_cast<std::uint8_t>(1u << bit);
    EXPECT_EQ(hl_command_unpack(cmd, &c), HL_ERR_PAYLOAD) << bit;
    const std::uint8_t hb[1] = {cmd[6]};
    hl_heartbeat h;
    EXPECT_EQ(hl_heartbeat_unpack(hb, &h), HL_ERR_PAYLOAD) << bit;
  }
  std::uint8_t tel[HL_TELEMETRY_PAYLOAD] = {};
  hl_telemetry t;
  EXPECT_EQ(hl_telemetry_unpack(tel, &t), HL_OK);
  for (int field = 0; field < 6; ++field) {
    std::uint8_t bad[HL_TELEMETRY_PAYLOAD] = {};
    hl_put_u16(bad + static_cast<std::ptrdiff_t>(2 * field), 0x8000);
    EXPECT_EQ(hl_telemetry_unpack(bad, &t), HL_ERR_PAYLOAD) << field;
  }
  tel[22] = 5;  // state 5 undefined
  EXPECT_EQ(hl_telemetry_unpack(tel, &t), HL_ERR_PAYLOAD);
  tel[22] = 13 << 4;  // reason 13 undefined
  EXPECT_EQ(hl_telemetry_unpack(tel, &t), HL_ERR_PAYLOAD);
  std::uint8_t sync[HL_SYNC_PAYLOAD] = {1, 0, 0, 0, 0, 0, 0, 0};
  hl_sync s;
  EXPECT_EQ(hl_sync_unpack(sync, &s), HL_ERR_PAYLOAD);  // nonce 0
  std::uint8_t params[HL_PARAMS_PAYLOAD] = {};
  hl_params_page pp;
  EXPECT_EQ(hl_params_page_unpack(params, &pp), HL_ERR_PAYLOAD);  // generation 0
  params[0] = 1;
  EXPECT_EQ(hl_params_page_unpack(params, &pp), HL_OK);
  hl_put_u32(params + 14, 0x7FC00000u);  // NaN
  EXPECT_EQ(hl_params_page_unpack(params, &pp), HL_ERR_PAYLOAD);
  hl_put_u32(params + 14, 0xFF800000u);  // -inf
  EXPECT_EQ(hl_params_page_unpack(params, &pp), HL_ERR_PAYLOAD);
  std::uint8_t ack[HL_PARAMS_ACK_PAYLOAD] = {1, 0, 5, 0xFF, 0, 0};
  hl_params_ack a;
  EXPECT_EQ(hl_params_ack_unpack(ack, &a), HL_ERR_PAYLOAD);  // status 5
  ack[2] = 0;
  ack[3] = 48;
  EXPECT_EQ(hl_params_ack_unpack(ack, &a), HL_ERR_PAYLOAD);  // slot 48
  ack[3] = 47;
  ack[4] = 0x40;
  EXPECT_EQ(hl_params_ack_unpack(ack, &a), HL_ERR_PAYLOAD);  // page 6 not in a 6-page set
  std::uint8_t hello[HL_HELLO_PAYLOAD] = {};
  hl_hello h;
  EXPECT_EQ(hl_hello_unpack(hello, &h), HL_ERR_PAYLOAD);  // challenge 0
  hello[0] = 1;
  hello[8] = 7;
  EXPECT_EQ(hl_hello_unpack(hello, &h), HL_ERR_PAYLOAD);  // state 7
}

TEST(ProtocolMessages, EncodersRefuseWhatDecodersWouldRefuse) {
  std::uint8_t buf[64];
  const hl_command c{1, 0, 0, 0x08};
  EXPECT_EQ(hl_command_pack(&c, buf), HL_ERR_ARGUMENT);
  const hl_heartbeat h{0x10};
  EXPECT_EQ(hl_heartbeat_pack(&h, buf), HL_ERR_ARGUMENT);
  const hl_sync s0{0, 1}, s1{1, 0};
  EXPECT_EQ(hl_sync_pack(&s0, buf), HL_ERR_ARGUMENT);
  EXPECT_EQ(hl_sync_pack(&s1, buf), HL_ERR_ARGUMENT);
  hl_params_page p{};
  p.generation = 0;
  EXPECT_EQ(hl_params_page_pack(&p, buf), HL_ERR_ARGUMENT);
  p.generation = 1;
  p.page = 16;
  EXPECT_EQ(hl_params_page_pack(&p, buf), HL_ERR_ARGUMENT);
  hl_telemetry t = sample_telemetry();
  t.state = 5;
  EXPECT_EQ(hl_telemetry_pack(&t, buf), HL_ERR_ARGUMENT);
  t.state = 0;
  t.reason = 13;
  EXPECT_EQ(hl_telemetry_pack(&t, buf), HL_ERR_ARGUMENT);
  const hl_params_ack a{1, 0, 9, HL_ACK_NO_SLOT, 0};
  EXPECT_EQ(hl_params_ack_pack(&a, buf), HL_ERR_ARGUMENT);
  const hl_hello he{0, 0, 0};
  EXPECT_EQ(hl_hello_pack(&he, buf), HL_ERR_ARGUMENT);
  EXPECT_EQ(hl_command_pack(nullptr, buf), HL_ERR_ARGUMENT);
  EXPECT_EQ(hl_command_unpack(nullptr, nullptr), HL_ERR_ARGUMENT);
}

// ---- the parameter set ----------------------------------------------------------------------

namespace {
constexpr std::size_t kParamCount = std::size_t{HL_PARAMS_PER_PAGE} * HL_PARAM_PAGES;
using ParamSet = std::array<float, kParamCount>;

// A consistent set, as a small quadrotor would have.
ParamSet good_params() {
  ParamSet v{};
  v[HL_P_PSI_K_ANGLE] = 4.0f;
  v[HL_P_PSI_K_RATE] = 2.5f;
  v[HL_P_PSI_K_INTEGRAL] = 1.0f;
  v[HL_P_PSI_PERIOD_S] = 0.01f;
  v[HL_P_PSI_INTEGRAL_LIMIT] = 1.0f;
  v[HL_P_PSI_TAU_LIMIT] = 10.0f;
  v[HL_P_ATT_KP_ROLL] = 30.0f;
  v[HL_P_ATT_KD_ROLL] = 5.0f;
  v[HL_P_ATT_KP_PITCH] = 30.0f;
  v[HL_P_ATT_KD_PITCH] = 5.0f;
  v[HL_P_ATT_TAU_LIMIT] = 50.0f;
  v[HL_P_TORQUE_LIMIT] = 80.0f;
  v[HL_P_TILT_LIMIT] = 0.7f;
  v[HL_P_LINK_TIMEOUT_S] = 0.3f;
  v[HL_P_FAILSAFE_CUTOFF_S] = 10.0f;
  v[HL_P_DESCENT_RATE] = 0.3f;
  v[HL_P_DESCENT_VEL_GAIN] = 2.0f;
  v[HL_P_HOVER_THRUST_TAU_S] = 1.0f;
  v[HL_P_TOUCHDOWN_TIME_S] = 0.5f;
  v[HL_P_ARM_THRUST_MAX_N] = 0.2f;
  v[HL_P_RECOVERY_TIME_S] = 0.1f;
  v[HL_P_MASS_KG] = 0.5f;
  v[HL_P_INERTIA_XX] = 3e-3f;
  v[HL_P_INERTIA_YY] = 3e-3f;
  v[HL_P_INERTIA_ZZ] = 5e-3f;
  v[HL_P_ARM_LENGTH_M] = 0.12f;
  v[HL_P_YAW_MOMENT_RATIO] = 0.016f;
  v[HL_P_MIXER_LAYOUT] = 0.0f;
  v[HL_P_THRUST_MAX_N] = 12.0f;
  v[HL_P_PWM_OFF_US] = 1000.0f;
  v[HL_P_PWM_IDLE_US] = 1100.0f;
  v[HL_P_PWM_MAX_US] = 2000.0f;
  v[HL_P_THRUST_C0] = 0.0f;
  v[HL_P_THRUST_C1] = 1.0f;
  v[HL_P_THRUST_C2] = 3.0f;
  v[HL_P_RADIO_SCALE_THRUST] = 1.0f;
  v[HL_P_RADIO_ENABLE] = 1.0f;
  v[HL_P_TELEMETRY_RATE_HZ] = 20.0f;
  return v;
}
}  // namespace

TEST(ProtocolParams, TableIsCompleteAndInSlotOrder) {
#define HL_TEST_PARAM(NAME_, INDEX_, MIN_, MAX_, UNIT_, DOC_)                      \
  {                                                                                \
    const hl_param_info* info = hl_param_info_of(INDEX_);                          \
    ASSERT_NE(info, nullptr);                                                      \
    EXPECT_STREQ(info->name, #NAME_);                                              \
    EXPECT_EQ(static_cast<unsigned>(HL_P_##NAME_), static_cast<unsigned>(INDEX_)); \
    EXPECT_EQ(info->min, MIN_);                                                    \
    EXPECT_EQ(info->max, MAX_);                                                    \
    EXPECT_LE(info->min, info->max) << #NAME_;                                     \
    if (std::string(#NAME_).rfind("RESERVED", 0) == 0) {                           \
      EXPECT_EQ(info->min, 0.0f);                                                  \
      EXPECT_EQ(info->max, 0.0f);                                                  \
    }                                                                              \
  }
  HL_PARAM_TABLE(HL_TEST_PARAM)
#undef HL_TEST_PARAM
  EXPECT_EQ(hl_param_info_of(HL_PARAM_COUNT), nullptr);
  EXPECT_EQ(HL_PARAM_COUNT, 48u);
}

TEST(ProtocolParams, ValueChecks) {
  EXPECT_TRUE(hl_param_value_ok(HL_P_MASS_KG, 0.5f));
  EXPECT_TRUE(hl_param_value_ok(HL_P_MASS_KG, 0.05f));
  EXPECT_TRUE(hl_param_value_ok(HL_P_MASS_KG, 50.0f));
  EXPECT_FALSE(hl_param_value_ok(HL_P_MASS_KG, 0.0499f));
  EXPECT_FALSE(hl_param_value_ok(HL_P_MASS_KG, 50.01f));
  EXPECT_FALSE(hl_param_value_ok(HL_P_MASS_KG, kNaN));
  EXPECT_FALSE(hl_param_value_ok(HL_P_PSI_K_RATE, kInf));
  EXPECT_FALSE(hl_param_value_ok(HL_P_RESERVED_7, 1e-20f));
  EXPECT_TRUE(hl_param_value_ok(HL_P_RESERVED_7, 0.0f));
  EXPECT_TRUE(hl_param_value_ok(HL_P_MIXER_LAYOUT, 1.0f));
  EXPECT_FALSE(hl_param_value_ok(HL_P_MIXER_LAYOUT, 0.5f));  // integral slot
  EXPECT_FALSE(hl_param_value_ok(HL_P_RADIO_ENABLE, 0.999f));
  EXPECT_FALSE(hl_param_value_ok(HL_P_INERTIA_XX, 0.0f));  // inertia positive
  EXPECT_FALSE(hl_param_value_ok(HL_P_INERTIA_ZZ, -1e-3f));
  EXPECT_FALSE(hl_param_value_ok(HL_P_TELEMETRY_RATE_HZ, 60.0f));  // beyond the downlink
  EXPECT_FALSE(hl_param_value_ok(HL_PARAM_COUNT, 0.0f));
}

TEST(ProtocolParams, CrossChecks) {
  EXPECT_EQ(hl_params_check_set(good_params().data()), HL_PARAM_COUNT);
  struct Case {
    const char* what;
    void (*mutate)(ParamSet&);
    unsigned expected;
  };
  const Case cases[] = {
      {"mass out of range", [](auto& v) { v[HL_P_MASS_KG] = 0.0f; }, HL_P_MASS_KG},
      {"reserved slot set", [](auto& v) { v[HL_P_RESERVED_39] = 1.0f; }, HL_P_RESERVED_39},
      {"mixer not integral", [](auto& v) { v[HL_P_MIXER_LAYOUT] = 0.5f; }, HL_P_MIXER_LAYOUT},
      {"idle below off", [](auto& v) { v[HL_P_PWM_IDLE_US] = 990.0f; }, HL_P_PWM_IDLE_US},
      {"idle == off is fine", [](auto& v) { v[HL_P_PWM_IDLE_US] = 1000.0f; }, HL_PARAM_COUNT},
      {"max == idle", [](auto& v) { v[HL_P_PWM_MAX_US] = 1100.0f; }, HL_P_PWM_MAX_US},
      {"max below idle", [](auto& v) { v[HL_P_PWM_MAX_US] = 1050.0f; }, HL_P_PWM_MAX_US},
      {"curve decreasing",
       [](auto& v) {
         v[HL_P_THRUST_C1] = -1.0f;
         v[HL_P_THRUST_C2] = 0.0f;
       },
       HL_P_THRUST_C1},
      {"curve falls before d=1",
       [](auto& v) {
         v[HL_P_THRUST_C0] = 1.0f;
         v[HL_P_THRUST_C1] = 10.0f;
         v[HL_P_THRUST_C2] = -6.0f;
       },
       HL_P_THRUST_C1},
      {"curve falls at idle",
       [](auto& v) {
         v[HL_P_THRUST_C0] = 1.0f;
         v[HL_P_THRUST_C1] = -1.0f;
         v[HL_P_THRUST_C2] = 4.0f;
       },
       HL_P_THRUST_C1},
      {"curve negative at idle", [](auto& v) { v[HL_P_THRUST_C0] = -0.5f; }, HL_P_THRUST_C0},
      {"curve negative below idle only is fine", [](auto& v) { v[HL_P_THRUST_C0] = -0.05f; },
       HL_PARAM_COUNT},
      {"collective limit beyond four motors", [](auto& v) { v[HL_P_THRUST_MAX_N] = 17.0f; },
       HL_P_THRUST_MAX_N},
      {"collective limit below weight", [](auto& v) { v[HL_P_THRUST_MAX_N] = 4.0f; },
       HL_P_THRUST_MAX_N},
      {"arming band above hover",
       [](auto& v) {
         v[HL_P_MASS_KG] = 0.1f;
         v[HL_P_ARM_THRUST_MAX_N] = 1.0f;
       },
       HL_P_ARM_THRUST_MAX_N},
      {"no torque authority", [](auto& v) { v[HL_P_TORQUE_LIMIT] = 0.0f; }, HL_P_TORQUE_LIMIT},
  };
  for (const Case& c : cases) {
    auto v = good_params();
    c.mutate(v);
    EXPECT_EQ(hl_params_check_set(v.data()), c.expected) << c.what;
  }
  // the first offending index wins
  auto v = good_params();
  v[HL_P_TELEMETRY_RATE_HZ] = 0.0f;
  v[HL_P_PSI_PERIOD_S] = 0.0f;
  EXPECT_EQ(hl_params_check_set(v.data()), static_cast<unsigned>(HL_P_PSI_PERIOD_S));
}
