#pragma once
/// @file
/// What the safety supervisor detected, as enums and a fixed-capacity ring buffer the runtime
/// drains and prints or writes (docs/safety.md lists every fault). No heap memory.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace exo::controller {

/// The supervisor's state. Ordered by severity; latched (it only rises) until Reset().
enum class SupervisorState : std::uint8_t {
  kRunning,    ///< the law's torque, limited (walls, velocity check, torque and rate limits)
  kHold,       ///< force feedback off: gravity compensation + joint damping (+ walls), limited
  kQuickStop,  ///< every drive commanded quick stop (controlword 0x0002), torque 0
  kDisabled,   ///< every drive commanded disable voltage (0x0000), torque 0 (also the initial)
};
/// "running", "hold", "quick stop", "disabled".
std::string_view ToString(SupervisorState s) noexcept;

/// What the supervisor asks of one drive this cycle; the runtime turns it into a controlword.
enum class DriveCommand : std::uint8_t {
  kEnable,          ///< keep (or walk to) Operation enabled: 0x000F once enabled
  kQuickStop,       ///< quick stop: 0x0002
  kDisableVoltage,  ///< disable voltage: 0x0000
};
/// "enable", "quick stop", "disable voltage".
std::string_view ToString(DriveCommand c) noexcept;
/// The CiA 402 controlword of a command once the drive is enabled (0x000F, 0x0002, 0x0000).
[[nodiscard]] std::uint16_t Controlword(DriveCommand c) noexcept;

/// Every condition the supervisor detects. docs/safety.md: detection, safe state, cycles, reset.
enum class FaultKind : std::uint8_t {
  kNone,
  // sensor faults -> kHold
  kSensorTimeout,    ///< more than max_missed_cycles consecutive cycles without a reading
  kSensorNonFinite,  ///< a raw value is NaN or infinite
  kSensorRange,      ///< |F| >= force range, |T| >= torque range, or the overload flag
  kSensorStuck,      ///< bit-identical for stuck_cycles cycles while another sensor changed
  // joint motion -> kHold
  kVelocityLimit,     ///< |qd| above the velocity limit
  kPositionLimit,     ///< q beyond the URDF limit (the wall did not hold)
  kCommandNonFinite,  ///< the law's tau_cmd held NaN or infinity
  // drive / bus faults -> kQuickStop
  kDriveTimeout,      ///< more than max_missed_cycles consecutive cycles without TPDO1
  kDriveFault,        ///< statusword Fault bit (bit 3) set
  kDriveNotEnabled,   ///< a drive left Operation enabled while the supervisor was running/holding
  kEmergency,         ///< an EMCY with a non-zero error code
  kHeartbeatLost,     ///< the runtime's heartbeat consumer reported the drive lost
  kBusOff,            ///< a bus went bus-off
  kJointNonFinite,    ///< a measured q or qd is NaN or infinite
  kGravityNonFinite,  ///< hold needed the law's tau_gravity and it was not finite
  kHoldVelocity,      ///< still above the velocity limit hold_velocity_cycles cycles into hold
  kShutdownRequest,   ///< RequestShutdown() (SIGINT, SIGTERM, end of run)
  // -> kDisabled
  kQuickStopTimeout,  ///< quick_stop_cycles in quick stop elapsed: disable voltage
  // warning only (no state change)
  kBusErrorPassive,  ///< a bus went error-passive (or warning); logged, no state change
  kMissedFrame,      ///< a frame missed but still within max_missed_cycles (held; logged once)
};
inline constexpr int kFaultKinds = static_cast<int>(FaultKind::kMissedFrame) + 1;
/// "none", "sensor timeout", ... (docs/safety.md uses the same names).
std::string_view ToString(FaultKind k) noexcept;
/// The state a fault leads to (kRunning for kNone and the warnings).
[[nodiscard]] SupervisorState SafeState(FaultKind k) noexcept;

/// What a FaultRecord's `index` counts.
enum class FaultSource : std::uint8_t {
  kNone,    ///< index unused
  kJoint,   ///< joint/drive index 0..8 in chain order
  kSensor,  ///< cuff index 0 UA, 1 FA, 2 HA
  kNode,    ///< CANopen node id (EMCY)
  kBus,     ///< bus index in SafetyInput::buses
};
/// "none", "joint", "sensor", "node", "bus".
std::string_view ToString(FaultSource s) noexcept;

/// One entry of the fault log.
struct FaultRecord {
  std::uint64_t cycle = 0;  ///< supervisor cycle (Step() count since construction)
  FaultKind kind = FaultKind::kNone;
  FaultSource source = FaultSource::kNone;
  std::uint16_t index = 0;  ///< joint, cuff, node or bus (see source)
  std::uint8_t axis = 0;    ///< sensor axis 0..5 (Fx..Tz) where relevant, else 0
  /// The offending value: the measured value (rad, rad/s, N, N m), the EMCY code, the
  /// statusword, the consecutive misses, the bus state as a number.
  double value = 0.0;
};

/// Fixed-capacity ring buffer of FaultRecord. When full, the oldest entry is overwritten and
/// counted in overwritten(). noexcept, no heap memory.
template <std::size_t Capacity>
class FaultRing {
 public:
  static_assert(Capacity > 0);
  /// Appends; overwrites the oldest when full.
  void Push(const FaultRecord& r) noexcept {
    if (size_ == Capacity) {
      head_ = (head_ + 1) % Capacity;
      --size_;
      ++overwritten_;
    }
    entries_[(head_ + size_) % Capacity] = r;
    ++size_;
    ++total_;
  }
  /// Removes the oldest entry into `out`; false when empty.
  bool Pop(FaultRecord& out) noexcept {
    if (size_ == 0) return false;
    out = entries_[head_];
    head_ = (head_ + 1) % Capacity;
    --size_;
    return true;
  }
  /// The i-th oldest entry, 0 <= i < size().
  [[nodiscard]] const FaultRecord& operator[](std::size_t i) const noexcept {
    return entries_[(head_ + i) % Capacity];
  }
  [[nodiscard]] std::size_t size() const noexcept { return size_; }
  [[nodiscard]] static constexpr std::size_t capacity() noexcept { return Capacity; }
  [[nodiscard]] std::uint64_t total() const noexcept { return total_; }  ///< ever pushed
  [[nodiscard]] std::uint64_t overwritten() const noexcept { return overwritten_; }
  void Clear() noexcept { head_ = size_ = 0; }

 private:
  std::array<FaultRecord, Capacity> entries_{};
  std::size_t head_ = 0, size_ = 0;
  std::uint64_t total_ = 0, overwritten_ = 0;
};

inline constexpr std::size_t kFaultLogCapacity = 128;
using FaultLog = FaultRing<kFaultLogCapacity>;

}  // namespace exo::controller
