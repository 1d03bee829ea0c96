#pragma once
/// @file
/// ExoskeletonHardware: the controller's one hardware interface over the CAN buses of the bus
/// map (in the manner of a ros2_control SystemInterface). The same code drives exo-sim on vcan
/// and the real exoskeleton on can0; only the interface names differ.
///
/// Lifecycle (docs/controller.md, "Lifecycle"):
///  - construct: stores the options; no I/O.
///  - Configure(): loads the bus map and, per drive, its EDS (as the master's mirror); opens one
///    CanChannel per bus (the factory decides which kind; SocketCanChannel by default); builds
///    one canopen::Master and one hil::DriveBringup per bus; maps each drive to its joint in
///    chain order (SC1 .. WR3) and each F/T sensor to its cuff (UA, FA, HA). Throws
///    std::runtime_error subclasses naming the file, key or interface.
///  - Activate(): the identity read of every F/T sensor (RFT 0x02: its serial number must be
///    the bus map's for those ids, no two alike: a swapped cable is refused once the drives are
///    configured, before any is enabled), start command 0x0B to every F/T sensor, then the bring-up
///    of every drive of every bus (DriveBringup: boot-up, identity, device type, rated torque, SDO
///    configuration with 0x60C2, PDO remap, NMT start, CiA 402 walk with zero torque; fault reset
///    only when allowed), then, with the drives enabled at zero torque, a wait of at most
///    sensor_start_cycles for the sensors that have not sent a reading during the walk's SYNCs
///    (so the run starts the cycle the drives are enabled). Blocking. Refuses (returns false and
///    FailureReason() names the node or sensor and why) when any check fails on any bus; then
///    every drive has been sent disable voltage (0x0000) with zero torque and none is enabled.
///  - run: per cycle StartCycle() (SYNC on every bus), Spin() until CycleComplete() or a
///    deadline, Read(), the caller's computation, Write() (controlwords and target torques into
///    the mirrors, then every RPDO). All noexcept and allocation-free; drops are counted.
///    Frames go out in batches (canopen::BatchingSink, one sendmmsg per bus): StartCycle() and
///    Spin() send what is queued; Write() sends its RPDOs at once in real-time pacing and, in
///    lock-step, leaves them for the next StartCycle() to send with its SYNC in one call (RPDOs
///    first, so the order on the bus is that of unbatched sends). Spin() takes the frames a
///    batch at a time (ReceiveBatch, one recvmmsg drains a socket).
///  - Deactivate(): the safe state, sent on the bus: target torque 0 with quick stop (0x0002)
///    until every drive left Operation enabled or `quick_stop_cycles` passed, then disable
///    voltage (0x0000) until every statusword confirms it or `disable_cycles` passed; stop
///    command 0x0C to every sensor; NMT enter pre-operational. Blocking; never throws.
///
/// Not copyable or movable (the masters hold pointers into the mirrors). Single-threaded.

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "exo/controller/law/control_law.hpp"
#include "exo/controller/runtime/bus_map_layout.hpp"
#include "exo/hil/bus_map.hpp"
#include "exo/hil/can_channel.hpp"
#include "exo/hil/candump_log.hpp"
#include "exo/hil/canopen/emcy.hpp"
#include "exo/hil/canopen/master.hpp"
#include "exo/hil/drive_bringup.hpp"
#include "exo/hil/rft/ft_sensor_profile.hpp"

