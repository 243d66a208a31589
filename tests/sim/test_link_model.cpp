// Serial + XBee link model: pacing, packetization, buffers, RF timing, faults, determinism.
#include <bit>
#include <cstdio>
#include <limits>
#include <numeric>
#include <vector>

#include <gtest/gtest.h>

#include "sim/link_model.hpp"

namespace hoverlink::sim {
namespace {

std::vector<std::uint8_t> bytes(std::size_t n, std::uint8_t first = 0) {
  std::vector<std::uint8_t> v(n);
  std::iota(v.begin(), v.end(), first);
  return v;
}

std::vector<TimedByte> drain(LinkDirection& d, double until) {
  std::vector<TimedByte> out;
  d.advance_to(until, out);
  return out;
}

TEST(Link, CharacterTimeOf38400Baud8N1) {
  const LinkConfig c;
  EXPECT_DOUBLE_EQ(c.bits_per_char(), 10.0);
  EXPECT_NEAR(c.char_time_s(), 260.4167e-6, 1e-10);
  LinkConfig even = c;
  even.parity = Parity::kEven;
  even.stop_bits = 2;
  EXPECT_DOUBLE_EQ(even.bits_per_char(), 12.0);
}

TEST(Link, BytesArePacedAtTheBaudRate) {
  const LinkConfig c;
  LinkDirection d(c, {}, 1);
  const auto data = bytes(500);
  d.write(0.0, data);
  const auto out = drain(d, 1.0);
  ASSERT_EQ(out.size(), data.size());
  const double ct = c.char_time_s();
  for (std::size_t i = 1; i < out.size(); ++i) {
    EXPECT_EQ(out[i].byte, data[i]);
    EXPECT_GE(out[i].t_s - out[i - 1].t_s, ct - 1e-12) << "faster than the wire at " << i;
  }
  const double per_byte = (out.back().t_s - out.front().t_s) / static_cast<double>(out.size() - 1);
  EXPECT_NEAR(per_byte, ct, 0.05 * ct);  // within 5 % of the baud rate
  const double rate = static_cast<double>(out.size()) / (out.back().t_s - 0.0);
  EXPECT_LE(rate, 3840.0);
  std::printf("  500 bytes: %.2f us per byte on the far side (wire: %.2f us), %.0f B/s\n",
              per_byte * 1e6, ct * 1e6, rate);
}

TEST(Link, OneFrameIsOnePacketWithTheModelledLatency) {
  const LinkConfig c;
  LinkDirection d(c, {}, 1);
  d.write(0.0, bytes(30));
  const auto out = drain(d, 1.0);
  ASSERT_EQ(out.size(), 30u);
  EXPECT_EQ(d.stats().packets, 1u);
  EXPECT_EQ(d.stats().packets_timeout, 1u);
  const double ct = c.char_time_s();
  const auto& x = c.xbee;
  // 30 bytes in, RO = 3 character times of silence, module latency, CCA, the frame on air, then
  // each byte out of the receiving UART.
  const double delivered = 33 * ct + x.processing_latency_s + x.cca_s + (30 + 17) * 8.0 / 250000.0;
  EXPECT_NEAR(out.front().t_s, delivered + ct, 1e-12);
  EXPECT_NEAR(out.back().t_s, delivered + 30 * ct, 1e-12);
  std::printf("  30-byte frame: first byte after %.3f ms, last after %.3f ms\n",
              out.front().t_s * 1e3, out.back().t_s * 1e3);
}

TEST(Link, XbeePacketizesAt100BytesOrAfterSilence) {
  const LinkConfig c;
  {
    LinkDirection d(c, {}, 1);
    d.write(0.0, bytes(250));
    EXPECT_EQ(drain(d, 1.0).size(), 250u);
    EXPECT_EQ(d.stats().packets, 3u);
    EXPECT_EQ(d.stats().packets_full, 2u);
    EXPECT_EQ(d.stats().packets_timeout, 1u);
    EXPECT_EQ(d.stats().input_overflow_bytes, 0u);
  }
  const double ct = c.char_time_s();
  {  // gap of 2 character times between writes' bytes: one packet
    LinkDirection d(c, {}, 1);
    d.write(0.0, bytes(10));
    d.write(11 * ct, bytes(10, 10));
    EXPECT_EQ(drain(d, 1.0).size(), 20u);
    EXPECT_EQ(d.stats().packets, 1u);
  }
  {  // gap of 5 character times: two packets
    LinkDirection d(c, {}, 1);
    d.write(0.0, bytes(10));
    d.write(14 * ct, bytes(10, 10));
    EXPECT_EQ(drain(d, 1.0).size(), 20u);
    EXPECT_EQ(d.stats().packets, 2u);
  }
  {  // a write while the UART is still busy continues back to back: one packet
    LinkDirection d(c, {}, 1);
    d.write(0.0, bytes(10));
    d.write(5 * ct, bytes(10, 10));
    EXPECT_EQ(drain(d, 1.0).size(), 20u);
    EXPECT_EQ(d.stats().packets, 1u);
  }
}

TEST(Link, InputBufferOverflowIsCounted) {
  LinkConfig c;
  c.xbee.rf_bit_rate = 5000;  // a radio far slower than the serial line
  LinkDirection d(c, {}, 1);
  d.write(0.0, bytes(1000));
  const auto out = drain(d, 100.0);
  EXPECT_GT(d.stats().input_overflow_bytes, 0u);
  EXPECT_EQ(out.size() + d.stats().input_overflow_bytes, 1000u);
  EXPECT_EQ(d.input_buffer_used(), 0);
}

TEST(Link, SendingBacklogForTxSpace) {
  const LinkConfig c;
  LinkDirection d(c, {}, 1);
  d.write(0.0, bytes(10));
  const double ct = c.char_time_s();
  EXPECT_EQ(d.sending_backlog_bytes(0.0), 10u);
  EXPECT_EQ(d.sending_backlog_bytes(5.5 * ct), 5u);
  EXPECT_EQ(d.sending_backlog_bytes(10 * ct), 0u);
}

TEST(Link, InjectedFaults) {
  const LinkConfig c;
  const auto data = bytes(200);
  {
    LinkDirection d(c, {.bit_flip_probability = 1.0}, 1);
    d.write(0.0, data);
    const auto out = drain(d, 1.0);
    ASSERT_EQ(out.size(), data.size());
    for (std::size_t i = 0; i < out.size(); ++i) {
      EXPECT_EQ(std::popcount(static_cast<unsigned>(out[i].byte ^ data[i])), 1);
    }
    EXPECT_EQ(d.stats().bits_flipped, 200u);
  }
  {
    LinkDirection d(c, {.delete_probability = 1.0}, 1);
    d.write(0.0, data);
    EXPECT_TRUE(drain(d, 1.0).empty());
    EXPECT_EQ(d.stats().bytes_deleted, 200u);
  }
  {
    LinkDirection d(c, {.insert_probability = 1.0}, 1);
    d.write(0.0, data);
    const auto out = drain(d, 1.0);
    ASSERT_EQ(out.size(), 400u);
    for (std::size_t i = 0; i < data.size(); ++i) EXPECT_EQ(out[2 * i].byte, data[i]);
    EXPECT_EQ(d.stats().bytes_inserted, 200u);
  }
  {
    LinkDirection d(c, {.write_loss_probability = 1.0}, 1);
    d.write(0.0, data);
    d.write(0.1, data);
    EXPECT_TRUE(drain(d, 1.0).empty());
    EXPECT_EQ(d.stats().writes_lost, 2u);
  }
  {
    LinkConfig lossy = c;
    lossy.xbee.attempt_loss_probability = 1.0;
    LinkDirection d(lossy, {}, 1);
    d.write(0.0, data);
    EXPECT_TRUE(drain(d, 1.0).empty());
    EXPECT_EQ(d.stats().packets_lost, d.stats().packets);
    EXPECT_EQ(d.stats().rf_attempts, d.stats().packets * (1 + lossy.xbee.mac_retries));
  }
}

// 20 Hz frames of varying length with faults, advanced either finely or only at the writes.
std::vector<TimedByte> traffic(std::uint64_t seed, double advance_step) {
  LinkConfig c;
  c.xbee.attempt_loss_probability = 0.3;
  LinkDirection d(
      c, {.bit_flip_probability = 0.05, .insert_probability = 0.01, .delete_probability = 0.01},
      seed);
  std::vector<TimedByte> out;
  std::int64_t fine_steps = 0;  // advance_step apart, up to the next write
  for (int k = 0; k < 40; ++k) {
    const double t_write = 0.05 * k;
    if (advance_step > 0) {
      while (static_cast<double>(fine_steps) * advance_step < t_write) {
        d.advance_to(static_cast<double>(fine_steps++) * advance_step, out);
      }
    }
    d.write(t_write, bytes(20 + static_cast<std::size_t>(k % 7) * 9, static_cast<std::uint8_t>(k)));
  }
  d.advance_to(5.0, out);
  return out;
}

bool same(const std::vector<TimedByte>& a, const std::vector<TimedByte>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].t_s != b[i].t_s || a[i].byte != b[i].byte) return false;
  }
  return true;
}

