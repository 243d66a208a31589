#include "common/flight_log.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

namespace hoverlink {
namespace {

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string temp_csv(const std::string& name) {
  return (std::filesystem::path(::testing::TempDir()) / name).string();
}

TEST(FlightLog, WritesHeaderRowsAndSidecar) {
  const auto path = temp_csv("flightlog-basic.csv");
  {
    FlightLog log(path, {"t", "z", "u"}, {{"version", "test"}});
    const double row1[] = {0.0, 0.0, 4.9};
    const double row2[] = {0.05, 0.0125, std::nan("")};
    log.row(0.0, row1);
    log.row(0.05, row2);
    log.annotate("summary", {{"rms_z", 0.01}});
  }
  EXPECT_EQ(read_file(path), "t,z,u\n0,0,4.9\n0.05,0.0125,\n");
  const auto sidecar = nlohmann::json::parse(read_file(FlightLog::sidecar_path_for(path)));
  EXPECT_EQ(sidecar["version"], "test");
  EXPECT_EQ(sidecar["rows"], 2);
  EXPECT_EQ(sidecar["columns"], (nlohmann::json{"t", "z", "u"}));
  EXPECT_DOUBLE_EQ(sidecar["summary"]["rms_z"].get<double>(), 0.01);
}

TEST(FlightLog, ValuesReadBackExactly) {
  const auto path = temp_csv("flightlog-exact.csv");
  const double value = 0.1 + 0.2;  // not representable in few digits
  {
    FlightLog log(path, {"t", "v"}, nlohmann::json::object());
    const double row[] = {1.0, value};
    log.row(1.0, row);
  }
  std::istringstream lines(read_file(path));
  std::string header;
  std::string line;
  std::getline(lines, header);
  std::getline(lines, line);
  EXPECT_EQ(std::stod(line.substr(line.find(',') + 1)), value);
}

TEST(FlightLog, RowsReachTheFileWithinOneFlushIntervalWithoutClosing) {
  const auto path = temp_csv("flightlog-flush.csv");
  FlightLog log(path, {"t"}, nlohmann::json::object(), 1.0);
  for (int i = 0; i <= 30; ++i) {  // 1.5 s of 50 ms steps
    const double t = 0.05 * i;
    const double row[] = {t};
    log.row(t, row);
  }
  // A crash now must not lose more than the last second: rows up to t >= 0.5 are on disk.
  std::istringstream lines(read_file(path));
  std::string line;
  int rows = -1;  // the header
  while (std::getline(lines, line)) {
    ++rows;
  }
  EXPECT_GE(rows, 11);
}

TEST(FlightLog, WrongRowWidthIsAnError) {
  const auto path = temp_csv("flightlog-width.csv");
  FlightLog log(path, {"t", "z"}, nlohmann::json::object());
  const double row[] = {0.0};
  EXPECT_THROW(log.row(0.0, row), std::invalid_argument);
}

TEST(FlightLog, AFullDiskIsAnErrorNotASilentLoss) {
  // /dev/full takes the open and refuses every write with ENOSPC, like a full disk; the link
  // keeps the sidecar beside it in the temporary directory.
  const auto path = temp_csv("flightlog-full.csv");
  std::filesystem::remove(path);
  std::filesystem::create_symlink("/dev/full", path);
  try {
    FlightLog log(path, {"t", "z"}, {{"version", "test"}});
    ADD_FAILURE() << "a log on a full disk was created without an error";
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path), std::string::npos) << message;
    EXPECT_NE(message.find("No space left on device"), std::string::npos) << message;
  }
  std::filesystem::remove(path);
}

TEST(FlightLog, UncreatablePathNamesIt) {
  try {
    FlightLog log("/nonexistent-dir/flight.csv", {"t"}, nlohmann::json::object());
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/flight.csv"), std::string::npos);
  }
}

}  // namespace
}  // namespace hoverlink