namespace exo::hil {
class SocketCanPoller;
}  // namespace exo::hil
namespace exo::controller {

/// One drive's state as read this cycle (joint side, chain order).
struct DriveState {
  std::uint8_t node = 0;         ///< CANopen node id
  std::uint8_t bus = 0;          ///< index into HardwareState::buses
  double position_rad = 0.0;     ///< 0x6064 -> joint angle [rad] (counts_per_rev, gear ratio)
  double velocity_rad_s = 0.0;   ///< 0x606C -> joint velocity [rad/s]
  double torque_nm = 0.0;        ///< 0x6077 per mille -> joint torque [N m] (rated torque, gear)
  std::uint16_t statusword = 0;  ///< 0x6041
  bool tpdo1_fresh = false;      ///< TPDO1 (statusword, position, torque) arrived this cycle
  bool tpdo2_fresh = false;      ///< TPDO2 (velocity) arrived this cycle
  std::uint32_t tpdo1_missed_in_row = 0;  ///< consecutive cycles without TPDO1
  std::uint64_t tpdo1_missed = 0;         ///< cycles without TPDO1 since activation
  std::uint64_t tpdo2_missed = 0;         ///< cycles without TPDO2 since activation
  bool heartbeat_lost = false;            ///< the master's heartbeat consumer timed out
  hil::canopen::NmtState nmt = hil::canopen::NmtState::kInitialising;  ///< last heartbeat
  /// Boot-ups (0x700 + node #00) received since the last Read(), from the second Read() on:
  /// the drive has reset mid-run (its configuration is gone).
  std::uint32_t new_boots = 0;
  std::uint32_t new_emcy = 0;             ///< EMCYs received since the last Read()
  std::uint64_t emcy_count = 0;           ///< EMCYs received since Configure()
  hil::canopen::EmcyMessage last_emcy{};  ///< newest EMCY (valid when emcy_count > 0)
  /// The EMCYs of this cycle, oldest first (min(new_emcy, 8) valid; the master keeps 8).
  std::array<hil::canopen::EmcyMessage, 8> emcy{};
};

/// One F/T sensor's reading of this cycle (sensor frame).
struct SensorState {
  Wrench wrench = Wrench::Zero();   ///< newest reading [N, N m] (held when none came)
  std::uint8_t overload_mask = 0;   ///< the profile's overload bits of that reading
  bool fresh = false;               ///< a complete reading arrived this cycle
  std::uint32_t missed_in_row = 0;  ///< consecutive cycles without a reading
  std::uint64_t missed = 0;         ///< cycles without a reading since activation
  std::uint64_t dropped = 0;        ///< frames the decoder dropped (orphan, unpaired, malformed)
};

/// One bus.
struct BusStatus {
  /// The worst state since the previous read(), from the channel's error frames (a bus-off and
  /// its restart within one cycle still report kBusOff).
  hil::BusState state = hil::BusState::kErrorActive;
  std::uint64_t tx_failed = 0;   ///< frames the channel refused (full, bus-off, error)
  std::uint64_t rx_dropped = 0;  ///< frames lost before reception (queue full, kernel)
};

/// Everything Read() reports. Fixed size, no heap memory.
struct HardwareState {
  std::uint64_t cycle = 0;   ///< cycles (SYNCs) since activation, 1 = the first
  std::int64_t sync_ns = 0;  ///< time StartCycle() sent this cycle's SYNC [ns, monotonic]
  std::array<DriveState, kJoints> drives{};
  std::array<SensorState, kCuffs> sensors{};
  std::array<BusStatus, kMaxBuses> buses{};
  int num_buses = 0;
  bool complete = false;  ///< every expected frame of this cycle arrived
};

/// What Write() sends: one controlword and one joint torque per drive (chain order).
struct HardwareCommand {
  std::array<std::uint16_t, kJoints> controlword{};  ///< 0x6040
  JointVector torque_nm = JointVector::Zero();       ///< joint torque [N m] -> 0x6071
};

/// Counters of Write().
struct WriteStats {
  std::array<std::uint64_t, kJoints> clamped{};  ///< commands clipped to 0x6072 / int16
  std::uint64_t non_finite = 0;                  ///< non-finite torques sent as 0
};

/// Parameters of the hardware interface.
struct HardwareOptions {
  std::filesystem::path bus_map;  ///< the bus map YAML (EDS paths are relative to its folder)
  /// Interface per bus, in the bus map's order; empty = the buses' own names.
  std::vector<std::string> interfaces;
  /// Cycle period, timeouts, fault reset, heartbeats. `rpdo_timeout_ms` unset in lock-step: the
  /// drives' RPDO deadline becomes the heartbeat timeout (3 drive heartbeat periods when 0), at
  /// least frame_timeout + 2 periods (a lock-step cycle's longest wait), not the bus map's.
  hil::BringupOptions bringup;
  std::int64_t sdo_timeout_ns = 500'000'000;  ///< SDO response timeout [ns]
  /// Cycles after the drives were enabled within which every sensor must have answered (the
  /// start command goes out before the bring-up).
  int sensor_start_cycles = 20;
  int quick_stop_cycles = 40;  ///< Deactivate(): quick stop at most this many cycles
  int disable_cycles = 20;     ///< Deactivate(): disable voltage at most this many cycles
  bool lock_step = true;       ///< bring-up and shutdown cycles paced by the frames
  /// Lock-step: longest wait for a cycle's frames before the next cycle [ns].
  std::int64_t frame_timeout_ns = 100'000'000;
  /// Bus log (candump -l) of every frame on every bus, our own included, with the kernel's
  /// timestamps; empty = none. The default channels are then opened to receive their own
  /// frames (a test's ChannelFactory decides for itself).
  std::filesystem::path bus_log;
};

class ExoskeletonHardware;

/// Time and waiting, so tests can run the hardware on a simulated clock with in-process drives.
class RuntimeClock {
 public:
  virtual ~RuntimeClock() = default;
  /// Monotonic time [ns].
  virtual std::int64_t Now() noexcept = 0;
  /// Waits until a frame may be waiting on one of `hw`'s channels or `timeout_ns` passed.
  virtual void Wait(ExoskeletonHardware& hw, std::int64_t timeout_ns) noexcept = 0;
  /// True when the run should stop (SIGINT / SIGTERM).
  virtual bool StopRequested() noexcept { return false; }
};

/// CLOCK_MONOTONIC, poll() on the channels, and the tool's SIGINT/SIGTERM flag.
class MonotonicClock final : public RuntimeClock {
 public:
  std::int64_t Now() noexcept override;
  void Wait(ExoskeletonHardware& hw, std::int64_t timeout_ns) noexcept override;
  bool StopRequested() noexcept override;
};

/// Opens the channel of one bus: `iface` is the interface the options name for `bus`.
using ChannelFactory = std::function<std::unique_ptr<hil::CanChannel>(const hil::BusEntry& bus,
                                                                      const std::string& iface)>;

/// Result of Deactivate().
struct DeactivateResult {
  bool confirmed = false;  ///< every drive's last statusword reads neither enabled nor quick stop
  int cycles = 0;          ///< cycles sent for the shutdown
  std::string detail;      ///< "node 5 (EL1) still Operation enabled" when not confirmed
};

/// See the file comment.
class ExoskeletonHardware {
 public:
  /// @param factory opens the channels; empty = SocketCanChannel on the interface name.
  explicit ExoskeletonHardware(HardwareOptions options, ChannelFactory factory = {});
  ~ExoskeletonHardware();
  ExoskeletonHardware(const ExoskeletonHardware&) = delete;
  ExoskeletonHardware& operator=(const ExoskeletonHardware&) = delete;
  ExoskeletonHardware(ExoskeletonHardware&&) = delete;
  ExoskeletonHardware& operator=(ExoskeletonHardware&&) = delete;

