#include "common/config_reader.hpp"

#include <fstream>
#include <functional>

#include <gtest/gtest.h>

namespace hoverlink {
namespace {

using nlohmann::json;

std::string error_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

TEST(ConfigReader, ReadsValidValuesAndDefaults) {
  const json doc = json::parse(R"({"mass_kg": 0.5, "name": "quad", "rotor": {"count": 4}})");
  ConfigReader reader(doc, "/vehicle");
  EXPECT_DOUBLE_EQ(reader.number("mass_kg", {0.05, 50, "kg"}), 0.5);
  EXPECT_EQ(reader.string("name"), "quad");
  auto rotor = reader.child("rotor");
  EXPECT_EQ(rotor.integer("count", 1, 8), 4);
  EXPECT_DOUBLE_EQ(rotor.number_or("lag_s", 0.02, {0, 1, "s"}), 0.02);
  EXPECT_NO_THROW(rotor.finish());
  EXPECT_NO_THROW(reader.finish());
}

TEST(ConfigReader, OutOfRangeNamesPathAndAllowedRange) {
  const json doc = json::parse(R"({"mass_kg": 0})");
  ConfigReader reader(doc, "/vehicle");
  EXPECT_EQ(error_of([&] {
              reader.number("mass_kg", {0.05, 50, "kg"});
            }),
            "config error at /vehicle/mass_kg: 0 is out of range; allowed: 0.05 to 50 (kg)");
}

TEST(ConfigReader, WrongTypeAndMissingKeyAreErrors) {
  const json doc = json::parse(R"({"mass_kg": "heavy"})");
  ConfigReader reader(doc, "/vehicle");
  EXPECT_EQ(error_of([&] {
              reader.number("mass_kg", {0, 1});
            }),
            "config error at /vehicle/mass_kg: expected a number, found \"heavy\"");
  EXPECT_EQ(error_of([&] { reader.boolean("armed"); }),
            "config error at /vehicle/armed: required key is missing");
}

TEST(ConfigReader, ANulInAStringIsAnError) {
  // "/dev/tty\u0000USB0" would open /dev/tty.
  const nlohmann::json doc = {{"device", std::string("/dev/tty\0USB0", 13)}};
  ConfigReader r(doc, "/serial");
  try {
    (void)r.string("device");
    FAIL() << "a NUL was accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), "/serial/device");
    EXPECT_NE(std::string(e.what()).find("NUL"), std::string::npos) << e.what();
  }
}

TEST(ConfigReader, UnknownKeyIsAnError) {
  const json doc = json::parse(R"({"mass_kg": 0.5, "mas_kg": 0.6})");
  ConfigReader reader(doc, "/vehicle");
  reader.number("mass_kg", {0.05, 50});
  reader.number_or("drag", 0.1, {0, 1});  // optional and absent: still allowed, so named
  EXPECT_EQ(error_of([&] { reader.finish(); }),
            "config error at /vehicle/mas_kg: unknown key; allowed here: drag, mass_kg");
}

TEST(ConfigReader, ObjectWithNoKeysSaysSo) {
  const json doc = json::parse(R"({"extra": 1})");
  ConfigReader reader(doc, "/empty");
  EXPECT_EQ(error_of([&] { reader.finish(); }),
            "config error at /empty/extra: unknown key (this object takes no keys)");
}

TEST(ConfigReader, ChoiceListsAllowedValues) {
  const json doc = json::parse(R"({"controller": "mpc"})");
  ConfigReader reader(doc, "/control");
  EXPECT_EQ(error_of([&] {
              reader.choice("controller", {"oic", "lqr", "pid"});
            }),
            "config error at /control/controller: \"mpc\" is not allowed; allowed: \"oic\", "
            "\"lqr\", \"pid\"");
}

TEST(ConfigReader, ArraysCheckSizeAndEachElement) {
  const json doc = json::parse(R"({"q": [50, 1, -1], "r": [1, 2]})");
  ConfigReader reader(doc, "/oic/z");
  EXPECT_EQ(error_of([&] {
              reader.numbers("q", 3, {0, 1e6});
            }),
            "config error at /oic/z/q/2: -1 is out of range; allowed: 0 to 1e+06");
  EXPECT_EQ(error_of([&] {
              reader.numbers("r", 3, {0, 1e6});
            }),
            "config error at /oic/z/r: expected an array of 3 numbers, found [1,2]");
}

TEST(ConfigReader, NestedChildrenCarryTheirIndexInThePath) {
  const json doc = json::parse(R"({"waypoints": [{"z": 0.3}, {"z": -4}]})");
  ConfigReader reader(doc, "/reference");
  auto points = reader.children("waypoints");
  ASSERT_EQ(points.size(), 2U);
  EXPECT_DOUBLE_EQ(points[0].number("z", {0, 3, "m"}), 0.3);
  EXPECT_EQ(error_of([&] {
              points[1].number("z", {0, 3, "m"});
            }),
            "config error at /reference/waypoints/1/z: -4 is out of range; allowed: 0 to 3 (m)");
}

TEST(ConfigReader, SyntaxErrorNamesLineAndColumn) {
  const std::string file = testing::TempDir() + "bad.json";
  {
    std::ofstream out(file);
    out << "{\n  \"a\": 1,\n  \"b\": ,\n}\n";
  }
  const std::string message = error_of([&] { ConfigReader::load_file(file); });
  EXPECT_NE(message.find("line 3"), std::string::npos) << message;
}

}  // namespace
}  // namespace hoverlink
