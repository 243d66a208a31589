// Batch mode end to end: the scenario files, the closed loop with the real shim, the NatNet and
// protocol bytes and the ground station's own code, faults, the flight log and determinism.
// Every run is seeded; the figures printed here are the ones in daemon/sim/README.md.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "batch_util.hpp"

namespace hoverlink::sim {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::run_scenario;
using testing::setup_of;

const json& window(const BatchResult& r, const std::string& name) {
  return r.summary["tracking"]["windows"][name];
}
double mean_of(const json& w, int axis) {
  return w["mean_m"][axis].get<double>();
}
double rms_of(const json& w, int axis) {
  return w["rms_m"][axis].get<double>();
}
double max_of(const json& w, int axis) {
  return w["max_abs_m"][axis].get<double>();
}

bool has_event(const BatchResult& r, const std::string& text) {
  for (const auto& e : r.events) {
    if (e.what.find(text) != std::string::npos) {
      return true;
    }
  }
  return false;
}
double event_time(const BatchResult& r, const std::string& text) {
  for (const auto& e : r.events) {
    if (e.what.find(text) != std::string::npos) {
      return e.t_s;
    }
  }
  return -1.0;
}

// Nothing bad on the wire or in the mocap path of a fault-free run.
void expect_clean_links(const BatchResult& r) {
  const auto& g = r.summary["link"]["ground"];
  EXPECT_EQ(g["sessions"].get<int>(), 1);
  EXPECT_TRUE(g["params_applied"].get<bool>());
  EXPECT_EQ(g["rx_crc_failures"].get<int>(), 0);
  EXPECT_EQ(g["rx_auth_failures"].get<int>(), 0);
  EXPECT_EQ(g["rx_gaps"].get<int>(), 0);
  EXPECT_EQ(r.summary["link"]["vehicle"]["bad_command"].get<int>(), 0);
  EXPECT_EQ(r.summary["mocap"]["natnet_parse_errors"].get<int>(), 0);
  EXPECT_EQ(r.summary["mocap"]["estimator_rejected"].get<int>(), 0);
}

// ---- scenario files -----------------------------------------------------------------------------

TEST(BatchScenario, EveryScenarioFileParses) {
  int n = 0;
  for (const auto& entry : fs::directory_iterator(testing::config_dir() + "/scenarios")) {
    if (entry.path().extension() != ".json") {
      continue;
    }
    SCOPED_TRACE(entry.path().string());
    const Scenario sc = load_scenario(entry.path().string());
    EXPECT_FALSE(sc.actions.empty());
    EXPECT_GT(sc.duration_s, 0.0);
    const BatchSetup setup = make_batch_setup(testing::config_dir(), sc);
    EXPECT_EQ(setup.scenario.name, entry.path().stem().string());
    ++n;
  }
  EXPECT_GE(n, 5);
  const BatchSetup crosswind = setup_of("paper-crosswind");
  EXPECT_DOUBLE_EQ(crosswind.sim.wind.crosswind.speed_m_s, 4.3);
  EXPECT_DOUBLE_EQ(crosswind.sim.wind.crosswind.window.start_s, 50.0);
  EXPECT_DOUBLE_EQ(crosswind.sim.wind.crosswind.window.end_s, 150.0);
  EXPECT_DOUBLE_EQ(crosswind.scenario.duration_s, 200.0);
  EXPECT_FALSE(setup_of("paper-hover").sim.wind.crosswind.enabled);
  const BatchSetup dropout = setup_of("mocap-dropout");
  ASSERT_EQ(dropout.scenario.faults.mocap_dropouts.size(), 1U);
  EXPECT_DOUBLE_EQ(dropout.scenario.faults.mocap_dropouts[0].end_s -
                       dropout.scenario.faults.mocap_dropouts[0].start_s,
                   1.0);
  const BatchSetup cut = setup_of("link-cut");
  EXPECT_EQ(cut.scenario.faults.uplink_cuts.size(), 1U);
  EXPECT_EQ(cut.scenario.faults.downlink_cuts.size(), 1U);
}

TEST(BatchScenario, UnknownKeysAndBadValuesAreErrorsNamingThePath) {
  auto error_of = [](const json& patch) {
    try {
      (void)setup_of("demo", patch);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error_of({{"scenario", {{"durration_s", 3}}}}).find("/scenario/durration_s"),
            std::string::npos);
  EXPECT_NE(
      error_of({{"sim", {{"wind", {{"crosswnd", json::object()}}}}}}).find("/sim/wind/crosswnd"),
      std::string::npos);
  EXPECT_NE(error_of({{"control", {{"controller", "mpc"}}}}).find("/control/controller"),
            std::string::npos);
  EXPECT_NE(error_of({{"scenario", {{"actions", {{{"do", "flip"}, {"at_s", 1}}}}}}}).find("do"),
            std::string::npos);
  EXPECT_NE(error_of({{"scenario", {{"actions", {{{"do", "land"}}}}}}}).find("at_s"),
            std::string::npos);
  EXPECT_NE(error_of({{"scenario", {{"natnet_version", "5.0"}}}}).find("natnet_version"),
            std::string::npos);
  EXPECT_NE(error_of({{"extra_section", json::object()}}).find("/extra_section"),
            std::string::npos);
  EXPECT_NE(error_of({{"scenario", {{"faults", {{"byte_error_rate", 0.001}}}}},
                      {"sim", {{"link", {{"uplink", {{"bit_flip_probability", 0.01}}}}}}}})
                .find("byte_error_rate"),
            std::string::npos);
}

TEST(BatchScenario, OverridesWinOverTheScenario) {
  RunOverrides o;
  o.controller = control::ControllerKind::pid;
  o.seed = 42;
  o.estimator_filter = estimation::FilterKind::finite_difference;
  const BatchSetup s = setup_of("paper-hover", {}, o);
  EXPECT_EQ(s.flight.control.controller, control::ControllerKind::pid);
  EXPECT_EQ(s.sim.seed, 42U);
  EXPECT_EQ(s.flight.estimation.filter, estimation::FilterKind::finite_difference);
  EXPECT_EQ(batch_log_stem(s), "paper-hover-pid-finite_difference-seed42");
  const BatchSetup e = setup_of("demo", {{"scenario", {{"faults", {{"byte_error_rate", 0.001}}}}}});
  EXPECT_DOUBLE_EQ(e.sim.link.uplink.bit_flip_probability, 0.001);
  EXPECT_DOUBLE_EQ(e.sim.link.downlink.bit_flip_probability, 0.001);
}

// ---- the closed loop ----------------------------------------------------------------------------

TEST(BatchClosedLoop, PaperHoverReachesAndHoldsThreeCentimetres) {
  BatchRunner runner(setup_of("paper-hover"));
  // Step by step: when the vehicle last left 0.3 m +- 3 cm before the landing at 55 s.
  double last_outside = -1.0;
  double max_xy = 0.0;
  while (runner.time() < 55.0) {
    runner.step();
    if (runner.core().mode() != ground::Mode::flying) {
      continue;
    }
    const Eigen::Vector3d p = runner.vehicle().true_pivot_position();
    if (std::abs(p.z() - 0.3) > 0.03) {
      last_outside = runner.time();
    }
    if (runner.time() > 20.0) {
      max_xy = std::max(max_xy, p.head<2>().norm());
    }
  }
  while (runner.time() < runner.setup().scenario.duration_s) {
    runner.step();
  }
  const json s = runner.summary();
  std::printf(
      "  hover: within 0.3 m +- 3 cm from t = %.2f s on; 20..55 s: rms (%.1f, %.1f, %.1f) mm, "
      "max |e| (%.1f, %.1f, %.1f) mm, max horizontal distance %.1f mm\n",
      last_outside, 1e3 * s["tracking"]["windows"]["hover"]["rms_m"][0].get<double>(),
      1e3 * s["tracking"]["windows"]["hover"]["rms_m"][1].get<double>(),
      1e3 * s["tracking"]["windows"]["hover"]["rms_m"][2].get<double>(),
      1e3 * s["tracking"]["windows"]["hover"]["max_abs_m"][0].get<double>(),
      1e3 * s["tracking"]["windows"]["hover"]["max_abs_m"][1].get<double>(),
      1e3 * s["tracking"]["windows"]["hover"]["max_abs_m"][2].get<double>(), 1e3 * max_xy);
  EXPECT_GT(last_outside, 1.0);   // it took off
  EXPECT_LT(last_outside, 20.0);  // and settled (the paper's z weights: a 7 s time constant)
  const auto& w = s["tracking"]["windows"]["hover"];
  EXPECT_LT(max_of(w, 2), 0.03);
  EXPECT_LT(std::abs(mean_of(w, 2)), 0.01);
  EXPECT_LT(rms_of(w, 0), 0.025);
  EXPECT_LT(rms_of(w, 1), 0.025);
  EXPECT_LT(max_xy, 0.06);
  EXPECT_LT(s["outcome"]["max_tilt_deg"].get<double>(), 6.0);  // no attitude limit cycle
  // Landed at the end: the vehicle detects its touchdown (the ground lowers the thrust after
  // its landing ramp), then disarms.
  EXPECT_TRUE(s["outcome"]["on_ground"].get<bool>());
  EXPECT_TRUE(std::any_of(runner.events().begin(), runner.events().end(), [](const BatchEvent& e) {
    return e.what.find("vehicle: FLYING -> LANDED (touchdown)") != std::string::npos;
  }));
  EXPECT_EQ(s["outcome"]["ground_mode"], "disarmed");
  for (const auto& td : s["outcome"]["touchdowns"]) {
    EXPECT_GT(td["vertical_speed_mps"].get<double>(), -0.5);
  }
  BatchResult r;
  r.summary = s;
  r.events = runner.events();
  expect_clean_links(r);
  EXPECT_GT(s["link"]["ground"]["commands_sent"].get<int>(), 1100);
  EXPECT_LT(s["link"]["ground"]["rtt_mean_ms"].get<double>(), 80.0);
}

TEST(BatchClosedLoop, CrosswindOicRemovesTheSteadyStateErrorLqrKeepsOne) {
  RunOverrides lqr;
  lqr.controller = control::ControllerKind::lqr;
  RunOverrides pid;
  pid.controller = control::ControllerKind::pid;
  const BatchResult o = run_scenario("paper-crosswind");
  const BatchResult l = run_scenario("paper-crosswind", {}, lqr);
  const BatchResult p = run_scenario("paper-crosswind", {}, pid);
  std::printf(
      "  4.3 m/s crosswind toward +x, 110..150 s: mean error x / z (mm), rms x (mm), max |x| in "
      "50..80 s (mm); energy\n");
  for (const auto* r : {&o, &l, &p}) {
    const auto& ws = window(*r, "wind_steady");
    const auto& e = r->summary["energy"];
    std::printf(
        "  %-4s mean x %8.1f  z %8.1f   rms x %7.1f   onset max x %7.1f   shaft %.0f J  "
        "sum u^2 T %.1f  sum (u-mg)^2 T %.2f  sum tau^2 T %.0f  paper %.1f J s\n",
        r->summary["controller"].get<std::string>().c_str(), 1e3 * mean_of(ws, 0),
        1e3 * mean_of(ws, 2), 1e3 * rms_of(ws, 0), 1e3 * max_of(window(*r, "wind_onset"), 0),
        e["rotor_shaft_energy_J"].get<double>(), e["control_effort"]["sum_u2_T_N2s"].get<double>(),
        e["control_effort"]["sum_u_minus_mg_2_T_N2s"].get<double>(),
        e["control_effort"]["sum_tau2_T_rad2_s3"].get<double>(),
        e["paper_metric"]["integral_J_s"].get<double>());
  }
  // OIC: the integrator takes the offset out; the vehicle leans into the wind.
  EXPECT_LT(std::abs(mean_of(window(o, "wind_steady"), 0)), 0.01);
  EXPECT_LT(std::abs(mean_of(window(o, "wind_steady"), 1)), 0.01);
  EXPECT_LT(std::abs(mean_of(window(o, "before_wind"), 0)), 0.01);
  // Plain LQR: a steady offset downwind (+x) of the order of k_theta d / (g k_x).
  EXPECT_GT(mean_of(window(l, "wind_steady"), 0), 0.3);
  EXPECT_LT(std::abs(mean_of(window(l, "before_wind"), 0)), 0.03);
  // PID: integral action too.
  EXPECT_LT(std::abs(mean_of(window(p, "wind_steady"), 0)), 0.01);
  for (const auto* r : {&o, &l, &p}) {
    EXPECT_TRUE(r->summary["outcome"]["on_ground"].get<bool>());
    EXPECT_LT(r->summary["outcome"]["max_tilt_deg"].get<double>(), 30.0);
  }
  expect_clean_links(o);
  expect_clean_links(p);
}

TEST(BatchClosedLoop, KalmanFilterVersusFiniteDifference) {
  RunOverrides fd;
  fd.estimator_filter = estimation::FilterKind::finite_difference;
  std::printf("  estimator in the closed loop (OIC): rms error (mm) x, y, z; effort\n");
  for (const std::string scenario : {"paper-hover", "paper-crosswind"}) {
    const std::string win = scenario == "paper-hover" ? "hover" : "wind_steady";
    const BatchResult k = run_scenario(scenario);
    const BatchResult f = run_scenario(scenario, {}, fd);
    for (const auto* r : {&k, &f}) {
      const auto& w = window(*r, win);
      const auto& e = r->summary["energy"]["control_effort"];
      std::printf(
          "  %-16s %-18s rms (%6.1f, %6.1f, %6.1f)  max (%6.1f, %6.1f, %6.1f)  sum u^2 T %.1f  "
          "sum (u-mg)^2 T %.3f  sum tau^2 T %.0f  shaft %.0f J\n",
          fmt::format("{}/{}", scenario, win).c_str(),
          r->summary["estimator_filter"].get<std::string>().c_str(), 1e3 * rms_of(w, 0),
          1e3 * rms_of(w, 1), 1e3 * rms_of(w, 2), 1e3 * max_of(w, 0), 1e3 * max_of(w, 1),
          1e3 * max_of(w, 2), e["sum_u2_T_N2s"].get<double>(),
          e["sum_u_minus_mg_2_T_N2s"].get<double>(), e["sum_tau2_T_rad2_s3"].get<double>(),
          r->summary["energy"]["rotor_shaft_energy_J"].get<double>());
      EXPECT_TRUE(r->summary["outcome"]["on_ground"].get<bool>());  // both fly and land
    }
    // The Kalman filter's smoother rates: less horizontal error and much less torque activity.
    const auto& wk = window(k, win);
    const auto& wf = window(f, win);
    EXPECT_LT(rms_of(wk, 0), rms_of(wf, 0));
    EXPECT_LT(rms_of(wk, 1), rms_of(wf, 1));
    EXPECT_LT(k.summary["energy"]["control_effort"]["sum_tau2_T_rad2_s3"].get<double>(),
              f.summary["energy"]["control_effort"]["sum_tau2_T_rad2_s3"].get<double>());
  }
}

// ---- faults -------------------------------------------------------------------------------------

TEST(BatchFaults, MocapDropoutHoldsThenTheVehiclesFailsafeLandsIt) {
  const BatchResult r = run_scenario("mocap-dropout");
  const double hold = event_time(r, "flying -> mocap_hold");
  const double give_up = event_time(r, "mocap_hold -> failsafe_landing");
  const double failsafe = event_time(r, "vehicle: FLYING -> FAILSAFE (link lost)");
  const double landed = event_time(r, "vehicle: FAILSAFE -> LANDED");
  std::printf(
      "  mocap dropout at 20.0 s: hold %.3f s, commands stopped %.3f s, vehicle failsafe %.3f "
      "s, landed %.3f s\n",
      hold, give_up, failsafe, landed);
  EXPECT_NEAR(hold, 20.2, 0.06);               // mocap_timeout_s 0.2 after the last frame
  EXPECT_NEAR(give_up, 20.7, 0.06);            // + mocap_hold_s 0.5
  EXPECT_NEAR(failsafe, give_up + 0.5, 0.06);  // the shim's LINK_TIMEOUT_S after the last COMMAND
  EXPECT_GT(landed, failsafe);
  EXPECT_LT(landed, failsafe + 3.0);
  EXPECT_TRUE(has_event(r, "ground: failsafe_landing -> landed"));
  const auto& o = r.summary["outcome"];
  EXPECT_TRUE(o["on_ground"].get<bool>());
  EXPECT_LT(o["max_tilt_deg"].get<double>(), 10.0);
  ASSERT_FALSE(o["touchdowns"].empty());
  EXPECT_GT(o["touchdowns"].back()["vertical_speed_mps"].get<double>(), -0.6);
  const Eigen::Vector3d p(o["final_position_m"][0].get<double>(),
                          o["final_position_m"][1].get<double>(), 0.0);
  // Leveled on its IMU while blind, then by its own failsafe: it drifts with the velocity it
  // had, but does not fly off.
  EXPECT_LT(p.norm(), 1.0);
  std::printf("  landed %.2f m from the hover point, touchdown %.2f m/s\n", p.norm(),
              o["touchdowns"].back()["vertical_speed_mps"].get<double>());
  EXPECT_EQ(r.summary["mocap"]["dropped_window"].get<int>(), 100);
}

TEST(BatchFaults, MocapDropoutShorterThanTheHoldIsRiddenThrough) {
  // The default safety (mocap_hold_s 1.0): a 1 s dropout ends within the hold.
  const BatchResult r = run_scenario(
      "mocap-dropout", {{"safety", {{"mocap_hold_s", 1.0}}}, {"scenario", {{"duration_s", 30}}}});
  EXPECT_TRUE(has_event(r, "flying -> mocap_hold"));
  EXPECT_TRUE(has_event(r, "mocap_hold -> flying: mocap is back"));
  EXPECT_FALSE(has_event(r, "FAILSAFE"));
  EXPECT_EQ(r.summary["outcome"]["ground_mode"], "flying");
  EXPECT_EQ(r.summary["outcome"]["vehicle_state"], "FLYING");
  EXPECT_FALSE(r.summary["outcome"]["on_ground"].get<bool>());
}

TEST(BatchFaults, LinkCutLandsByTheShimsFailsafe) {
  const BatchResult r = run_scenario("link-cut");
  const double failsafe = event_time(r, "vehicle: FLYING -> FAILSAFE (link lost)");
  const double landed = event_time(r, "vehicle: FAILSAFE -> LANDED");
  const auto& o = r.summary["outcome"];
  std::printf(
      "  link cut 20..24 s: vehicle failsafe %.3f s, landed %.3f s (%s), drift to (%.2f, %.2f) "
      "m, max tilt %.1f deg\n",
      failsafe, landed, o["vehicle_reason"].get<std::string>().c_str(),
      o["final_position_m"][0].get<double>(), o["final_position_m"][1].get<double>(),
      o["max_tilt_deg"].get<double>());
  EXPECT_GT(failsafe, 20.3);
  EXPECT_LT(failsafe, 20.6);
  EXPECT_GT(landed, failsafe);
  EXPECT_LT(landed, failsafe + 5.0 + 0.1);  // touchdown, at the latest the failsafe cut-off
  EXPECT_TRUE(o["on_ground"].get<bool>());
  EXPECT_GT(r.summary["link"]["cut_bytes"]["uplink"].get<int>(), 1000);
  EXPECT_GT(r.summary["link"]["cut_bytes"]["downlink"].get<int>(), 1000);
  // The ground station learns it when the link is back.
  const double ground_landed = event_time(r, "-> landed: the vehicle reports LANDED");
  EXPECT_GT(ground_landed, 24.0);
  EXPECT_LT(ground_landed, 25.0);
}

TEST(BatchFaults, ByteErrorsAreCountedAndTheVehicleStillFlies) {
  const BatchResult r =
      run_scenario("demo", {{"scenario", {{"faults", {{"byte_error_rate", 0.002}}}}}});
  const auto& g = r.summary["link"]["ground"];
  for (const char* dir : {"uplink", "downlink"}) {
    const double expected = 0.002 * r.summary["link"][dir]["bytes_delivered"].get<double>();
    EXPECT_GT(r.summary["link"][dir]["bits_flipped"].get<double>(), 0.3 * expected) << dir;
    EXPECT_LT(r.summary["link"][dir]["bits_flipped"].get<double>(), 2.0 * expected) << dir;
  }
  // A flipped bit fails the CRC or the COBS framing, on both ends.
  EXPECT_GT(g["rx_crc_failures"].get<int>() + g["rx_framing_errors"].get<int>(), 10);
  EXPECT_GT(g["vehicle_rx_crc_failures"].get<int>(), 5);
  EXPECT_GT(g["uplink_loss"].get<double>(), 0.0);
  EXPECT_LT(g["uplink_loss"].get<double>(), 0.2);
  EXPECT_LT(rms_of(window(r, "hover"), 2), 0.04);
  EXPECT_TRUE(r.summary["outcome"]["on_ground"].get<bool>());
  EXPECT_FALSE(has_event(r, "FAILSAFE"));
}

// ---- operator, NatNet versions, log, determinism -----------------------------------------------

TEST(BatchOperator, GotoMovesTheVehicleAndKillStopsIt) {
  const json patch = {{"sim", {{"wind", {{"crosswind", {{"enabled", false}}}}}}},
                      {"scenario",
                       {{"duration_s", 22},
                        {"actions",
                         {{{"when", "ready"}, {"do", "arm"}},
                          {{"when", "armed"}, {"after_s", 0.5}, {"do", "takeoff"}},
                          {{"at_s", 8}, {"do", "goto"}, {"position_m", {0.5, -0.3, 0.5}}},
                          {{"when", "hovering"}, {"after_s", 6}, {"do", "kill"}}}},
                        {"windows", {{{"name", "at_target"}, {"start_s", 15}, {"end_s", 16}}}}}}};
  const BatchResult r = run_scenario("demo", patch);
  EXPECT_TRUE(has_event(r, "operator goto: going"));
  EXPECT_TRUE(has_event(r, "operator kill: KILL sent"));
  EXPECT_TRUE(has_event(r, "vehicle: FLYING -> LANDED (kill)"));
  const double t_goto = event_time(r, "operator goto");
  const double t_kill = event_time(r, "operator kill");
  EXPECT_GT(t_kill, t_goto + 6.0);
  // The target is reached (the reference and the vehicle), then KILL drops it.
  const auto& w = window(r, "at_target");
  EXPECT_GT(w["samples"].get<int>(), 10);
  EXPECT_LT(w["rms_3d_m"].get<double>(), 0.08);
  EXPECT_TRUE(r.summary["outcome"]["on_ground"].get<bool>());
  EXPECT_EQ(r.summary["outcome"]["ground_mode"], "killed");
  EXPECT_NEAR(r.summary["outcome"]["final_position_m"][0].get<double>(), 0.5, 0.15);
}

TEST(BatchOperator, RefusedActionsAreRecorded) {
  json actions = json::array();
  actions.push_back({{"at_s", 0.05}, {"do", "arm"}});  // before the link and the mocap are up
  actions.push_back({{"at_s", 1.0}, {"do", "takeoff"}});
  const json patch = {{"scenario", {{"duration_s", 3}, {"actions", actions}}}};
  const BatchResult r = run_scenario("demo", patch);
  EXPECT_TRUE(has_event(r, "operator arm: REFUSED"));
  EXPECT_TRUE(has_event(r, "operator takeoff: REFUSED: takeoff refused"));
  EXPECT_EQ(r.summary["outcome"]["ground_mode"], "disarmed");
}

TEST(BatchNatNet, EveryVersionCarriesTheClosedLoop) {
  for (const std::string v : {"2.9", "3.0", "4.0", "4.2"}) {
    SCOPED_TRACE(v);
    const BatchResult r = run_scenario(
        "paper-hover", {{"scenario",
                         {{"natnet_version", v},
                          {"duration_s", 12},
                          {"windows", {{{"name", "hover"}, {"start_s", 8}, {"end_s", 12}}}}}}});
    expect_clean_links(r);
    EXPECT_GT(r.summary["mocap"]["natnet_frames"].get<int>(), 1150);
    EXPECT_LT(rms_of(window(r, "hover"), 0), 0.03);
    EXPECT_LT(rms_of(window(r, "hover"), 2), 0.06);
    EXPECT_EQ(r.summary["outcome"]["ground_mode"], "flying");
  }
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(BatchLog, ColumnsRowsAndSidecar) {
  const fs::path dir =
      fs::temp_directory_path() / ("hoverlink-batch-log-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const BatchResult r =
      run_batch(testing::config_dir(), testing::scenario_file("demo"), {}, dir.string());
  const std::string csv = (dir / "demo-oic-seed1.csv").string();
  ASSERT_EQ(r.csv_path, csv);
  std::ifstream in(csv);
  std::string header;
  std::getline(in, header);
  const auto columns = batch_log_columns();
  std::string expected;
  for (const auto& c : columns) {
    expected += (expected.empty() ? "" : ",") + c;
  }
  EXPECT_EQ(header, expected);
  EXPECT_EQ(columns.size(), ground::GroundCore::log_columns().size() + sim_log_columns().size());
  std::size_t rows = 0;
  for (std::string line; std::getline(in, line);) {
    ++rows;
    EXPECT_EQ(static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')),
              columns.size() - 1);
  }
  EXPECT_EQ(rows, r.summary["control_steps"].get<std::size_t>());
  EXPECT_NEAR(static_cast<double>(rows), 30.0 / 0.05, 3.0);  // one row per control step
  const json side = json::parse(slurp(FlightLog::sidecar_path_for(csv)));
  EXPECT_EQ(side["generator"], "hoverlink-sim batch");
  EXPECT_EQ(side["scenario"], "demo");
  EXPECT_EQ(side["seed"], 1);
  EXPECT_EQ(side["controller"], "oic");
  EXPECT_TRUE(side["ground"].contains("gains"));
  EXPECT_TRUE(side["config"].contains("sim"));
  EXPECT_TRUE(side["config"].contains("vehicle"));
  EXPECT_EQ(side["rows"], rows);
  EXPECT_EQ(side["summary"]["scenario"], "demo");
  EXPECT_TRUE(side["summary"]["energy"]["paper_metric"].contains("formula"));
  EXPECT_EQ(side["sim_columns"].size(), sim_log_columns().size());
  EXPECT_FALSE(side["events"].empty());
  fs::remove_all(dir);
}

TEST(BatchDeterminism, SameSeedGivesABitwiseIdenticalLog) {
  const fs::path dir =
      fs::temp_directory_path() / ("hoverlink-batch-det-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const json patch = {{"scenario", {{"duration_s", 12}}}};
  auto log_of = [&](const std::string& name, std::uint64_t seed) {
    RunOverrides o;
    o.seed = seed;
    const std::string csv = (dir / (name + ".csv")).string();
    (void)run_scenario("demo", patch, o, csv);
    return slurp(csv);
  };
  const std::string a = log_of("a", 7);
  const std::string b = log_of("b", 7);
  const std::string c = log_of("c", 8);
  EXPECT_GT(a.size(), 100000U);
  EXPECT_TRUE(a == b) << "same seed, different logs";
  EXPECT_FALSE(a == c) << "different seeds, same log";
  fs::remove_all(dir);
}

}  // namespace
}  // namespace hoverlink::sim
