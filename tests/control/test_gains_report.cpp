// `hoverlinkd gains` (run_gains_command, and the hoverlink-gains program that wraps it).
#include "control/gains_report.hpp"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

namespace hoverlink::control {
namespace {

const std::string kDefaultConfig = std::string(HOVERLINK_SOURCE_DIR) + "/config/control.json";

// Runs a shell command line and returns system()'s status.
int run_shell(const std::string& line) {
  // NOLINTNEXTLINE(concurrency-mt-unsafe): this test has one thread, nothing can race system()
  return std::system(line.c_str());
}

std::string write_temp(const std::string& name, const std::string& text) {
  std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

VehicleLimits vehicle() {
  VehicleLimits v;
  v.mass_kg = 0.5;
  v.min_thrust_n = 0.52;
  v.max_thrust_n = 8.29;
  return v;
}

TEST(GainsReport, TextHasEverySubsystemsMatrices) {
  std::ostringstream out;
  std::ostringstream err;
  ASSERT_EQ(run_gains_command(kDefaultConfig, false, vehicle(), out, err), 0) << err.str();
  const std::string text = out.str();
  for (const char* name :
       {"== OIC z ==", "== OIC x_theta ==", "== OIC y_phi ==", "== OIC psi =="}) {
    EXPECT_NE(text.find(name), std::string::npos) << name;
  }
  for (const char* key :
       {"  A =", "  B =", "  Q =", "  R =", "  K =", "  P =", "closed-loop eigenvalues of A - B K",
        "plain LQR", "PID baseline", "PSI_K_ANGLE", "relative residual"}) {
    EXPECT_NE(text.find(key), std::string::npos) << key;
  }
  EXPECT_NE(text.find("0.424756"), std::string::npos);  // K_z(0)
  EXPECT_NE(text.find("0.992966"), std::string::npos);  // the slowest z pole
  EXPECT_TRUE(err.str().empty());
}

TEST(GainsReport, JsonCarriesTheDesign) {
  std::ostringstream out;
  std::ostringstream err;
  ASSERT_EQ(run_gains_command(kDefaultConfig, true, vehicle(), out, err), 0) << err.str();
  const nlohmann::json j = nlohmann::json::parse(out.str());
  EXPECT_EQ(j["controller"], "oic");
  EXPECT_EQ(j["form"], "position_integral");
  for (const char* s : {"z", "x_theta", "y_phi", "psi"}) {
    const auto& sub = j["oic"][s];
    for (const char* key : {"A", "B", "Q", "R", "K", "P", "closed_loop_eigenvalues"}) {
      EXPECT_TRUE(sub.contains(key)) << s << " " << key;
    }
    EXPECT_LE(sub["relative_residual"].get<double>(), 1e-10);
    EXPECT_LT(sub["spectral_radius"].get<double>(), 1.0);
    EXPECT_EQ(sub["K"].size(), sub["A"].size());
  }
  EXPECT_NEAR(j["oic"]["z"]["K"][0].get<double>(), 0.424756, 1e-6);
  EXPECT_NEAR(j["oic"]["z"]["closed_loop_eigenvalues"][0]["abs"].get<double>(), 0.992966, 1e-6);
  EXPECT_NEAR(j["yaw_upload"]["PSI_K_ANGLE"].get<double>(), j["oic"]["psi"]["K"][0].get<double>(),
              0.0);
  EXPECT_TRUE(j["pid"]["gains"].contains("theta"));
  EXPECT_NEAR(j["vehicle"]["hover_thrust_n"].get<double>(), 0.5 * 9.80665, 1e-12);
}

TEST(GainsReport, PaperLiteralExitsNonZeroWithTheSolversMessage) {
  const std::string path =
      write_temp("paper_literal.json", R"({"control": {"form": "paper_literal"}, "other": {}})");
  std::ostringstream out;
  std::ostringstream err;
  EXPECT_EQ(run_gains_command(path, false, vehicle(), out, err), 1);
  EXPECT_TRUE(out.str().empty());
  EXPECT_NE(err.str().find("not stabilizable"), std::string::npos) << err.str();
  EXPECT_NE(err.str().find("sigma_zdot - e_z"), std::string::npos) << err.str();
  // Every subsystem is named, not only the first.
  for (const char* s : {"z subsystem", "x_theta subsystem", "y_phi subsystem", "psi subsystem"}) {
    EXPECT_NE(err.str().find(s), std::string::npos) << s;
  }
  EXPECT_NE(err.str().find("sigma_theta + 0.101972*e_xdot"), std::string::npos) << err.str();
}

TEST(GainsReport, ConfigErrorsExitNonZero) {
  std::ostringstream out;
  std::ostringstream err;
  const std::string bad = write_temp("bad.json", R"({"control": {"weights": {"z": {"r": -1}}}})");
  EXPECT_EQ(run_gains_command(bad, false, vehicle(), out, err), 1);
  EXPECT_NE(err.str().find("/control/weights/z/r"), std::string::npos) << err.str();
  err.str("");
  EXPECT_EQ(run_gains_command(::testing::TempDir() + "missing.json", false, vehicle(), out, err),
            1);
  EXPECT_NE(err.str().find("cannot open"), std::string::npos) << err.str();
  err.str("");
  const std::string syntax = write_temp("syntax.json", "{\"control\": ");
  EXPECT_EQ(run_gains_command(syntax, true, vehicle(), out, err), 1);
  EXPECT_NE(err.str().find("JSON syntax error"), std::string::npos) << err.str();
}

TEST(GainsReport, TheProgramRunsAndFailsLikeTheFunction) {
  const std::string program = std::string(HOVERLINK_BINARY_DIR) + "/daemon/control/hoverlink-gains";
  const std::string log = ::testing::TempDir() + "gains.out";
  EXPECT_EQ(run_shell(program + " --config " + kDefaultConfig + " --json > " + log + " 2>&1"), 0);
  std::ifstream in(log);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_NEAR(j["oic"]["z"]["K"][0].get<double>(), 0.424756, 1e-6);
  const std::string literal =
      write_temp("literal2.json", R"({"control": {"form": "paper_literal"}})");
  const int status = run_shell(program + " --config " + literal + " > " + log + " 2>&1");
  EXPECT_NE(status, 0);
  std::ifstream in2(log);
  const std::string text((std::istreambuf_iterator<char>(in2)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("not stabilizable"), std::string::npos) << text;
}

}  // namespace
}  // namespace hoverlink::control
