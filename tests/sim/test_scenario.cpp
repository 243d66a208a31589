// The whole simulated loop on the paper's crosswind scenario (stand-in controller): plausible
// physics end to end, and a seeded batch run is bitwise reproducible.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "scenario_loop.hpp"
#include "sim_test_util.hpp"

namespace hoverlink::sim {
namespace {

TEST(Scenario, PaperCrosswindHoverIsPlausibleAndReproducible) {
  const VehicleParams v = testing::default_vehicle();
  const SimConfig c = load_sim_config(std::string(HOVERLINK_SOURCE_DIR) + "/config/sim.json");
  const auto a = testing::run_paper_scenario(v, c, 200.0);
  EXPECT_EQ(a.steps, 200000u);
  EXPECT_EQ(a.imu_samples, 40001u);  // t = 0, 0.005, ..., 200
  EXPECT_GE(a.mocap_frames, 19999u);
  EXPECT_EQ(a.uplink_bytes, 4000u * 40u);
  EXPECT_EQ(a.downlink_bytes, 2000u * 30u);
  EXPECT_NEAR(a.mean_z_before_wind, 0.3, 0.01);
  // Wind toward +x: the vehicle leans into it, thrust toward -x, theta > 0.
  const double theta_deg = a.mean_theta_in_wind * 180.0 / std::numbers::pi;
  EXPECT_GT(theta_deg, 2.0);
  EXPECT_LT(theta_deg, 20.0);
  EXPECT_LT(a.max_abs_x_in_wind, 0.5);
  std::printf("  mean pitch in the 4.3 m/s crosswind: %.2f deg, max |x| %.3f m\n", theta_deg,
              a.max_abs_x_in_wind);

  const auto b = testing::run_paper_scenario(v, c, 200.0);
  const auto& s = a.final_state;
  const auto& t = b.final_state;
  EXPECT_TRUE(testing::bitwise_equal(s, t));
}

}  // namespace
}  // namespace hoverlink::sim
