#pragma once
// Private to ExoskeletonHardware's sources (exoskeleton_hardware*.cpp): the dictionary objects
// it reads and writes, and the per-bus, per-joint and per-cuff records behind its pointers.
// Each record keeps its layout, fixed by Configure(), apart from what changes every cycle.

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "exo/controller/runtime/exoskeleton_hardware.hpp"
#include "exo/hil/canopen/frame_sink.hpp"
#include "exo/hil/cia402/objects.hpp"
#include "exo/hil/cia402/state_machine.hpp"
#include "exo/hil/hex_text.hpp"

namespace exo::controller {
namespace hardware_detail {

// The drive objects this interface reads and writes (CiA 402, exo/hil/cia402/objects.hpp).
inline constexpr std::uint16_t kStatusword = hil::cia402::idx::kStatusword;
inline constexpr std::uint16_t kPosition = hil::cia402::idx::kPositionActual;
inline constexpr std::uint16_t kVelocity = hil::cia402::idx::kVelocityActual;
inline constexpr std::uint16_t kTorqueActual = hil::cia402::idx::kTorqueActual;
inline constexpr std::uint16_t kControlword = hil::cia402::idx::kControlword;
inline constexpr std::uint16_t kTargetTorque = hil::cia402::idx::kTargetTorque;
inline constexpr std::uint16_t kMaxTorque = hil::cia402::idx::kMaxTorque;
inline constexpr std::uint16_t kCwQuickStop = 0x0002;
inline constexpr std::uint16_t kCwDisableVoltage = 0x0000;

inline bool PowerStageOn(std::uint16_t statusword) {
  const auto s = hil::cia402::StateFromStatusword(statusword);
  return !s || *s == hil::cia402::State::kOperationEnabled ||
         *s == hil::cia402::State::kQuickStopActive ||
         *s == hil::cia402::State::kFaultReactionActive;
}

inline std::string StateText(std::uint16_t statusword) {
  const auto s = hil::cia402::StateFromStatusword(statusword);
  return std::string(s ? hil::cia402::ToString(*s) : "unknown state") + " (statusword " +
         hil::HexText(statusword, 4) + ")";
}

}  // namespace hardware_detail

// One bus: its channel, the master and the bring-up of its drives.
struct ExoskeletonHardware::Bus {
  std::string name;   // bus-map name
  std::string iface;  // interface opened
  std::unique_ptr<hil::CanChannel> channel;
  // Everything the master sends, batched: one SendBatch() per flush (FlushAll()).
  std::unique_ptr<hil::canopen::BatchingSink> sink;
  std::unique_ptr<hil::canopen::Master> master;
  std::unique_ptr<hil::DriveBringup> bringup;
  std::vector<int> sensors;  // cuff indices on this bus
  hil::BringupPhase last_phase = hil::BringupPhase::kWaitBoot;
  std::int64_t last_cycle_ns = 0;  // the bring-up's last cycle (lock-step gate)
  // The worst state the channel was in since the last Read(): a bus-off followed by a restart
  // between two reads (a lock-step cycle waits up to its frame timeout) must still reach the
  // supervisor, which tests/faults proves with a 0.2 s bus-off.
  hil::BusState worst_state = hil::BusState::kErrorActive;
  // The bring-up's cycle (lock-step gate, BusFramesIn()): each drive's TPDO counts at it.
  struct TpdoCounts {
    std::uint8_t node = 0;
    std::uint64_t tpdo1 = 0;
    std::uint64_t tpdo2 = 0;
    bool has_tpdo2 = false;
  };
  std::vector<TpdoCounts> tpdos_at_cycle;
  // Sensors of this bus already streaming at the bring-up's cycle: cuff, readings at it.
  std::vector<std::pair<int, std::uint64_t>> readings_at_cycle;
};

// One drive, in chain order.
// One drive, by joint: its layout, fixed by Configure(), apart from what changes every cycle.
struct ExoskeletonHardware::Joint {
  struct Layout {
    const hil::DriveEntry* entry = nullptr;
    int bus = 0;
    hil::canopen::ObjectDictionary* image = nullptr;  // the master's mirror of the drive
    bool has_tpdo2 = false;
    int max_per_mille = 1000;       // 0x6072 [per mille of rated torque]
    double per_mille_per_nm = 0.0;  // 1000 / (rated [N m] x gear)
  };
  struct Cycle {
    std::uint64_t tpdo1_seen = 0, tpdo2_seen = 0;  // TpdoStatus().received at StartCycle()
    std::uint64_t emcy_seen = 0;
    // MasterNodeStatus::boot_count at the first Read() (the bring-up's boot-ups are history);
    // UINT64_MAX until then.
    std::uint64_t boots_seen = UINT64_MAX;
    DriveState state;
  };
  Layout layout;
  Cycle cycle;
};

// One F/T sensor, by cuff.
// (its layout, fixed by Configure(), apart from what changes every cycle)
struct ExoskeletonHardware::Sensor {
  struct Layout {
    const hil::SensorEntry* entry = nullptr;
    int bus = 0;
    std::unique_ptr<hil::rft::FtSensorProfile> profile;
  };
  struct Cycle {
    hil::rft::FtDecodeState decode;
    hil::rft::FtReading reading;
    std::uint64_t readings_seen = 0;  // decode.readings at StartCycle()
    SensorState state;
  };
  Layout layout;
  Cycle cycle;
};

}  // namespace exo::controller
