// Mixer, thrust curve and PWM: exact inversion, bounds for any input, saturation that keeps the
// attitude differential, and the signs that tie the paper's torques to the airframe.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "hoverlink/shim/control.h"
#include "hoverlink/shim/mixer.h"
#include "shim_rig.hpp"

using shimtest::default_params;

namespace {

hl_mixer make_mixer(const std::array<float, HL_PARAM_COUNT>& p) {
  hl_mixer m{};
  EXPECT_EQ(hl_mixer_init(&m, p.data()), HL_PARAM_COUNT);
  return m;
}

// Body moment and collective of per-motor thrusts, straight from airframe.h's formulas
// (independent of the mixer's inverse).
struct Wrench {
  double u, mx, my, mz;
};
Wrench wrench_of(const std::array<float, HL_PARAM_COUNT>& p, const float thrust[4]) {
  const auto layout = static_cast<hl_mixer_layout>(static_cast<int>(p[HL_P_MIXER_LAYOUT]));
  Wrench w{0, 0, 0, 0};
  for (int i = 0; i < HL_MOTOR_COUNT; ++i) {
    hl_motor_geometry g{};
    EXPECT_EQ(hl_airframe_motor(layout, p[HL_P_ARM_LENGTH_M], i, &g), 0);
    w.u += thrust[i];
    w.mx += static_cast<double>(g.y_m) * thrust[i];
    w.my += -static_cast<double>(g.x_m) * thrust[i];
    w.mz += static_cast<double>(g.spin) * p[HL_P_YAW_MOMENT_RATIO] * thrust[i];
  }
  return w;
}

std::array<float, HL_PARAM_COUNT> plus_params() {
  auto p = default_params();
  p[HL_P_MIXER_LAYOUT] = 1.0f;
  return p;
}

}  // namespace

TEST(ShimMixer, ThrustCurveInverseIsExact) {
  // the lab curve, a linear one, a concave one and one that dips below idle before rising
  std::vector<std::array<float, 3>> curves = {
      {0.0576f, 0.5756f, 1.4383f}, {0.05f, 2.0f, 0.0f}, {0.0f, 3.0f, -1.0f}, {0.3f, -0.2f, 2.0f}};
  for (const auto& c : curves) {
    auto p = default_params();
    p[HL_P_THRUST_C0] = c[0];
    p[HL_P_THRUST_C1] = c[1];
    p[HL_P_THRUST_C2] = c[2];
    p[HL_P_THRUST_MAX_N] = std::min(8.0f, 4.0f * (c[0] + c[1] + c[2]) - 0.01f);
    if (p[HL_P_THRUST_MAX_N] <= p[HL_P_MASS_KG] * shimtest::kG) p[HL_P_MASS_KG] = 0.1f;
    const hl_mixer m = make_mixer(p);
    for (int k = 0; k <= 1000; ++k) {
      const float d = m.d_idle + (1.0f - m.d_idle) * static_cast<float>(k) / 1000.0f;
      const float t = hl_thrust_curve(&m, d);
      EXPECT_NEAR(hl_thrust_curve_inverse(&m, t), d, 2e-5f)
          << "curve " << c[0] << "," << c[1] << "," << c[2] << " d=" << d;
    }
    // outside the range: the ends
    EXPECT_FLOAT_EQ(hl_thrust_curve_inverse(&m, -5.0f), m.d_idle);
    EXPECT_FLOAT_EQ(hl_thrust_curve_inverse(&m, 1e6f), 1.0f);
    EXPECT_FLOAT_EQ(hl_thrust_curve_inverse(&m, std::nanf("")), m.d_idle);
  }
}

TEST(ShimMixer, PulseFromThrustMatchesTheCurve) {
  const auto p = default_params();
  const hl_mixer m = make_mixer(p);
  EXPECT_EQ(m.pwm_lo, 1100);
  EXPECT_EQ(m.pwm_hi, 2000);
  EXPECT_EQ(m.pwm_off, 1000);
  for (int pulse = 1100; pulse <= 2000; pulse += 7) {
    const float t = shimtest::thrust_of_pulse(p, static_cast<std::uint16_t>(pulse));
    EXPECT_EQ(hl_mixer_pulse_us(&m, t), pulse);
  }
}

