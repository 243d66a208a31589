// PARAMS over the real link: pages staged and acknowledged one by one, a complete consistent
// generation applied at once (never a mix), refusals with the right status and slot.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>

#include "shim_rig.hpp"

using shimtest::default_params;
using shimtest::Rig;

namespace {

void send_page(Rig& rig, std::uint8_t gen, std::uint8_t page,
               const std::array<float, HL_PARAM_COUNT>& p, std::uint8_t count = HL_PARAM_PAGES) {
  rig.feed(rig.set_page_frame(gen, page, p, count));
  rig.tick();
  rig.tick();
}

// Bit for bit: the shim must hold exactly what went over the wire.
bool same_set(const float* a, const std::array<float, HL_PARAM_COUNT>& b) {
  return std::equal(b.begin(), b.end(), a, [](float x, float y) {
    return std::bit_cast<std::uint32_t>(x) == std::bit_cast<std::uint32_t>(y);
  });
}

}  // namespace

TEST(ShimParams, EachPageIsStagedAndAcknowledgedThenTheSetApplied) {
  Rig rig;
  ASSERT_TRUE(rig.connect());
  const auto p = default_params();
  for (std::uint8_t page = 0; page < HL_PARAM_PAGES; ++page) {
    send_page(rig, 7, page, p);
    const auto acks = rig.acks();
    ASSERT_EQ(acks.size(), page + 1u);
    const hl_params_ack& a = acks.back();
    EXPECT_EQ(a.generation, 7);
    EXPECT_EQ(a.page, page);
    EXPECT_EQ(a.received_mask, (1u << (page + 1)) - 1u);
    EXPECT_EQ(a.bad_slot, HL_ACK_NO_SLOT);
    if (page + 1u < HL_PARAM_PAGES) {
      EXPECT_EQ(a.status, HL_ACK_STAGED);
      EXPECT_EQ(rig.shim().cfg.generation, 0);  // nothing in force before the last page
    } else {
      EXPECT_EQ(a.status, HL_ACK_APPLIED);
    }
  }
  EXPECT_EQ(rig.shim().cfg.generation, 7);
  EXPECT_TRUE(same_set(rig.shim().cfg.p, p));
  EXPECT_EQ(rig.shim().counters.params_applied, 1u);
  // pages may arrive in any order
  Rig rig2;
  ASSERT_TRUE(rig2.connect());
  for (std::uint8_t page : {3, 0, 5, 1, 4, 2}) send_page(rig2, 9, page, p);
  EXPECT_EQ(rig2.acks().back().status, HL_ACK_APPLIED);
  EXPECT_EQ(rig2.shim().cfg.generation, 9);
}

TEST(ShimParams, TheSetInForceIsNeverAMixOfTwoGenerations) {
  Rig rig;
  ASSERT_TRUE(rig.connect());
  const auto p1 = default_params();
  ASSERT_TRUE(rig.upload(p1, 1));
  auto p2 = p1;
  p2[HL_P_ATT_KP_ROLL] = 33.0f;      // page 1
  p2[HL_P_MASS_KG] = 0.55f;          // page 3
  p2[HL_P_RADIO_SCALE_ROLL] = 1.0f;  // page 5
  for (std::uint8_t page = 0; page < 5; ++page) {
    send_page(rig, 2, page, p2);
    EXPECT_EQ(rig.shim().cfg.generation, 1);
    EXPECT_TRUE(same_set(rig.shim().cfg.p, p1)) << "after page " << int(page);
  }
  // a page of a third generation discards generation 2's staged pages
  auto p3 = p1;
  p3[HL_P_TELEMETRY_RATE_HZ] = 25.0f;
  send_page(rig, 3, 0, p3);
  EXPECT_EQ(rig.acks().back().received_mask, 1u);
  send_page(rig, 2, 5, p2);  // generation 2's last page no longer completes anything
  EXPECT_EQ(rig.acks().back().status, HL_ACK_STAGED);
  EXPECT_EQ(rig.acks().back().received_mask, 1u << 5);
  EXPECT_TRUE(same_set(rig.shim().cfg.p, p1));
  // generation 2 complete again: applied whole
  for (std::uint8_t page = 0; page < 5; ++page) send_page(rig, 2, page, p2);
  EXPECT_EQ(rig.acks().back().status, HL_ACK_APPLIED);
  EXPECT_EQ(rig.shim().cfg.generation, 2);
  EXPECT_TRUE(same_set(rig.shim().cfg.p, p2));
}

