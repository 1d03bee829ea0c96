#include "exo/controller/runtime/bus_map_layout.hpp"

#include <algorithm>
#include <optional>
#include <stdexcept>
#include <string_view>

namespace exo::controller {
namespace {

template <std::size_t N>
std::string Names(const std::array<std::string_view, N>& names) {
  std::string list;
  for (const std::string_view n : names) {
    if (!list.empty()) list += ' ';
    list += n;
  }
  return list;
}

template <std::size_t N>
std::optional<std::size_t> IndexOf(const std::array<std::string_view, N>& names,
                                   std::string_view name) {
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end()) return std::nullopt;
  return static_cast<std::size_t>(it - names.begin());
}

std::size_t BusIndex(const hil::BusMap& map, const std::string& bus, const std::string& source,
                     const std::string& what) {
  for (std::size_t b = 0; b < map.buses.size(); ++b) {
    if (map.buses[b].name == bus) return b;
  }
  throw std::invalid_argument(source + ": " + what + ": bus '" + bus +
                              "' is not declared under buses");
}

}  // namespace

BusMapLayout CheckBusMapLayout(const hil::BusMap& map, const std::string& source,
                               std::size_t interfaces) {
  if (map.buses.size() > static_cast<std::size_t>(kMaxBuses)) {
    throw std::invalid_argument(source + ": buses: " + std::to_string(map.buses.size()) +
                                " buses, the controller drives at most " +
                                std::to_string(kMaxBuses));
  }
  if (interfaces != 0 && interfaces != map.buses.size()) {
    throw std::invalid_argument("--can: " + std::to_string(interfaces) + " interface(s) for the " +
                                std::to_string(map.buses.size()) + " bus(es) of " + source);
  }
  BusMapLayout layout;
  std::array<bool, kJoints> have_joint{};
  for (std::size_t i = 0; i < map.drives.size(); ++i) {
    const hil::DriveEntry& d = map.drives[i];
    const std::optional<std::size_t> j = IndexOf(kJointNames, d.joint);
    if (!j) {
      throw std::invalid_argument(source + ": drives: joint '" + d.joint + "' (node " +
                                  std::to_string(d.node) + ") is not one of " + Names(kJointNames));
    }
    if (have_joint[*j]) {
      throw std::invalid_argument(source + ": drives: joint '" + d.joint + "' has two drives");
    }
    have_joint[*j] = true;
    layout.drive[*j] = i;
    layout.drive_bus[*j] = BusIndex(map, d.bus, source, "drives: " + d.joint);
  }
  for (std::size_t j = 0; j < kJoints; ++j) {
    if (!have_joint[j]) {
      throw std::invalid_argument(source + ": drives: no drive for joint " +
                                  std::string(kJointNames[j]) + " (the controller needs all " +
                                  std::to_string(kJoints) + ")");
    }
  }
  std::array<bool, kCuffs> have_cuff{};
  for (std::size_t i = 0; i < map.sensors.size(); ++i) {
    const hil::SensorEntry& s = map.sensors[i];
    const std::optional<std::size_t> c = IndexOf(kCuffNames, s.name);
    if (!c) {
      throw std::invalid_argument(source + ": sensors: sensor '" + s.name + "' is not one of " +
                                  Names(kCuffNames));
    }
    if (s.profile != "robotous-rft") {
      throw std::invalid_argument(source + ": sensors: " + s.name + ": profile '" + s.profile +
                                  "' is not supported (robotous-rft)");
    }
    if (have_cuff[*c]) {
      throw std::invalid_argument(source + ": sensors: cuff " + s.name + " has two sensors");
    }
    have_cuff[*c] = true;
    layout.sensor[*c] = i;
    layout.sensor_bus[*c] = BusIndex(map, s.bus, source, "sensors: " + s.name);
  }
  for (std::size_t c = 0; c < kCuffs; ++c) {
    if (!have_cuff[c]) {
      throw std::invalid_argument(source + ": sensors: no sensor for cuff " +
                                  std::string(kCuffNames[c]));
    }
  }
  return layout;
}

}  // namespace exo::controller