TEST(ShimMixer, UnsaturatedMixReproducesTheWrench) {
  for (const auto& p : {default_params(), plus_params()}) {
    const hl_mixer m = make_mixer(p);
    const float moment[3] = {0.05f, -0.03f, 0.01f};
    hl_mix_result r{};
    hl_mixer_mix(&m, 5.0f, moment, &r);
    EXPECT_FALSE(r.collective_reduced);
    EXPECT_FALSE(r.clamped);
    const Wrench w = wrench_of(p, r.thrust_n);
    EXPECT_NEAR(w.u, 5.0, 1e-5);
    EXPECT_NEAR(w.mx, 0.05, 1e-6);
    EXPECT_NEAR(w.my, -0.03, 1e-6);
    EXPECT_NEAR(w.mz, 0.01, 1e-6);
  }
}

TEST(ShimMixer, PulsesStayWithinIdleAndMaxForAnyInput) {
  const float inf = std::numeric_limits<float>::infinity();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float specials[] = {0.0f,
                            -0.0f,
                            1e-30f,
                            -1e30f,
                            1e30f,
                            inf,
                            -inf,
                            nan,
                            std::numeric_limits<float>::max(),
                            -std::numeric_limits<float>::max(),
                            std::numeric_limits<float>::denorm_min()};
  std::mt19937 rng(12345);
  std::uniform_real_distribution<float> wide(-100.0f, 100.0f);
  std::uniform_real_distribution<float> moment(-2.0f, 2.0f);
  std::uniform_int_distribution<int> pick(0, 3);
  std::uniform_int_distribution<std::size_t> special(0, sizeof specials / sizeof specials[0] - 1);
  for (const auto& p : {default_params(), plus_params()}) {
    const hl_mixer m = make_mixer(p);
    for (int k = 0; k < 20000; ++k) {
      // one value in four is a special one (zero, huge, infinite, NaN, denormal)
      auto value = [&](std::uniform_real_distribution<float>& d) {
        return pick(rng) == 0 ? specials[special(rng)] : d(rng);
      };
      const float u = value(wide);
      const float mo[3] = {value(moment), value(moment), value(moment)};
      hl_mix_result r{};
      hl_mixer_mix(&m, u, mo, &r);
      std::uint16_t pulse[4];
      hl_mixer_pulses(&m, &r, pulse);
      const bool finite =
          std::isfinite(u) && std::isfinite(mo[0]) && std::isfinite(mo[1]) && std::isfinite(mo[2]);
      for (int i = 0; i < 4; ++i) {
        ASSERT_GE(pulse[i], 1100) << u << " " << mo[0] << " " << mo[1] << " " << mo[2];
        ASSERT_LE(pulse[i], 2000) << u << " " << mo[0] << " " << mo[1] << " " << mo[2];
        ASSERT_GE(r.thrust_n[i], m.t_idle_n);
        ASSERT_LE(r.thrust_n[i], m.t_max_n);
        if (!finite) {
          ASSERT_EQ(pulse[i], 1100);  // non-finite: idle, flagged
        }
      }
      if (!finite) {
        ASSERT_TRUE(r.non_finite);
      }
    }
  }
}