  // ---- lifecycle (not real time) ----

  /// See the file comment. Throws hil::BusMapError, hil::canopen::EdsError, std::runtime_error
  /// (interface cannot be opened), std::invalid_argument (the map lacks a joint or cuff, or has
  /// a joint or cuff the controller does not know, or a wrong number of interfaces).
  void Configure();
  /// Torque [N m] to command during the CiA 402 walk from the joint positions [rad] the drives
  /// report (e.g. gravity compensation), so that a drive holds the arm from the cycle it is
  /// enabled instead of letting it fall for the rest of the walk. Not real-time.
  using HoldTorque = std::function<void(const JointVector& q, JointVector& tau)>;

  /// The bring-up; true when every drive is in Operation enabled and every sensor streams.
  /// `progress` (may be empty) is told each phase change of each bus; `hold` (may be empty:
  /// zero torque) gives the torque of the walk's cycles.
  bool Activate(RuntimeClock& clock, const std::function<void(std::string_view)>& progress = {},
                const HoldTorque& hold = {});
  /// The joint torque [N m] of the last Write() or walk cycle (what the drives apply next).
  [[nodiscard]] const JointVector& LastTorque() const noexcept { return last_torque_; }
  /// The safe state on the bus; see the file comment. Safe to call in any state.
  DeactivateResult Deactivate(RuntimeClock& clock) noexcept;

  [[nodiscard]] const std::string& FailureReason() const noexcept { return failure_; }
  /// The node the failure is about (0: none, or a sensor / the whole bus).
  [[nodiscard]] std::uint8_t FailedNode() const noexcept { return failed_node_; }
  [[nodiscard]] bool Active() const noexcept { return active_; }

  // ---- run time (noexcept, no allocation) ----

