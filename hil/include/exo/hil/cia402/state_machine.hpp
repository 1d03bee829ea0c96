#pragma once
/// @file
/// The CiA 402 drive state machine ("power drive system" FSA), pure logic without a bus.
///
/// States and transitions (numbers as in CiA 402-2 / IEC 61800-7-201):
/// ```
///  power on --0--> Not ready to switch on --1 (automatic, first Tick)--> Switch on disabled
///  Switch on disabled  --2 shutdown--> Ready to switch on
///  Ready to switch on  --3 switch on--> Switched on   (--3+4 with "switch on + enable op")
///  Switched on         --4 enable operation--> Operation enabled
///  Operation enabled   --5 disable operation--> Switched on
///  Switched on         --6 shutdown--> Ready to switch on
///  Ready to switch on  --7 disable voltage | quick stop--> Switch on disabled
///  Operation enabled   --8 shutdown--> Ready to switch on
///  Operation enabled   --9 disable voltage--> Switch on disabled
///  Switched on         --10 disable voltage | quick stop--> Switch on disabled
///  Operation enabled   --11 quick stop--> Quick stop active
///  Quick stop active   --12 stop complete (0x605A 0..4) | disable voltage--> Switch on disabled
///  any non-fault state --13 fault--> Fault reaction active
///  Fault reaction active --14 reaction complete (next Tick)--> Fault
///  Fault               --15 fault reset (RISING edge of controlword bit 7)--> Switch on disabled
///  Quick stop active   --16 enable operation (0x605A 5..8 only)--> Operation enabled
/// ```
/// Command decoding (controlword 0x6040, x = don't care): shutdown 0xxx x110, switch on
/// 0xxx 0111, switch on + enable operation 0xxx 1111, disable voltage xxxx xx0x, quick stop
/// xxxx x01x, disable operation 0xxx 0111, enable operation 0xxx 1111, fault reset: bit 7 goes
/// 0 -> 1. In the fault states only the fault reset is evaluated.
///
/// Modes: CST (10) is operated. CSP (8) and "no mode" (0) are recognised: 0x6060 accepts them
/// and 0x6061 displays them, but the emulated drive has no position loop, so it REFUSES to
/// enable operation (transitions 4 and 16 are not taken, the drive stays in Switched on /
/// Quick stop active and counts the refusal) rather than guess a torque. While the power stage
/// can produce torque (Operation enabled, Quick stop active), 0x6060 only accepts CST (abort
/// 0x08000022 otherwise). Any other mode is refused with abort 0x06090030. The setters return the
/// SDO abort code (canopen::SdoAbortCode) a write of the object gets.
///
/// Every call is noexcept, allocation-free and real-time safe. Not thread-safe: one owner.

#include <cstdint>
#include <optional>
#include <string_view>

#include "exo/hil/canopen/types.hpp"
#include "exo/hil/cia402/objects.hpp"