TEST(ShimMixer, SaturationGivesUpCollectiveAndKeepsTheDifferential) {
  std::mt19937 rng(777);
  std::uniform_real_distribution<float> mom(-0.08f, 0.08f);
  std::uniform_real_distribution<float> coll(6.0f, 50.0f);
  auto x = default_params();
  x[HL_P_THRUST_MAX_N] = 8.28f;  // the four motors' full thrust: the collective can saturate them
  auto plus = x;
  plus[HL_P_MIXER_LAYOUT] = 1.0f;
  for (const auto& p : {x, plus}) {
    const hl_mixer m = make_mixer(p);
    int saturated = 0;
    for (int k = 0; k < 5000; ++k) {
      const float mo[3] = {mom(rng), mom(rng), mom(rng) * 0.2f};
      const float u = coll(rng);
      hl_mix_result sat{}, ref{};
      hl_mixer_mix(&m, u, mo, &sat);
      // the differential alone, at a collective low enough to need no saturation
      hl_mixer_mix(&m, 4.0f, mo, &ref);
      ASSERT_FALSE(ref.collective_reduced);
      ASSERT_FALSE(ref.clamped);
      const float hi = *std::max_element(ref.thrust_n, ref.thrust_n + 4);
      const float lo = *std::min_element(ref.thrust_n, ref.thrust_n + 4);
      const float u_eff = std::min(u, m.collective_max_n);
      if (u_eff / 4.0f + (hi - 1.0f) <= m.t_max_n) continue;  // fits: nothing to give up
      ASSERT_TRUE(sat.collective_reduced);
      if (hi - lo > m.t_max_n - m.t_idle_n) continue;  // cannot be kept: clamped, tested above
      ++saturated;
      // top motor at max; every difference kept, so the body moment is the commanded one
      EXPECT_NEAR(*std::max_element(sat.thrust_n, sat.thrust_n + 4), m.t_max_n, 1e-5f);
      for (int i = 1; i < 4; ++i) {
        EXPECT_NEAR(sat.thrust_n[i] - sat.thrust_n[0], ref.thrust_n[i] - ref.thrust_n[0], 2e-5f);
      }
      EXPECT_FALSE(sat.clamped);
      const Wrench w = wrench_of(p, sat.thrust_n);
      EXPECT_NEAR(w.mx, mo[0], 1e-5);
      EXPECT_NEAR(w.my, mo[1], 1e-5);
      EXPECT_NEAR(w.mz, mo[2], 1e-5);
      EXPECT_LT(w.u, u_eff);  // the collective gave way
    }
    EXPECT_GT(saturated, 1000);
  }
}

TEST(ShimMixer, LowCollectiveIsNotRaisedToMakeRoom) {
  // without airmode: at zero collective a moment is had only down to idle; the motors above
  // idle carry exactly their share of the differential, nothing is added to make room
  const auto p = default_params();
  const hl_mixer m = make_mixer(p);
  const float mo[3] = {0.1f, 0.0f, 0.0f};
  hl_mix_result r{};
  hl_mixer_mix(&m, 0.0f, mo, &r);
  EXPECT_TRUE(r.clamped);
  EXPECT_FALSE(r.collective_reduced);
  const float share = 0.1f / (4.0f * 0.70710678f * p[HL_P_ARM_LENGTH_M]);
  for (int i = 0; i < 4; ++i) {
    hl_motor_geometry g{};
    hl_airframe_motor(HL_MIXER_X, p[HL_P_ARM_LENGTH_M], i, &g);
    if (g.y_m > 0) {
      EXPECT_NEAR(r.thrust_n[i], share, 1e-5f);
    } else {
      EXPECT_FLOAT_EQ(r.thrust_n[i], m.t_idle_n);
    }
  }
  EXPECT_LT(wrench_of(p, r.thrust_n).mx, 0.1);
}

