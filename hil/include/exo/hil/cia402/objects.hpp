#pragma once
/// @file
/// CiA 402 object indices, controlword/statusword bit masks and mode codes used by exohil's
/// drive emulator, its master-side helpers and the frame decoder. Values per CiA 402-2 as
/// collected in /work/shared/reference/canopen-facts.md; all multi-byte objects travel
/// little-endian on the wire (CiA 301).

#include <cstdint>

namespace exo::hil::cia402 {

/// Object dictionary indices of the CiA 402 objects exohil uses.
namespace idx {
/// u16 [ms], manufacturer-specific: no SYNC for this long while Operation enabled -> the 0x6007
/// reaction and EMCY err::kSyncTimeout; 0 = off (EDS default). Drive.hpp, docs/protocol.md.
inline constexpr std::uint16_t kSyncTimeout = 0x2010;
inline constexpr std::uint16_t kAbortConnectionOption = 0x6007;  ///< i16, see AbortConnection
inline constexpr std::uint16_t kErrorCode = 0x603F;              ///< u16, last error code
inline constexpr std::uint16_t kControlword = 0x6040;            ///< u16
inline constexpr std::uint16_t kStatusword = 0x6041;             ///< u16
inline constexpr std::uint16_t kQuickStopOption = 0x605A;        ///< i16, see QuickStopOption
inline constexpr std::uint16_t kModesOfOperation = 0x6060;       ///< i8, see mode::
inline constexpr std::uint16_t kModesDisplay = 0x6061;           ///< i8, see mode::
inline constexpr std::uint16_t kPositionActual = 0x6064;         ///< i32 [encoder counts]
inline constexpr std::uint16_t kVelocityActual = 0x606C;         ///< i32 [counts/s]
inline constexpr std::uint16_t kTargetTorque = 0x6071;           ///< i16 [per mille of 0x6076]
inline constexpr std::uint16_t kMaxTorque = 0x6072;              ///< u16 [per mille of 0x6076]
inline constexpr std::uint16_t kRatedTorque = 0x6076;            ///< u32 [mN m]
inline constexpr std::uint16_t kTorqueActual = 0x6077;           ///< i16 [per mille of 0x6076]
inline constexpr std::uint16_t kSoftwarePositionLimit = 0x607D;  ///< sub1/2 i32 [counts]
inline constexpr std::uint16_t kTorqueOffset = 0x60B2;           ///< i16 [per mille of 0x6076]
inline constexpr std::uint16_t kInterpolationPeriod = 0x60C2;    ///< sub1 u8, sub2 i8 exponent
inline constexpr std::uint16_t kSupportedModes = 0x6502;         ///< u32 bit field
}  // namespace idx

/// Modes of operation (0x6060 / 0x6061, i8).
namespace mode {
inline constexpr std::int8_t kNoMode = 0;  ///< no mode assigned (power-on value of the EDS)
inline constexpr std::int8_t kCsp = 8;     ///< cyclic synchronous position
inline constexpr std::int8_t kCsv = 9;     ///< cyclic synchronous velocity
inline constexpr std::int8_t kCst = 10;    ///< cyclic synchronous torque
/// 0x6502 bits: bit (mode - 1) for the CSx modes: bit 7 CSP, bit 8 CSV, bit 9 CST.
inline constexpr std::uint32_t kSupportedCsp = 1U << 7;
inline constexpr std::uint32_t kSupportedCsv = 1U << 8;
inline constexpr std::uint32_t kSupportedCst = 1U << 9;
}  // namespace mode

/// Controlword 0x6040 bits.
namespace cw {
inline constexpr std::uint16_t kSwitchOn = 1U << 0;
inline constexpr std::uint16_t kEnableVoltage = 1U << 1;
inline constexpr std::uint16_t kQuickStop = 1U << 2;  ///< active LOW: 0 requests quick stop
inline constexpr std::uint16_t kEnableOperation = 1U << 3;
inline constexpr std::uint16_t kFaultReset = 1U << 7;  ///< acts on the rising edge
inline constexpr std::uint16_t kHalt = 1U << 8;
/// Command values (the bits that matter; other bits zero).
inline constexpr std::uint16_t kCmdShutdown = 0x0006;
inline constexpr std::uint16_t kCmdSwitchOn = 0x0007;
inline constexpr std::uint16_t kCmdEnableOperation = 0x000F;
inline constexpr std::uint16_t kCmdDisableVoltage = 0x0000;
inline constexpr std::uint16_t kCmdQuickStop = 0x0002;
inline constexpr std::uint16_t kCmdDisableOperation = 0x0007;
inline constexpr std::uint16_t kCmdFaultReset = 0x0080;
}  // namespace cw

/// Statusword 0x6041 bits.
namespace sw {
inline constexpr std::uint16_t kReadyToSwitchOn = 1U << 0;
inline constexpr std::uint16_t kSwitchedOn = 1U << 1;
inline constexpr std::uint16_t kOperationEnabled = 1U << 2;
inline constexpr std::uint16_t kFault = 1U << 3;
inline constexpr std::uint16_t kVoltageEnabled = 1U << 4;
inline constexpr std::uint16_t kQuickStop = 1U << 5;  ///< 0 while a quick stop is active
inline constexpr std::uint16_t kSwitchOnDisabled = 1U << 6;
inline constexpr std::uint16_t kWarning = 1U << 7;
inline constexpr std::uint16_t kSynchronised = 1U << 8;  ///< CST: drive is in sync with SYNC
inline constexpr std::uint16_t kRemote = 1U << 9;        ///< controlword is processed
inline constexpr std::uint16_t kTargetReached = 1U << 10;
inline constexpr std::uint16_t kInternalLimit = 1U << 11;  ///< target torque was clipped
inline constexpr std::uint16_t kFollowsTarget = 1U << 12;  ///< CST: drive follows 0x6071
/// Masks that identify a state (see StateFromStatusword()).
inline constexpr std::uint16_t kStateMaskShort = 0x004F;
inline constexpr std::uint16_t kStateMaskLong = 0x006F;
}  // namespace sw

/// EMCY / 0x603F error codes the emulated drive produces.
namespace err {
inline constexpr std::uint16_t kNoError = 0x0000;          ///< error reset
inline constexpr std::uint16_t kGeneric = 0x1000;          ///< generic error
inline constexpr std::uint16_t kOverCurrent = 0x2310;      ///< continuous over-current
inline constexpr std::uint16_t kOverVoltage = 0x3210;      ///< DC link over-voltage
inline constexpr std::uint16_t kOverTemperature = 0x4310;  ///< drive temperature
inline constexpr std::uint16_t kHeartbeat = 0x8130;        ///< life guard / heartbeat error
inline constexpr std::uint16_t kRpdoTimeout = 0x8250;      ///< RPDO timeout (CiA 301)
/// SYNC timeout (0x2010): CiA 301 "communication - generic", the code CANopenNode's SYNC
/// consumer uses for its timeout (CO_EM_SYNC_TIME_OUT).
inline constexpr std::uint16_t kSyncTimeout = 0x8100;
inline constexpr std::uint16_t kFollowingError = 0x8611;  ///< following error
}  // namespace err

}  // namespace exo::hil::cia402