TEST(Link, ResultIndependentOfAdvanceGranularityAndDeterministic) {
  const auto fine = traffic(3, 1e-4);
  const auto coarse = traffic(3, 0.0);
  EXPECT_TRUE(same(fine, coarse));
  EXPECT_TRUE(same(traffic(3, 0.0), coarse));
  EXPECT_FALSE(same(traffic(4, 0.0), coarse));
  EXPECT_GT(fine.size(), 500u);
}

TEST(Link, DirectionsAreIndependent) {
  LinkConfig c;
  c.downlink.bit_flip_probability = 1.0;
  LinkModel link(c, 1);
  link.uplink().write(0.0, bytes(20));
  link.downlink().write(0.0, bytes(20));
  std::vector<TimedByte> up, down;
  link.uplink().advance_to(1.0, up);
  link.downlink().advance_to(1.0, down);
  ASSERT_EQ(up.size(), 20u);
  ASSERT_EQ(down.size(), 20u);
  for (std::size_t i = 0; i < 20; ++i) {
    EXPECT_EQ(up[i].byte, i);
    EXPECT_NE(down[i].byte, i);
  }
  EXPECT_EQ(link.uplink().next_event_time(), std::numeric_limits<double>::infinity());
}

}  // namespace
}  // namespace hoverlink::sim
