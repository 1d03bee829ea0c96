// The supervisor's tables: names of its states, commands, faults and sources, the controlword
// of each drive command and the safe state of each fault (declared in fault_log.hpp).
#include <cstdint>
#include <string_view>

#include "exo/controller/safety/fault_log.hpp"

namespace exo::controller {

std::string_view ToString(SupervisorState s) noexcept {
  switch (s) {
    case SupervisorState::kRunning: return "running";
    case SupervisorState::kHold: return "hold";
    case SupervisorState::kQuickStop: return "quick stop";
    case SupervisorState::kDisabled: return "disabled";
  }
  return "?";
}

std::string_view ToString(DriveCommand c) noexcept {
  switch (c) {
    case DriveCommand::kEnable: return "enable";
    case DriveCommand::kQuickStop: return "quick stop";
    case DriveCommand::kDisableVoltage: return "disable voltage";
  }
  return "?";
}

std::uint16_t Controlword(DriveCommand c) noexcept {
  switch (c) {
    case DriveCommand::kEnable: return 0x000F;
    case DriveCommand::kQuickStop: return 0x0002;
    case DriveCommand::kDisableVoltage: return 0x0000;
  }
  return 0x0000;
}

std::string_view ToString(FaultKind k) noexcept {
  switch (k) {
    case FaultKind::kNone: return "none";
    case FaultKind::kSensorTimeout: return "sensor timeout";
    case FaultKind::kSensorNonFinite: return "sensor non-finite";
    case FaultKind::kSensorRange: return "sensor range";
    case FaultKind::kSensorStuck: return "sensor stuck";
    case FaultKind::kVelocityLimit: return "velocity limit";
    case FaultKind::kPositionLimit: return "position limit";
    case FaultKind::kCommandNonFinite: return "command non-finite";
    case FaultKind::kDriveTimeout: return "drive timeout";
    case FaultKind::kDriveFault: return "drive fault";
    case FaultKind::kDriveNotEnabled: return "drive not enabled";
    case FaultKind::kEmergency: return "emergency";
    case FaultKind::kHeartbeatLost: return "heartbeat lost";
    case FaultKind::kBusOff: return "bus off";
    case FaultKind::kJointNonFinite: return "joint non-finite";
    case FaultKind::kGravityNonFinite: return "gravity non-finite";
    case FaultKind::kHoldVelocity: return "hold velocity";
    case FaultKind::kShutdownRequest: return "shutdown request";
    case FaultKind::kQuickStopTimeout: return "quick stop timeout";
    case FaultKind::kBusErrorPassive: return "bus error passive";
    case FaultKind::kMissedFrame: return "missed frame";
  }
  return "?";
}

SupervisorState SafeState(FaultKind k) noexcept {
  switch (k) {
    case FaultKind::kSensorTimeout:
    case FaultKind::kSensorNonFinite:
    case FaultKind::kSensorRange:
    case FaultKind::kSensorStuck:
    case FaultKind::kVelocityLimit:
    case FaultKind::kPositionLimit:
    case FaultKind::kCommandNonFinite: return SupervisorState::kHold;
    case FaultKind::kDriveTimeout:
    case FaultKind::kDriveFault:
    case FaultKind::kDriveNotEnabled:
    case FaultKind::kEmergency:
    case FaultKind::kHeartbeatLost:
    case FaultKind::kBusOff:
    case FaultKind::kJointNonFinite:
    case FaultKind::kGravityNonFinite:
    case FaultKind::kHoldVelocity:
    case FaultKind::kShutdownRequest: return SupervisorState::kQuickStop;
    case FaultKind::kQuickStopTimeout: return SupervisorState::kDisabled;
    case FaultKind::kNone:
    case FaultKind::kBusErrorPassive:
    case FaultKind::kMissedFrame: return SupervisorState::kRunning;
  }
  return SupervisorState::kQuickStop;
}

std::string_view ToString(FaultSource s) noexcept {
  switch (s) {
    case FaultSource::kNone: return "none";
    case FaultSource::kJoint: return "joint";
    case FaultSource::kSensor: return "sensor";
    case FaultSource::kNode: return "node";
    case FaultSource::kBus: return "bus";
  }
  return "?";
}

}  // namespace exo::controller
