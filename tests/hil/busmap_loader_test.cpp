// Checks the bus map loader: the shipped YAML equals DefaultBusMap(), and every rule of
// bus_map.hpp produces an error naming the file, the line and the key.
#include <gtest/gtest.h>

#include <numbers>
#include <regex>

#include "exo/hil/bus_map.hpp"

namespace exo::hil {
namespace {

std::filesystem::path ShippedBusMap() {
  return std::filesystem::path(EXO_SOURCE_DIR) / "config" / "can" / "bus_map.yaml";
}

constexpr const char* kMinimal = R"(buses:
  - {name: can0, bitrate: 1000000}
drives:
  - {joint: A, node: 1, bus: can0, eds: x.eds, counts_per_rev: 4096, gear_ratio: 50, rated_torque_mnm: 100}
  - {joint: B, node: 2, bus: can0, eds: x.eds, counts_per_rev: 4096, gear_ratio: 50, rated_torque_mnm: 100}
sensors:
  - {name: S, profile: robotous-rft, bus: can0, ids: [0xF0, 0xF1, 0xF2], force_range_n: 50, torque_range_nm: 5}
)";

// Replaces the first occurrence of `from` in kMinimal with `to`.
std::string Edit(const std::string& from, const std::string& to) {
  std::string s = kMinimal;
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

// Expects ParseBusMap to throw a message matching `pattern`.
void ExpectError(const std::string& yaml, const std::string& pattern) {
  try {
    ParseBusMap(yaml, "map.yaml");
    ADD_FAILURE() << "no error, expected " << pattern;
  } catch (const BusMapError& e) {
    EXPECT_TRUE(std::regex_search(e.what(), std::regex(pattern)))
        << "message: " << e.what() << "\npattern: " << pattern;
  }
}

TEST(BusMapTest, ShippedYamlEqualsDefaultBusMap) {
  const BusMap loaded = LoadBusMap(ShippedBusMap());
  const BusMap def = DefaultBusMap();
  ASSERT_EQ(loaded.drives.size(), 9U);
  for (std::size_t i = 0; i < def.drives.size(); ++i) {
    EXPECT_EQ(loaded.drives[i], def.drives[i]) << def.drives[i].joint;
  }
  EXPECT_EQ(loaded.sensors, def.sensors);
  EXPECT_EQ(loaded.buses, def.buses);
  EXPECT_EQ(loaded, def);
}

TEST(BusMapTest, DefaultMapIsTheBriefsLayout) {
  const BusMap m = DefaultBusMap();
  constexpr std::array<std::string_view, 9> kDefaultJoints = {"SC1", "SC2", "SH1", "SH2", "EL1",
                                                              "EL2", "WR1", "WR2", "WR3"};
  ASSERT_EQ(m.drives.size(), kDefaultJoints.size());
  for (std::size_t i = 0; i < m.drives.size(); ++i) {
    EXPECT_EQ(m.drives[i].joint, kDefaultJoints[i]);
    EXPECT_EQ(m.drives[i].node, i + 1);
  }
  const DriveEntry& d = m.drives[0];
  ASSERT_TRUE(d.pdos.rpdo[0].has_value());
  EXPECT_EQ(d.pdos.rpdo[0]->mapping, (std::vector<std::uint32_t>{0x60400010, 0x60710010}));
  EXPECT_EQ(d.pdos.rpdo[0]->transmission, 1);
  EXPECT_EQ(d.pdos.tpdo[0]->mapping,
            (std::vector<std::uint32_t>{0x60410010, 0x60640020, 0x60770010}));
  EXPECT_EQ(d.pdos.tpdo[1]->mapping, (std::vector<std::uint32_t>{0x606C0020}));
  EXPECT_FALSE(d.pdos.rpdo[1].has_value());
  EXPECT_EQ(m.sensors[1].rft.ids, rft::kForearmIds);
  EXPECT_EQ(m.FindSensorById(0xEE)->name, "HA");
  EXPECT_EQ(m.FindDrive(5)->joint, "EL1");
  EXPECT_EQ(m.FindDrive(10), nullptr);
  EXPECT_NO_THROW(ValidateBusMap(m, "DefaultBusMap()"));
}

TEST(BusMapTest, ScalingFollowsCountsGearAndRatedTorque) {
  const BusMap map = DefaultBusMap();   // kept: a reference into the temporary would dangle
  const DriveEntry& d = map.drives[0];  // 16384 counts, 1:100, 300 mN m
  EXPECT_NEAR(d.CountsToRad(16384 * 100), 2 * std::numbers::pi, 1e-12);
  EXPECT_NEAR(d.PerMilleToJointNm(1000), 30.0, 1e-12);  // 0.3 N m x 100
  EXPECT_NEAR(d.PerMilleToJointNm(-500), -15.0, 1e-12);
}

TEST(BusMapTest, MinimalMapParsesAndPdosAreOptional) {
  const BusMap m = ParseBusMap(kMinimal, "map.yaml");
  EXPECT_EQ(m.drives.size(), 2U);
  EXPECT_FALSE(m.drives[0].pdos.rpdo[0].has_value());
}

TEST(BusMapTest, NodeListedTwiceNamesFileLineAndKey) {
  ExpectError(Edit("joint: B, node: 2", "joint: B, node: 1"),
              R"(^map\.yaml:5: drives\[1\]\.node: node 1 listed twice on bus 'can0')");
}

TEST(BusMapTest, SameNodeOnTwoBusesIsAllowed) {
  std::string y = Edit("  - {name: can0, bitrate: 1000000}",
                       "  - {name: can0, bitrate: 1000000}\n  - {name: can1, bitrate: 1000000}");
  const auto at = y.find("joint: B, node: 2, bus: can0");
  y.replace(at, 28, "joint: B, node: 1, bus: can1");
  const BusMap m = ParseBusMap(y, "map.yaml");
  EXPECT_EQ(m.FindDrive(1, "can1")->joint, "B");
}

TEST(BusMapTest, UnknownFieldIsAnError) {
  ExpectError(Edit("gear_ratio: 50, rated", "gear_ratio: 50, colour: red, rated"),
              R"(^map\.yaml:4: drives\[0\]\.colour: unknown key \(expected one of: joint, node)");
  ExpectError(
      std::string(kMinimal) + "extra: 1\n",
      R"(^map\.yaml:\d+: extra: unknown key \(expected one of: buses, pdos, drives, sensors\))");
}

TEST(BusMapTest, OutOfRangeValuesAreErrors) {
  ExpectError(Edit("node: 2", "node: 128"), R"(drives\[1\]\.node: value 128 out of range)");
  ExpectError(Edit("node: 2", "node: 0"), R"(drives\[1\]\.node: value 0 out of range)");
  ExpectError(Edit("0xF0, 0xF1", "0x800, 0xF1"),
              R"(map\.yaml:7: sensors\[0\]\.ids\[0\]: value 0x800 out of range)");
  ExpectError(Edit("gear_ratio: 50", "gear_ratio: -1"),
              R"(drives\[0\]\.gear_ratio: expected a number > 0, got -1)");
  ExpectError(Edit("force_range_n: 50", "force_range_n: 700"), R"(sensors\[0\]: RFT sensor)");
  ExpectError(Edit("node: 2", "node: 010x"), R"(expected an integer)");
}

TEST(BusMapTest, SensorSerialIsReadAndChecked) {
  const BusMap m =
      ParseBusMap(Edit("torque_range_nm: 5}", "torque_range_nm: 5, serial: RFT-0042}"), "map.yaml");
  EXPECT_EQ(m.sensors.at(0).serial, "RFT-0042");
  EXPECT_TRUE(ParseBusMap(kMinimal, "map.yaml").sensors.at(0).serial.empty()) << "optional";
  ExpectError(Edit("torque_range_nm: 5}", "torque_range_nm: 5, serial: 0123456789ABCDEF}"),
              R"(map\.yaml:7: sensors\[0\]\.serial: '0123456789ABCDEF': expected at most 15 )"
              R"(printable ASCII characters)");
  std::string two = kMinimal;
  two +=
      "  - {name: T, profile: robotous-rft, bus: can0, ids: [0xE6, 0xE7, 0xE8], "
      "force_range_n: 50, torque_range_nm: 5, serial: X1}\n";
  two.replace(two.find("torque_range_nm: 5}"), 19, "torque_range_nm: 5, serial: X1}");
  ExpectError(two, R"(sensors\[1\]\.serial: 'X1' is also sensor S's)");
}

TEST(BusMapTest, MissingFieldAndUndeclaredBusAreErrors) {
  ExpectError(Edit(", eds: x.eds", ""),
              R"(map\.yaml:4: drives\[0\]\.eds: missing \(expected a value\))");
  ExpectError(Edit("joint: B, node: 2, bus: can0", "joint: B, node: 2, bus: can9"),
              R"(drives\[1\]\.bus: bus 'can9' is not declared)");
}

TEST(BusMapTest, IdCollisionsOnOneBusAreErrors) {
  // EMCY of node 0x70 is 0xF0, the sensor's command id.
  ExpectError(Edit("joint: B, node: 2", "joint: B, node: 0x70"),
              R"(sensors\[0\]\.ids: CAN id 0xF0 of sensor S is already used by drive B)");
  ExpectError(Edit("name: S, profile", "name: A, profile"), R"(sensors\[0\]\.name: name 'A' used)");
}

TEST(BusMapTest, BadPdoMappingIsAnError) {
  const std::string pdo = "pdos:\n  rpdo1: {transmission: 1, map: [0x60400010, 0x60710011]}\n";
  ExpectError(pdo + kMinimal, R"(map\.yaml:2: pdos\.rpdo1\.map\[1\]: bit length)");
  const std::string big =
      "pdos:\n  tpdo1: {transmission: 1, map: [0x60640020, 0x606C0020, 0x60410010]}\n";
  ExpectError(big + kMinimal, R"(pdos\.tpdo1\.map: mapping is 80 bits)");
  const std::string tt = "pdos:\n  tpdo1: {transmission: 245, map: [0x60640020]}\n";
  ExpectError(tt + kMinimal, R"(pdos\.tpdo1\.transmission: reserved)");
}

TEST(BusMapTest, SyntaxErrorAndMissingFileNameTheSource) {
  ExpectError("buses: [", R"(^map\.yaml:\d+: \(file\): not valid YAML: )");
  try {
    LoadBusMap("/nonexistent/bus_map.yaml");
    ADD_FAILURE();
  } catch (const BusMapError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/bus_map.yaml"), std::string::npos);
  }
}

}  // namespace
}  // namespace exo::hil