TEST(ShimParams, OutOfRangeValuesAreRefusedWithTheirSlot) {
  Rig rig;
  ASSERT_TRUE(rig.connect());
  auto p = default_params();
  p[HL_P_TILT_LIMIT] = 2.0f;  // range 0.05 .. 1.4
  send_page(rig, 4, 0, p);
  send_page(rig, 4, 1, p);
  const hl_params_ack a = rig.acks().back();
  EXPECT_EQ(a.status, HL_ACK_OUT_OF_RANGE);
  EXPECT_EQ(a.bad_slot, HL_P_TILT_LIMIT);
  EXPECT_EQ(a.page, 1);
  EXPECT_EQ(a.received_mask, 1u);  // page 1 not staged
  // a reserved slot that is not zero
  p = default_params();
  p[HL_P_RESERVED_38] = 1.0f;
  send_page(rig, 4, 4, p);
  EXPECT_EQ(rig.acks().back().status, HL_ACK_OUT_OF_RANGE);
  EXPECT_EQ(rig.acks().back().bad_slot, HL_P_RESERVED_38);
  // the rest of the generation cannot complete it
  p = default_params();
  for (std::uint8_t page : {2, 3, 5}) send_page(rig, 4, page, p);
  EXPECT_EQ(rig.acks().back().status, HL_ACK_STAGED);
  EXPECT_EQ(rig.shim().cfg.generation, 0);
  EXPECT_EQ(rig.shim().counters.params_refused, 2u);
}

TEST(ShimParams, InconsistentSetsAreRefusedAndNothingChanges) {
  Rig rig;
  ASSERT_TRUE(rig.connect());
  const auto good = default_params();
  ASSERT_TRUE(rig.upload(good, 1));
  struct Case {
    int slot;
    float value;
    int expect_slot;
  };
  // protocol cross-checks (idle below off; collective limit beyond the motors), then the shim's
  // own (a descent loop with zero gain cannot descend)
  const Case cases[] = {{HL_P_PWM_IDLE_US, 950.0f, HL_P_PWM_IDLE_US},
                        {HL_P_THRUST_MAX_N, 9.0f, HL_P_THRUST_MAX_N},
                        {HL_P_DESCENT_VEL_GAIN, 0.0f, HL_P_DESCENT_VEL_GAIN}};
  std::uint8_t gen = 2;
  for (const Case& c : cases) {
    auto p = good;
    p[static_cast<std::size_t>(c.slot)] = c.value;
    for (std::uint8_t page = 0; page < HL_PARAM_PAGES; ++page) send_page(rig, gen, page, p);
    const hl_params_ack a = rig.acks().back();
    EXPECT_EQ(a.status, HL_ACK_INCONSISTENT) << "slot " << c.slot;
    EXPECT_EQ(a.bad_slot, c.expect_slot);
    EXPECT_EQ(rig.shim().cfg.generation, 1);
    EXPECT_TRUE(same_set(rig.shim().cfg.p, good));
    ++gen;
  }
}

TEST(ShimParams, BadPagesAreRefused) {
  Rig rig;
  ASSERT_TRUE(rig.connect());
  const auto p = default_params();
  send_page(rig, 5, 0, p, 5);  // wrong page count
  EXPECT_EQ(rig.acks().back().status, HL_ACK_BAD_PAGE);
  float values[8] = {};
  rig.feed(rig.params_frame(5, 6, values));  // page index beyond the set
  rig.tick();
  rig.tick();
  EXPECT_EQ(rig.acks().back().status, HL_ACK_BAD_PAGE);
  EXPECT_EQ(rig.acks().back().page, 6);
  EXPECT_EQ(rig.acks().size(), 2u);
}

TEST(ShimParams, AResentPageOfTheSetInForceIsAcknowledgedNotReapplied) {
  Rig rig;
  ASSERT_TRUE(rig.connect());
  const auto p = default_params();
  ASSERT_TRUE(rig.upload(p, 3));
  send_page(rig, 3, 5, p);  // the ground did not see the APPLIED and resends
  EXPECT_EQ(rig.acks().back().status, HL_ACK_APPLIED);
  EXPECT_EQ(rig.acks().back().received_mask, 0x3Fu);
  EXPECT_EQ(rig.shim().counters.params_applied, 1u);
  auto q = p;
  q[HL_P_TELEMETRY_RATE_HZ] = 30.0f;  // same generation, other values: refused
  send_page(rig, 3, 5, q);
  EXPECT_EQ(rig.acks().back().status, HL_ACK_INCONSISTENT);
  EXPECT_EQ(rig.acks().back().bad_slot, HL_P_TELEMETRY_RATE_HZ);
  EXPECT_TRUE(same_set(rig.shim().cfg.p, p));
}

TEST(ShimParams, AppliedSetDrivesTheConfiguration) {
  Rig rig;
  ASSERT_TRUE(rig.connect());
  auto p = default_params();
  p[HL_P_LINK_TIMEOUT_S] = 0.25f;
  p[HL_P_PWM_OFF_US] = 950.0f;
  ASSERT_TRUE(rig.upload(p, 1));
  EXPECT_EQ(rig.shim().cfg.link_timeout_ms, 250u);
  EXPECT_EQ(rig.shim().cfg.psi_period_ms, 50u);
  for (auto pulse : rig.pwm()) EXPECT_EQ(pulse, 950);  // the new off pulse at once
}