namespace exo::hil::cia402 {

/// The eight states of the CiA 402 state machine.
enum class State : std::uint8_t {
  kNotReadyToSwitchOn,
  kSwitchOnDisabled,
  kReadyToSwitchOn,
  kSwitchedOn,
  kOperationEnabled,
  kQuickStopActive,
  kFaultReactionActive,
  kFault,
};

/// Human-readable state name as in CiA 402 ("Operation enabled", ...).
std::string_view ToString(State s) noexcept;

/// The state encoded in a statusword (mask 0x4F or 0x6F per canopen-facts.md), or nullopt when
/// the bits match no state.
std::optional<State> StateFromStatusword(std::uint16_t statusword) noexcept;

/// The state bits (0..3, 5, 6) of a statusword for `s`; other bits zero.
std::uint16_t StateBits(State s) noexcept;

/// Quick stop option code 0x605A (i16), CiA 402 values 0..8.
enum class QuickStopOption : std::int16_t {
  kDisableDrive = 0,       ///< disable drive function (coast), then Switch on disabled
  kSlowDownRamp = 1,       ///< slow down ramp, then Switch on disabled
  kQuickStopRamp = 2,      ///< quick stop ramp, then Switch on disabled (EDS default)
  kCurrentLimit = 3,       ///< stop at current limit, then Switch on disabled
  kVoltageLimit = 4,       ///< stop at voltage limit, then Switch on disabled
  kSlowDownRampStay = 5,   ///< slow down ramp, stay in Quick stop active
  kQuickStopRampStay = 6,  ///< quick stop ramp, stay in Quick stop active
  kCurrentLimitStay = 7,   ///< current limit, stay in Quick stop active
  kVoltageLimitStay = 8,   ///< voltage limit, stay in Quick stop active
};

/// Abort connection option code 0x6007 (i16): the drive's reaction to "connection lost"
/// (heartbeat consumer timeout, RPDO timeout, NMT stop while enabled).
enum class AbortConnectionOption : std::int16_t {
  kNoAction = 0,
  kFault = 1,           ///< raise a fault (EMCY, Fault reaction active -> Fault)
  kDisableVoltage = 2,  ///< execute the disable voltage command
  kQuickStop = 3,       ///< execute the quick stop command
};

/// What the power stage should do this cycle, derived from the state (and the mode).
enum class DriveFunction : std::uint8_t {
  kOff,           ///< power stage disabled: no torque, the joint coasts
  kPoweredIdle,   ///< power stage on (Switched on, or Operation enabled outside CST): torque 0
  kFollowTarget,  ///< CST, Operation enabled: apply 0x6071 + 0x60B2, limited by 0x6072
  kBraking,       ///< quick stop: bring the joint to standstill (and hold it for 0x605A 5..8)
};

/// Bit set of transition numbers: bit n set = transition n was taken. 0 = none.
using Transitions = std::uint32_t;
/// The Transitions bit for transition `n` (0..16).
constexpr Transitions TransitionBit(unsigned n) noexcept { return Transitions{1} << n; }

/// Inputs of the automatic transitions, sampled once per cycle.
struct TickInput {
  /// The joint is at standstill (|velocity| below the drive's threshold): completes a quick
  /// stop with 0x605A 1..4 (transition 12); with 5..8 the drive stays in Quick stop active,
  /// holding, and sets statusword bit 10 (target reached: the quick stop is finished).
  bool standstill = false;
};

/// Counters of refused requests (monotonic).
struct StateMachineCounters {
  std::uint32_t enable_refused_mode = 0;  ///< enable operation refused: mode is not CST
  std::uint32_t fault_reset_refused = 0;  ///< fault reset edge while the fault persists
  std::uint32_t faults = 0;               ///< faults raised (transition 13 or while faulted)
};

/// The CiA 402 state machine of one drive. See the file comment.
class Cia402StateMachine {
 public:
  /// Powers on: performs transition 0 (state Not ready to switch on, mode 0, 0x605A = 2,
  /// 0x6007 = 1, last controlword 0).
  Cia402StateMachine() noexcept;

  /// Processes a controlword just written (by SDO or an RPDO latched at SYNC).
  /// @returns the transitions taken (possibly none).
  Transitions ApplyControlword(std::uint16_t controlword) noexcept;

  /// Automatic transitions: 1 (initialisation done), 14 (fault reaction done: the emulated
  /// fault reaction is "disable the power stage", complete by the next cycle) and 12 (quick stop
  /// with 0x605A 1..4 complete once `in.standstill`; with 5..8 bit 10 is set then). Call once
  /// per cycle, after the statusword of the cycle has been sampled, so Fault reaction active
  /// is visible for one cycle.
  Transitions Tick(const TickInput& in) noexcept;

  /// A fault occurred (transition 13 from any non-fault state). Records `error_code` as
  /// 0x603F. When `persistent`, fault resets are refused until ClearFaultCondition().
  /// @returns the transitions taken (none when already in a fault state).
  Transitions RaiseFault(std::uint16_t error_code, bool persistent = false) noexcept;

  /// The persistent fault condition has gone; the next fault reset edge is accepted.
  void ClearFaultCondition() noexcept { fault_persists_ = false; }

  /// Applies the 0x6007 reaction to a lost connection. `error_code` is used for option 1
  /// (e.g. err::kHeartbeat, err::kRpdoTimeout).
  Transitions ConnectionLost(std::uint16_t error_code) noexcept;

