// CheckBusMapLayout: the pure check of a bus map against what the controller drives, without
// channels or files: the shipped map's layout, and each rule refused with its reason.
#include "exo/controller/runtime/bus_map_layout.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace exo::controller {
namespace {

std::string ErrorOf(const hil::BusMap& map, std::size_t interfaces = 0) {
  try {
    (void)CheckBusMapLayout(map, "map.yaml", interfaces);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(BusMapLayoutTest, DefaultMapPutsEveryJointAndCuffInChainOrder) {
  const hil::BusMap map = hil::DefaultBusMap();
  const BusMapLayout layout = CheckBusMapLayout(map, "map.yaml", 0);
  for (std::size_t j = 0; j < kJoints; ++j) {
    EXPECT_EQ(map.drives[layout.drive[j]].joint, kJointNames[j]);
    EXPECT_EQ(map.buses[layout.drive_bus[j]].name, map.drives[layout.drive[j]].bus);
  }
  for (std::size_t c = 0; c < kCuffs; ++c) {
    EXPECT_EQ(map.sensors[layout.sensor[c]].name, kCuffNames[c]);
  }
}

TEST(BusMapLayoutTest, DrivesInAnyOrderAreFoundByJointName) {
  hil::BusMap map = hil::DefaultBusMap();
  std::swap(map.drives[0], map.drives[8]);
  const BusMapLayout layout = CheckBusMapLayout(map, "map.yaml", 0);
  EXPECT_EQ(layout.drive[0], 8U);
  EXPECT_EQ(layout.drive[8], 0U);
}

TEST(BusMapLayoutTest, EachRuleIsRefusedWithItsReason) {
  hil::BusMap unknown = hil::DefaultBusMap();
  unknown.drives[4].joint = "ELB";
  EXPECT_EQ(ErrorOf(unknown),
            "map.yaml: drives: joint 'ELB' (node 5) is not one of SC1 SC2 SH1 SH2 EL1 EL2 WR1 WR2 "
            "WR3");
  hil::BusMap missing = hil::DefaultBusMap();
  missing.drives.pop_back();
  EXPECT_EQ(ErrorOf(missing),
            "map.yaml: drives: no drive for joint WR3 (the controller needs all 9)");
  hil::BusMap twice = hil::DefaultBusMap();
  twice.drives[1].joint = "SC1";
  EXPECT_EQ(ErrorOf(twice), "map.yaml: drives: joint 'SC1' has two drives");
  hil::BusMap profile = hil::DefaultBusMap();
  profile.sensors[1].profile = "ati-netft";
  EXPECT_EQ(ErrorOf(profile),
            "map.yaml: sensors: FA: profile 'ati-netft' is not supported (robotous-rft)");
  hil::BusMap no_cuff = hil::DefaultBusMap();
  no_cuff.sensors.erase(no_cuff.sensors.begin());
  EXPECT_EQ(ErrorOf(no_cuff), "map.yaml: sensors: no sensor for cuff UA");
  EXPECT_EQ(ErrorOf(hil::DefaultBusMap(), 2),
            "--can: 2 interface(s) for the 1 bus(es) of map.yaml");
  hil::BusMap many = hil::DefaultBusMap();
  for (int b = 1; b <= kMaxBuses; ++b) many.buses.push_back({"vcan" + std::to_string(b), 1000000});
  EXPECT_EQ(ErrorOf(many), "map.yaml: buses: 9 buses, the controller drives at most 8");
}

}  // namespace
}  // namespace exo::controller
