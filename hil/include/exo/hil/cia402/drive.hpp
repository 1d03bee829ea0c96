#pragma once
/// @file
/// An emulated CiA 402 CST servo drive on the bus: a canopen::SlaveNode over an object
/// dictionary loaded from an EDS (config/devices/cst_drive.eds by default), with the
/// Cia402StateMachine wired to it:
///
/// - 0x6040 controlword: every write (SDO at once, RPDO when latched at SYNC) is applied to the
///   state machine; 0x6041 statusword is updated after every state change, so an SDO upload or
///   the next TPDO always shows the current state.
/// - 0x6060 modes of operation: validated by the state machine (abort 0x06090030 for an
///   unsupported mode, 0x08000022 for a non-CST mode while torque can be produced); 0x6061
///   follows. 0x605A and 0x6007 are validated the same way (0x06090030 outside 0..8 / 0..3).
/// - At every SYNC, after the RPDOs are latched and before the TPDOs are sampled: the automatic
///   transitions run (Tick), the torque demand is computed from the state (see DriveFunction:
///   0x6071 + 0x60B2 clipped to +-0x6072 in Operation enabled / CST, the brake with 0x6072 as
///   its bound in Quick stop active (the plant brakes at its own rate), 0 otherwise; clipping
///   here or in the plant (PlantState::torque_limited) sets statusword bit 11), the plant is
///   stepped, and 0x6064 / 0x606C / 0x6077 are written from the plant.
/// - Fault(code): EMCY (code, error register bit by the code's class) and transition 13; the
///   fault reaction (power stage off) completes at the next Poll() or SYNC (transition 14). A
///   fault reset (transition 15) clears the error register and sends the error-reset EMCY.
/// - Connection lost -> the 0x6007 reaction: heartbeat consumer timeout (0x1016, error code
///   0x8130), RPDO1 timeout (0x1400:5 event timer [ms] while Operation enabled, 0 = off, EMCY
///   0x8250), SYNC timeout (0x2010 [ms], manufacturer-specific, while Operation enabled after a
///   first SYNC, 0 = off; EMCY 0x8100 "communication - generic": a master that keeps sending
///   its RPDOs and heartbeat but no SYNC, whose synchronous RPDOs are never applied), and the
///   node leaving NMT operational (error code 0x8100) while the drive is in Ready to switch on
///   or above.
/// - NMT reset node: the application objects are restored by the SlaveNode and the state
///   machine restarts (power-on: Not ready to switch on, then Switch on disabled).
///
/// Threading and time: single-threaded, one monotonic clock [ns], as SlaveNode. Start(),
/// HandleFrame() and Poll() are real-time safe (noexcept, no allocation).

#include <cstdint>
#include <filesystem>
#include <memory>

#include "exo/hil/canopen/frame_sink.hpp"
#include "exo/hil/canopen/object_dictionary.hpp"
#include "exo/hil/canopen/slave_node.hpp"
#include "exo/hil/cia402/state_machine.hpp"

namespace exo::hil::cia402 {

/// What the drive asks of the motor for the coming cycle.
struct PlantCommand {
  DriveFunction function = DriveFunction::kOff;
  /// kFollowTarget: the torque demand [per mille of 0x6076], already limited to +-0x6072.
  /// kBraking: the brake's torque bound [per mille of 0x6076, >= 0] (0x6072): the plant brings
  /// the joint to standstill with at most this torque and holds it, running the brake at its
  /// own rate as a drive's velocity loop does (not once per SYNC). kOff: 0.
  std::int16_t torque_per_mille = 0;
  /// The drive's holding-brake output: true = engaged. Engaged in every state but Operation
  /// enabled and Quick stop active (a CiA 402 drive releases the motor's holding brake when it
  /// enables the power stage to hold the joint itself, and lets the brake fall in again when it
  /// disables it). A plant without a holding brake ignores it.
  bool holding_brake = true;
};

/// What the motor reports at the SYNC (the drive's TPDO values).
struct PlantState {
  std::int32_t position_counts = 0;    ///< 0x6064 [encoder counts]
  std::int32_t velocity_counts_s = 0;  ///< 0x606C [counts/s]
  std::int16_t torque_per_mille = 0;   ///< 0x6077 [per mille of 0x6076]
  /// The plant limited the torque below the demand (its own current or torque limit):
  /// statusword bit 11, as the drive's 0x6072 clip.
  bool torque_limited = false;
};

/// The motor and load behind a drive (the simulator implements it). Called once per SYNC.
class DrivePlant {
 public:
  DrivePlant() = default;
  DrivePlant(const DrivePlant&) = delete;
  DrivePlant& operator=(const DrivePlant&) = delete;
  virtual ~DrivePlant() = default;
  /// Applies `command` for the coming cycle and fills `state` with the values sampled at this
  /// SYNC. Real-time path: must not block, throw or allocate.
  virtual void OnSync(const PlantCommand& command, PlantState& state) noexcept = 0;
};

/// Parameters of the emulated drive that are not in its object dictionary.
struct DriveParams {
  /// |velocity| at or below which the joint counts as standing still [counts/s]
  /// (completes a quick stop with 0x605A 1..4).
  std::int32_t standstill_counts_s = 2000;
  /// Statusword bit 8 (synchronised) is cleared when no SYNC came for this long [ns].
  std::int64_t sync_timeout_ns = 100'000'000;
  canopen::SlaveOptions slave;
};

/// Counters of a drive (monotonic).
struct DriveStats {
  std::uint64_t syncs = 0;                ///< SYNCs processed
  std::uint64_t connection_lost = 0;      ///< 0x6007 reactions triggered
  std::uint64_t rpdo_timeouts = 0;        ///< RPDO1 deadline misses
  std::uint64_t sync_timeouts = 0;        ///< SYNC deadline (0x2010) misses
  std::uint64_t cycles_without_sync = 0;  ///< RunWithoutSync() calls
  std::uint64_t faults_injected = 0;      ///< Fault() calls
  std::uint64_t torque_clipped = 0;       ///< cycles whose demand was clipped to 0x6072
};

/// See the file comment. Not copyable or movable (the node holds references into it).
class Cia402Drive {
 public:
  /// Builds the drive from an EDS. Throws canopen::EdsError / OdError when the EDS lacks an
  /// object the drive needs (0x6040, 0x6041, 0x6060, 0x6061, 0x605A, 0x6007, 0x6064, 0x606C,
  /// 0x6071, 0x6072, 0x6077 with their CiA 402 types; 0x60B2 and 0x603F optional), and
  /// std::invalid_argument for a bad node id. `sink` must outlive the drive.
  Cia402Drive(const std::filesystem::path& eds, std::uint8_t node_id, canopen::FrameSink& sink,
              const DriveParams& params = {});
  /// The same from an already built dictionary (moved in).
  Cia402Drive(canopen::ObjectDictionary od, std::uint8_t node_id, canopen::FrameSink& sink,
              const DriveParams& params = {});
  ~Cia402Drive();
  Cia402Drive(const Cia402Drive&) = delete;
  Cia402Drive& operator=(const Cia402Drive&) = delete;
  Cia402Drive(Cia402Drive&&) = delete;
  Cia402Drive& operator=(Cia402Drive&&) = delete;