  /// Writes 0x6060. @returns kNone when accepted, kValueRangeExceeded (0x06090030) for an
  /// unsupported mode, kWrongDeviceState (0x08000022) for a non-CST mode while torque can be
  /// produced: the SDO abort code a write of 0x6060 gets.
  canopen::SdoAbortCode SetModeOfOperation(std::int8_t mode) noexcept;
  /// Writes 0x605A. @returns kNone, or kValueRangeExceeded outside 0..8.
  canopen::SdoAbortCode SetQuickStopOption(std::int16_t code) noexcept;
  /// Writes 0x6007. @returns kNone, or kValueRangeExceeded outside 0..3.
  canopen::SdoAbortCode SetAbortConnectionOption(std::int16_t code) noexcept;

  /// Statusword bit 7 (warning), set by the drive.
  void SetWarning(bool on) noexcept { warning_ = on; }
  /// Statusword bit 8 (CST: in sync with the fieldbus SYNC), set by the drive.
  void SetSynchronised(bool on) noexcept { synchronised_ = on; }
  /// Statusword bit 11 (internal limit active: the torque demand was clipped), set by the drive.
  void SetInternalLimit(bool on) noexcept { internal_limit_ = on; }

  /// Statusword 0x6041: state bits, bit 4 voltage enabled (Ready to switch on, Switched on,
  /// Operation enabled, Quick stop active), bit 7 warning, bit 8 synchronised, bit 9 remote
  /// (always 1: the drive is commanded over CANopen), bit 11 internal limit, bit 12 follows
  /// target (Operation enabled in CST). Bit 10 (target reached) is 0: reserved in CST.
  [[nodiscard]] std::uint16_t Statusword() const noexcept;

  [[nodiscard]] State state() const noexcept { return state_; }
  /// Modes of operation display 0x6061.
  [[nodiscard]] std::int8_t ModeDisplay() const noexcept { return mode_; }
  /// Error code 0x603F (0 after a successful fault reset).
  [[nodiscard]] std::uint16_t ErrorCode() const noexcept { return error_code_; }
  [[nodiscard]] QuickStopOption quick_stop_option() const noexcept { return quick_stop_; }
  [[nodiscard]] AbortConnectionOption abort_connection_option() const noexcept {
    return abort_connection_;
  }
  /// What the power stage should do now.
  [[nodiscard]] DriveFunction Function() const noexcept;
  [[nodiscard]] const StateMachineCounters& counters() const noexcept { return counters_; }

 private:
  Transitions Go(State to, unsigned transition) noexcept;
  /// Executes disable voltage / quick stop as commands (used by controlwords and 0x6007).
  Transitions DisableVoltage() noexcept;
  Transitions QuickStop() noexcept;
  bool CanEnable() noexcept;

  State state_ = State::kNotReadyToSwitchOn;
  std::int8_t mode_ = mode::kNoMode;
  QuickStopOption quick_stop_ = QuickStopOption::kQuickStopRamp;
  AbortConnectionOption abort_connection_ = AbortConnectionOption::kFault;
  std::uint16_t last_controlword_ = 0;
  std::uint16_t error_code_ = err::kNoError;
  bool fault_persists_ = false;
  bool warning_ = false;
  bool synchronised_ = false;
  bool internal_limit_ = false;
  bool halted_ = false;  ///< Quick stop active (0x605A 5..8) and the joint was at standstill
  StateMachineCounters counters_;
};

/// Options of the master-side walk (NextControlword()).
struct WalkOptions {
  /// Send fault reset edges when the drive is in Fault. Off: stay in Fault (send 0).
  bool allow_fault_reset = false;
};

/// Master side: the controlword that moves a drive reporting `statusword` one step toward
/// Operation enabled. Shared by exo-controller and the demo.
///   Not ready to switch on, Fault reaction active -> 0x0000 (wait)
///   Switch on disabled -> 0x0006 shutdown     Ready to switch on -> 0x0007 switch on
///   Switched on, Operation enabled -> 0x000F enable operation (hold)
///   Quick stop active -> 0x0002 (keep the quick stop: let the drive finish stopping; leaving
///     a quick stop with 0x605A 5..8 is a decision for the caller, not this helper)
///   Fault -> with allow_fault_reset, alternate 0x0000 / 0x0080 based on `last_controlword`
///     (so each 0x0080 is a rising edge); otherwise 0x0000
///   unrecognised statusword -> 0x0000 (disable voltage: the safe command)
std::uint16_t NextControlword(std::uint16_t statusword, std::uint16_t last_controlword,
                              const WalkOptions& options = {}) noexcept;

}  // namespace exo::hil::cia402