  /// Sends SYNC on every bus (after whatever is queued: the RPDOs of a lock-step Write()) and
  /// starts collecting this cycle's frames.
  void StartCycle(std::int64_t now_ns) noexcept;
  /// Receives every waiting frame on every bus and hands it to the master or sensor decoder;
  /// runs the masters' timers (heartbeats, SDO).
  void Spin(std::int64_t now_ns) noexcept;
  /// True when every TPDO of every drive and a reading of every sensor arrived since
  /// StartCycle().
  [[nodiscard]] bool CycleComplete() const noexcept;
  /// This cycle's state; counts the missing frames (call once per cycle, after collecting).
  void Read(HardwareState& out) noexcept;
  /// Controlword and target torque (N m -> per mille, rounded, clamped to the drive's 0x6072 and
  /// to int16) into every mirror, then every RPDO on every bus (sent now in real-time pacing,
  /// with the next StartCycle()'s SYNC in lock-step).
  void Write(const HardwareCommand& command) noexcept;
  /// Waits for frames on the channels (poll(2) for SocketCAN, the first channel otherwise).
  void WaitForFrames(std::int64_t timeout_ns) noexcept;

  // ---- observation ----

  [[nodiscard]] int NumBuses() const noexcept { return static_cast<int>(buses_.size()); }
  [[nodiscard]] const hil::BusMap& Map() const noexcept { return map_; }
  [[nodiscard]] const hil::canopen::MasterStats& MasterStatsOf(int bus) const noexcept;
  [[nodiscard]] const hil::DriveEntry& DriveOf(int joint) const noexcept;
  [[nodiscard]] const WriteStats& Stats() const noexcept { return write_stats_; }
  /// Per-mille value of a joint torque [N m] for joint `joint`, before clamping.
  [[nodiscard]] double PerMille(int joint, double torque_nm) const noexcept;
  /// Drive `joint`'s peak torque 0x6072 [per mille].
  [[nodiscard]] int MaxPerMille(int joint) const noexcept;
  /// Whether every drive's statusword of the last Read() says Operation enabled.
  [[nodiscard]] bool AllEnabled() const noexcept;

 private:
  struct Bus;
  struct Joint;
  struct Sensor;
  void Fail(std::uint8_t node, std::string reason);
  /// Activate()'s first step: the identity read to every sensor; returns each sensor's count of
  /// identity answers before it.
  std::array<std::uint64_t, kCuffs> SendIdentityReads();
  /// Once a bus is configured, before the CiA 402 walk: every sensor answered by `deadline_ns`
  /// (waits for it) with the
  /// bus map's serial number (where it has one), no two alike; else Fail().
  void CheckSensorIdentities(RuntimeClock& clock, const std::array<std::uint64_t, kCuffs>& before,
                             std::int64_t deadline_ns);
  /// Activate(): Fail() on the first EMCY with a non-zero code among joint `joint`'s `count`
  /// newest (`newest` newest first, or oldest first).
  void FailOnStartupEmcy(std::size_t joint, std::uint64_t count,
                         const std::array<hil::canopen::EmcyMessage, 8>& newest, bool newest_first);
  /// options_.bringup with the lock-step RPDO deadline (see HardwareOptions::bringup).
  [[nodiscard]] hil::BringupOptions EffectiveBringup() const;
  void SafeCycles(RuntimeClock& clock, int max_cycles, const std::function<bool()>& done) noexcept;
  void CollectCycle(RuntimeClock& clock, std::int64_t start) noexcept;
  [[nodiscard]] bool BusFramesIn(const Bus& bus) const noexcept;
  void NoteBusCycle(Bus& bus);
  /// Sends every frame the masters queued (one SendBatch() per bus).
  void FlushAll() noexcept;

  HardwareOptions options_;
  ChannelFactory factory_;
  hil::BusMap map_;
  std::vector<std::unique_ptr<Bus>> buses_;
  std::array<std::unique_ptr<Joint>, kJoints> joints_;
  std::array<std::unique_ptr<Sensor>, kCuffs> sensors_;
  std::unique_ptr<hil::SocketCanPoller> poller_;   // when every channel is a SocketCanChannel
  std::unique_ptr<hil::CandumpRecorder> bus_log_;  // HardwareOptions::bus_log
  std::array<hil::ReceivedFrame, 64> rx_{};        // one ReceiveBatch() of Spin()
  WriteStats write_stats_;
  JointVector last_torque_ = JointVector::Zero();
  std::uint64_t cycle_ = 0;
  std::int64_t sync_ns_ = 0;
  bool configured_ = false;
  bool active_ = false;
  std::string failure_;
  std::uint8_t failed_node_ = 0;
};

}  // namespace exo::controller