// Positive tau_phi must give a body moment along -x, tau_theta along -y, tau_psi along +z
// (hoverlink/conventions.h), realised by the motors that airframe.h says produce it.
TEST(ShimMixer, PaperTorqueSignsReachTheRightMotors) {
  for (const auto& p : {default_params(), plus_params()}) {
    const hl_mixer m = make_mixer(p);
    const float J[3] = {p[HL_P_INERTIA_XX], p[HL_P_INERTIA_YY], p[HL_P_INERTIA_ZZ]};
    const float zero3[3] = {0, 0, 0};
    const auto layout = static_cast<hl_mixer_layout>(static_cast<int>(p[HL_P_MIXER_LAYOUT]));
    for (int axis = 0; axis < 3; ++axis) {
      float tau[3] = {0, 0, 0};
      tau[axis] = 5.0f;
      float moment[3];
      hl_body_moment(J, 0.0f, 0.0f, zero3, zero3, tau, moment);
      hl_mix_result r{}, hover{};
      hl_mixer_mix(&m, 5.0f, moment, &r);
      hl_mixer_mix(&m, 5.0f, zero3, &hover);
      const Wrench w = wrench_of(p, r.thrust_n);
      const double expect[3] = {axis == 0 ? -J[0] * 5.0 : 0.0, axis == 1 ? -J[1] * 5.0 : 0.0,
                                axis == 2 ? J[2] * 5.0 : 0.0};
      EXPECT_NEAR(w.mx, expect[0], 1e-6) << "layout " << layout << " axis " << axis;
      EXPECT_NEAR(w.my, expect[1], 1e-6) << "layout " << layout << " axis " << axis;
      EXPECT_NEAR(w.mz, expect[2], 1e-6) << "layout " << layout << " axis " << axis;
      // which motors go up: the ones whose geometry produces the wanted moment
      for (int i = 0; i < 4; ++i) {
        hl_motor_geometry g{};
        hl_airframe_motor(layout, p[HL_P_ARM_LENGTH_M], i, &g);
        const float lever = axis == 0 ? g.y_m : axis == 1 ? -g.x_m : g.spin;
        const float want = axis == 2 ? 1.0f : -1.0f;  // sign of the wanted moment
        const float delta = r.thrust_n[i] - hover.thrust_n[i];
        if (std::fabs(lever) < 1e-6f) {
          EXPECT_NEAR(delta, 0.0f, 1e-5f);
        } else if (lever * want > 0) {
          EXPECT_GT(delta, 0.0f) << "motor " << i << " axis " << axis << " layout " << layout;
        } else {
          EXPECT_LT(delta, 0.0f) << "motor " << i << " axis " << axis << " layout " << layout;
        }
      }
    }
  }
  // spelled out for the X layout: +tau_phi raises the right-hand motors 2 and 3, +tau_theta the
  // front motors 0 and 3, +tau_psi the clockwise motors 0 and 2
  const auto p = default_params();
  const hl_mixer m = make_mixer(p);
  const float J[3] = {p[HL_P_INERTIA_XX], p[HL_P_INERTIA_YY], p[HL_P_INERTIA_ZZ]};
  const float zero3[3] = {0, 0, 0};
  const int up[3][2] = {{2, 3}, {0, 3}, {0, 2}};
  for (int axis = 0; axis < 3; ++axis) {
    float tau[3] = {0, 0, 0};
    tau[axis] = 5.0f;
    float moment[3];
    hl_body_moment(J, 0.0f, 0.0f, zero3, zero3, tau, moment);
    hl_mix_result r{};
    hl_mixer_mix(&m, 5.0f, moment, &r);
    for (int i = 0; i < 4; ++i) {
      const bool raised = i == up[axis][0] || i == up[axis][1];
      EXPECT_EQ(r.thrust_n[i] > 1.25f, raised) << "axis " << axis << " motor " << i;
    }
  }
}

TEST(ShimMixer, InitRefusesImpossibleSets) {
  hl_mixer m{};
  auto p = default_params();
  p[HL_P_MIXER_LAYOUT] = 2.0f;
  EXPECT_EQ(hl_mixer_init(&m, p.data()), static_cast<unsigned>(HL_P_MIXER_LAYOUT));
  p = default_params();
  p[HL_P_PWM_IDLE_US] = 900.0f;
  EXPECT_EQ(hl_mixer_init(&m, p.data()), static_cast<unsigned>(HL_P_PWM_IDLE_US));
  p = default_params();
  p[HL_P_PWM_MAX_US] = 1100.0f;
  EXPECT_EQ(hl_mixer_init(&m, p.data()), static_cast<unsigned>(HL_P_PWM_MAX_US));
  p = default_params();
  p[HL_P_THRUST_C1] = -3.0f;  // decreasing
  EXPECT_EQ(hl_mixer_init(&m, p.data()), static_cast<unsigned>(HL_P_THRUST_C1));
  p = default_params();
  p[HL_P_THRUST_C0] = -1.0f;  // negative at idle
  EXPECT_EQ(hl_mixer_init(&m, p.data()), static_cast<unsigned>(HL_P_THRUST_C0));
}