  /// Installs the plant (nullptr: none; then position and velocity stay, torque actual =
  /// demand). The plant must outlive the drive or be replaced first.
  void SetPlant(DrivePlant* plant) noexcept { plant_ = plant; }

  /// Power-on: boot-up frame, pre-operational, state machine to Switch on disabled.
  void Start(std::int64_t now_ns) noexcept;
  /// Feeds one received frame (see canopen::SlaveNode::HandleFrame()).
  void HandleFrame(const CanFrame& frame, std::int64_t now_ns) noexcept;
  /// Timers (heartbeat, SDO, TPDO events, RPDO deadline, sync supervision, fault reaction).
  void Poll(std::int64_t now_ns) noexcept;
  /// The drive's own control cycle when no SYNC comes (the master stopped sending it): what a
  /// SYNC does after the RPDOs are latched, without latching or sending anything. The plant
  /// follows the current drive function (in Operation enabled the target latched at the last
  /// SYNC, in Quick stop active the brake, otherwise off) and 0x6064 / 0x606C / 0x6077 are
  /// sampled from it, so the automatic transitions (quick stop complete at standstill) run on
  /// a moving joint. Statusword bit 8 is left to the sync supervision (Poll()). The simulator
  /// calls it once per cycle period while the SYNC is lost (sim_bus.hpp, "Master loss").
  void RunWithoutSync(std::int64_t now_ns) noexcept;

  /// Fault injection: EMCY `error_code` + transition 13. With `persistent`, fault resets are
  /// refused until ClearFaultCondition().
  void Fault(std::uint16_t error_code, bool persistent = false) noexcept;
  /// The persistent fault condition has gone (the next fault reset is accepted).
  void ClearFaultCondition() noexcept { sm_.ClearFaultCondition(); }
  /// Statusword bit 7.
  void SetWarning(bool on) noexcept;

  [[nodiscard]] State state() const noexcept { return sm_.state(); }
  [[nodiscard]] std::uint16_t Statusword() const noexcept { return sm_.Statusword(); }
  [[nodiscard]] const Cia402StateMachine& machine() const noexcept { return sm_; }
  [[nodiscard]] canopen::SlaveNode& node() noexcept { return *node_; }
  [[nodiscard]] canopen::ObjectDictionary& od() noexcept { return od_; }
  [[nodiscard]] const PlantCommand& LastCommand() const noexcept { return command_; }
  [[nodiscard]] const DriveStats& stats() const noexcept { return stats_; }

 private:
  void Init();
  void Publish() noexcept;
  void AfterTransitions(Transitions t) noexcept;
  void OnSync(std::int64_t now_ns) noexcept;
  void ControlCycle() noexcept;
  void OnConnectionLost(std::uint16_t code) noexcept;
  void RestartMachine() noexcept;

  DriveParams params_;
  canopen::ObjectDictionary od_;
  std::unique_ptr<canopen::SlaveNode> node_;
  Cia402StateMachine sm_;
  DrivePlant* plant_ = nullptr;
  PlantCommand command_;
  PlantState plant_state_;
  DriveStats stats_;
  std::int64_t now_ns_ = 0;
  std::int64_t last_sync_ns_ = -1;
  std::int64_t last_rpdo_ns_ = -1;
  bool rpdo_timed_out_ = false;
  bool sync_timed_out_ = false;
  // Typed handles, resolved once (Init()).
  canopen::EntryRef<std::uint16_t> statusword_;
  canopen::EntryRef<std::int8_t> mode_display_;
  canopen::EntryRef<std::int16_t> target_torque_;
  canopen::EntryRef<std::uint16_t> max_torque_;
  canopen::EntryRef<std::int32_t> position_;
  canopen::EntryRef<std::int32_t> velocity_;
  canopen::EntryRef<std::int16_t> torque_actual_;
  std::optional<canopen::EntryRef<std::int16_t>> torque_offset_;
  std::optional<canopen::EntryRef<std::uint16_t>> rpdo1_event_timer_;
  std::optional<canopen::EntryRef<std::uint16_t>> sync_timeout_ms_;
};

}  // namespace exo::hil::cia402
