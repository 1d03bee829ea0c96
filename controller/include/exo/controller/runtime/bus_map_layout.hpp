#pragma once
/// @file
/// Where the controller finds its nine joints and three cuffs in a bus map, and whether the map
/// is one it can drive: a pure check of the loaded map (no channel, no file), done by
/// ExoskeletonHardware::Configure() before anything is opened.
///
/// Rules: at most kMaxBuses buses; with --can, one interface per bus; every drive's joint is one
/// of kJointNames and every joint has one drive; every sensor's name is one of kCuffNames with
/// the robotous-rft profile and every cuff has one sensor.

#include <array>
#include <cstddef>
#include <string>

#include "exo/controller/vocabulary.hpp"
#include "exo/hil/bus_map.hpp"

namespace exo::controller {

/// Most buses one hardware interface drives (one channel, master and bring-up each).
inline constexpr int kMaxBuses = 8;

/// Indices into a hil::BusMap, by joint (chain order, kJointNames) and by cuff (kCuffNames).
struct BusMapLayout {
  std::array<std::size_t, kJoints> drive{};      ///< map.drives index of joint j
  std::array<std::size_t, kCuffs> sensor{};      ///< map.sensors index of cuff c
  std::array<std::size_t, kJoints> drive_bus{};  ///< map.buses index of joint j's drive
  std::array<std::size_t, kCuffs> sensor_bus{};  ///< map.buses index of cuff c's sensor
};

/// Checks `map` (named `source` in messages) against the rules of the file comment and returns
/// where each joint and cuff is. `interfaces`: the number of --can interfaces given, 0 for none.
/// @throws std::invalid_argument "SOURCE: drives: joint 'XX' (node N) is not one of ..." and the
///         like, naming the entry and what was expected
BusMapLayout CheckBusMapLayout(const hil::BusMap& map, const std::string& source,
                               std::size_t interfaces);

}  // namespace exo::controller
