#include "exo/hil/cia402/state_machine.hpp"

namespace exo::hil::cia402 {
namespace {

bool IsShutdown(std::uint16_t c) noexcept { return (c & 0x0087U) == 0x0006U; }
bool IsSwitchOn(std::uint16_t c) noexcept { return (c & 0x008FU) == 0x0007U; }
bool IsEnableOperation(std::uint16_t c) noexcept { return (c & 0x008FU) == 0x000FU; }
bool IsDisableVoltage(std::uint16_t c) noexcept { return (c & 0x0002U) == 0x0000U; }
bool IsQuickStop(std::uint16_t c) noexcept { return (c & 0x0006U) == 0x0002U; }

bool StaysInQuickStop(QuickStopOption o) noexcept {
  return static_cast<std::int16_t>(o) >=
         static_cast<std::int16_t>(QuickStopOption::kSlowDownRampStay);
}

}  // namespace

std::string_view ToString(State s) noexcept {
  switch (s) {
    case State::kNotReadyToSwitchOn: return "Not ready to switch on";
    case State::kSwitchOnDisabled: return "Switch on disabled";
    case State::kReadyToSwitchOn: return "Ready to switch on";
    case State::kSwitchedOn: return "Switched on";
    case State::kOperationEnabled: return "Operation enabled";
    case State::kQuickStopActive: return "Quick stop active";
    case State::kFaultReactionActive: return "Fault reaction active";
    case State::kFault: return "Fault";
  }
  return "unknown";
}

std::optional<State> StateFromStatusword(std::uint16_t s) noexcept {
  const std::uint16_t short_bits = s & sw::kStateMaskShort;
  const std::uint16_t long_bits = s & sw::kStateMaskLong;
  if (short_bits == 0x00U) return State::kNotReadyToSwitchOn;
  if (short_bits == 0x40U) return State::kSwitchOnDisabled;
  if (short_bits == 0x0FU) return State::kFaultReactionActive;
  if (short_bits == 0x08U) return State::kFault;
  if (long_bits == 0x21U) return State::kReadyToSwitchOn;
  if (long_bits == 0x23U) return State::kSwitchedOn;
  if (long_bits == 0x27U) return State::kOperationEnabled;
  if (long_bits == 0x07U) return State::kQuickStopActive;
  return std::nullopt;
}

std::uint16_t StateBits(State s) noexcept {
  switch (s) {
    case State::kNotReadyToSwitchOn: return 0x0000U;
    case State::kSwitchOnDisabled: return 0x0040U;
    case State::kReadyToSwitchOn: return 0x0021U;
    case State::kSwitchedOn: return 0x0023U;
    case State::kOperationEnabled: return 0x0027U;
    case State::kQuickStopActive: return 0x0007U;
    case State::kFaultReactionActive: return 0x000FU;
    case State::kFault: return 0x0008U;
  }
  return 0x0000U;
}

Cia402StateMachine::Cia402StateMachine() noexcept = default;

Transitions Cia402StateMachine::Go(State to, unsigned transition) noexcept {
  state_ = to;
  halted_ = false;  // a new state: a quick stop starts braking
  return TransitionBit(transition);
}

bool Cia402StateMachine::CanEnable() noexcept {
  if (mode_ == mode::kCst) return true;
  ++counters_.enable_refused_mode;
  return false;
}

Transitions Cia402StateMachine::DisableVoltage() noexcept {
  switch (state_) {
    case State::kReadyToSwitchOn: return Go(State::kSwitchOnDisabled, 7);
    case State::kSwitchedOn: return Go(State::kSwitchOnDisabled, 10);
    case State::kOperationEnabled: return Go(State::kSwitchOnDisabled, 9);
    case State::kQuickStopActive: return Go(State::kSwitchOnDisabled, 12);
    default: return 0;
  }
}

Transitions Cia402StateMachine::QuickStop() noexcept {
  switch (state_) {
    case State::kReadyToSwitchOn: return Go(State::kSwitchOnDisabled, 7);
    case State::kSwitchedOn: return Go(State::kSwitchOnDisabled, 10);
    case State::kOperationEnabled: {
      Transitions t = Go(State::kQuickStopActive, 11);
      // Option 0 disables the drive function at once: the stop is complete immediately.
      if (quick_stop_ == QuickStopOption::kDisableDrive) t |= Go(State::kSwitchOnDisabled, 12);
      return t;
    }
    default: return 0;
  }
}

Transitions Cia402StateMachine::ApplyControlword(std::uint16_t c) noexcept {
  const bool reset_edge =
      (c & cw::kFaultReset) != 0U && (last_controlword_ & cw::kFaultReset) == 0U;
  last_controlword_ = c;
  switch (state_) {
    case State::kNotReadyToSwitchOn:
    case State::kFaultReactionActive: return 0;
    case State::kFault:
      if (!reset_edge) return 0;
      if (fault_persists_) {
        ++counters_.fault_reset_refused;
        return 0;
      }
      error_code_ = err::kNoError;
      return Go(State::kSwitchOnDisabled, 15);
    case State::kSwitchOnDisabled:
      if (IsShutdown(c)) return Go(State::kReadyToSwitchOn, 2);
      return 0;
    case State::kReadyToSwitchOn:
      if (IsDisableVoltage(c) || IsQuickStop(c)) return DisableVoltage();
      if (IsSwitchOn(c)) return Go(State::kSwitchedOn, 3);
      if (IsEnableOperation(c)) {
        Transitions t = Go(State::kSwitchedOn, 3);
        if (CanEnable()) t |= Go(State::kOperationEnabled, 4);
        return t;
      }
      return 0;
    case State::kSwitchedOn:
      if (IsDisableVoltage(c) || IsQuickStop(c)) return DisableVoltage();
      if (IsShutdown(c)) return Go(State::kReadyToSwitchOn, 6);
      if (IsEnableOperation(c) && CanEnable()) return Go(State::kOperationEnabled, 4);
      return 0;
    case State::kOperationEnabled:
      if (IsDisableVoltage(c)) return DisableVoltage();
      if (IsQuickStop(c)) return QuickStop();
      if (IsShutdown(c)) return Go(State::kReadyToSwitchOn, 8);
      if (IsSwitchOn(c)) return Go(State::kSwitchedOn, 5);  // disable operation
      return 0;
    case State::kQuickStopActive:
      if (IsDisableVoltage(c)) return DisableVoltage();
      if (IsEnableOperation(c) && StaysInQuickStop(quick_stop_) && CanEnable()) {
        return Go(State::kOperationEnabled, 16);
      }
      return 0;
  }
  return 0;
}

Transitions Cia402StateMachine::Tick(const TickInput& in) noexcept {
  switch (state_) {
    case State::kNotReadyToSwitchOn: return Go(State::kSwitchOnDisabled, 1);
    case State::kFaultReactionActive: return Go(State::kFault, 14);
    case State::kQuickStopActive:
      if (in.standstill && !StaysInQuickStop(quick_stop_)) return Go(State::kSwitchOnDisabled, 12);
      // 0x605A 5..8: the drive stays, holding the joint; statusword bit 10 (target reached)
      // says the quick stop is finished (CiA 402). Once halted it stays so: the brake holds.
      halted_ = halted_ || in.standstill;
      return 0;
    default: return 0;
  }
}

Transitions Cia402StateMachine::RaiseFault(std::uint16_t error_code, bool persistent) noexcept {
  ++counters_.faults;
  error_code_ = error_code;
  fault_persists_ = fault_persists_ || persistent;
  if (state_ == State::kFault || state_ == State::kFaultReactionActive) return 0;
  return Go(State::kFaultReactionActive, 13);
}

Transitions Cia402StateMachine::ConnectionLost(std::uint16_t error_code) noexcept {
  switch (abort_connection_) {
    case AbortConnectionOption::kNoAction: return 0;
    case AbortConnectionOption::kFault: return RaiseFault(error_code);
    case AbortConnectionOption::kDisableVoltage: return DisableVoltage();
    case AbortConnectionOption::kQuickStop: return QuickStop();
  }
  return 0;
}

canopen::SdoAbortCode Cia402StateMachine::SetModeOfOperation(std::int8_t m) noexcept {
  if (m != mode::kNoMode && m != mode::kCsp && m != mode::kCst)
    return canopen::SdoAbortCode::kValueRangeExceeded;
  const bool torque_possible =
      state_ == State::kOperationEnabled || state_ == State::kQuickStopActive;
  if (torque_possible && m != mode::kCst) return canopen::SdoAbortCode::kWrongDeviceState;
  mode_ = m;
  return canopen::SdoAbortCode::kNone;
}

canopen::SdoAbortCode Cia402StateMachine::SetQuickStopOption(std::int16_t code) noexcept {
  if (code < 0 || code > 8) return canopen::SdoAbortCode::kValueRangeExceeded;
  quick_stop_ = static_cast<QuickStopOption>(code);
  return canopen::SdoAbortCode::kNone;
}

canopen::SdoAbortCode Cia402StateMachine::SetAbortConnectionOption(std::int16_t code) noexcept {
  if (code < 0 || code > 3) return canopen::SdoAbortCode::kValueRangeExceeded;
  abort_connection_ = static_cast<AbortConnectionOption>(code);
  return canopen::SdoAbortCode::kNone;
}

std::uint16_t Cia402StateMachine::Statusword() const noexcept {
  std::uint16_t s = StateBits(state_);
  switch (state_) {
    case State::kReadyToSwitchOn:
    case State::kSwitchedOn:
    case State::kOperationEnabled:
    case State::kQuickStopActive: s |= sw::kVoltageEnabled; break;
    default: break;
  }
  if (warning_) s |= sw::kWarning;
  if (synchronised_) s |= sw::kSynchronised;
  s |= sw::kRemote;
  if (internal_limit_) s |= sw::kInternalLimit;
  if (state_ == State::kOperationEnabled && mode_ == mode::kCst) s |= sw::kFollowsTarget;
  if (state_ == State::kQuickStopActive && halted_) s |= sw::kTargetReached;
  return s;
}

DriveFunction Cia402StateMachine::Function() const noexcept {
  switch (state_) {
    case State::kSwitchedOn: return DriveFunction::kPoweredIdle;
    case State::kOperationEnabled:
      return mode_ == mode::kCst ? DriveFunction::kFollowTarget : DriveFunction::kPoweredIdle;
    case State::kQuickStopActive: return DriveFunction::kBraking;
    default: return DriveFunction::kOff;
  }
}

std::uint16_t NextControlword(std::uint16_t statusword, std::uint16_t last_controlword,
                              const WalkOptions& options) noexcept {
  const std::optional<State> s = StateFromStatusword(statusword);
  if (!s) return cw::kCmdDisableVoltage;
  switch (*s) {
    case State::kNotReadyToSwitchOn:
    case State::kFaultReactionActive: return cw::kCmdDisableVoltage;
    case State::kSwitchOnDisabled: return cw::kCmdShutdown;
    case State::kReadyToSwitchOn: return cw::kCmdSwitchOn;
    case State::kSwitchedOn:
    case State::kOperationEnabled: return cw::kCmdEnableOperation;
    case State::kQuickStopActive: return cw::kCmdQuickStop;
    case State::kFault:
      if (!options.allow_fault_reset) return cw::kCmdDisableVoltage;
      return (last_controlword & cw::kFaultReset) != 0U ? cw::kCmdDisableVoltage
                                                        : cw::kCmdFaultReset;
  }
  return cw::kCmdDisableVoltage;
}

}  // namespace exo::hil::cia402
