#pragma once
/// @file
/// Indices and sub-indices of the CiA 301 communication objects exohil serves or configures
/// (the communication profile area 0x1000..0x1FFF), so that code names them instead of writing
/// 0x1017. The CiA 402 objects are in exo/hil/cia402/objects.hpp.

#include <cstdint>

namespace exo::hil::canopen {

/// Object dictionary indices of the CiA 301 objects. The comment gives the data type and unit.
namespace idx {
inline constexpr std::uint16_t kDeviceType = 0x1000;          ///< u32
inline constexpr std::uint16_t kErrorRegister = 0x1001;       ///< u8, see error_register::
inline constexpr std::uint16_t kErrorHistory = 0x1003;        ///< pre-defined error field: sub 0 u8
                                                              ///< count, subs 1.. u32 newest first
inline constexpr std::uint16_t kCobIdSync = 0x1005;           ///< u32, bit 30 = produce SYNC
inline constexpr std::uint16_t kCommunicationCycle = 0x1006;  ///< u32 [us], SYNC period
inline constexpr std::uint16_t kDeviceName = 0x1008;          ///< VISIBLE_STRING
inline constexpr std::uint16_t kCobIdEmcy = 0x1014;           ///< u32, bit 31 = EMCY off
inline constexpr std::uint16_t kEmcyInhibitTime = 0x1015;     ///< u16 [100 us]
inline constexpr std::uint16_t kConsumerHeartbeat = 0x1016;   ///< subs 1..: u32 node << 16 | ms
inline constexpr std::uint16_t kProducerHeartbeat = 0x1017;   ///< u16 [ms], 0 = off
inline constexpr std::uint16_t kIdentity = 0x1018;            ///< record, see identity_sub::
inline constexpr std::uint16_t kSyncCounterOverflow = 0x1019;  ///< u8, 0 or 2..240
inline constexpr std::uint16_t kErrorBehaviour = 0x1029;       ///< sub 1 u8: communication error
/// First and last RPDO communication parameter (RPDO 1..512).
inline constexpr std::uint16_t kRpdoCommFirst = 0x1400;
inline constexpr std::uint16_t kRpdoCommLast = 0x15FF;
/// First and last RPDO mapping parameter.
inline constexpr std::uint16_t kRpdoMapFirst = 0x1600;
inline constexpr std::uint16_t kRpdoMapLast = 0x17FF;
/// First and last TPDO communication parameter (TPDO 1..512).
inline constexpr std::uint16_t kTpdoCommFirst = 0x1800;
inline constexpr std::uint16_t kTpdoCommLast = 0x19FF;
/// First and last TPDO mapping parameter.
inline constexpr std::uint16_t kTpdoMapFirst = 0x1A00;
inline constexpr std::uint16_t kTpdoMapLast = 0x1BFF;
/// CiA 402 error code (u16): a CiA 301 slave keeps the last EMCY code there when the object
/// exists (the same object as cia402::idx::kErrorCode).
inline constexpr std::uint16_t kDeviceErrorCode = 0x603F;
}  // namespace idx

/// The communication profile area (restored by NMT reset communication) and the areas above it
/// (restored as well by NMT reset node: manufacturer-specific, device profile and beyond).
inline constexpr std::uint16_t kCommunicationAreaFirst = 0x1000;
inline constexpr std::uint16_t kCommunicationAreaLast = 0x1FFF;
inline constexpr std::uint16_t kApplicationAreaFirst = 0x2000;
inline constexpr std::uint16_t kApplicationAreaLast = 0xFFFF;

/// Sub-indices of the identity object 0x1018 (all u32).
namespace identity_sub {
inline constexpr std::uint8_t kVendorId = 1;
inline constexpr std::uint8_t kProductCode = 2;
inline constexpr std::uint8_t kRevision = 3;
inline constexpr std::uint8_t kSerialNumber = 4;
}  // namespace identity_sub

/// Sub-indices of a PDO communication parameter (0x1400.. and 0x1800..).
namespace pdo_comm_sub {
inline constexpr std::uint8_t kCobId = 1;             ///< u32, bit 31 = invalid, bit 30 = no RTR
inline constexpr std::uint8_t kTransmissionType = 2;  ///< u8
inline constexpr std::uint8_t kInhibitTime = 3;       ///< u16 [100 us] (TPDO)
inline constexpr std::uint8_t kEventTimer = 5;        ///< u16 [ms]
inline constexpr std::uint8_t kSyncStart = 6;         ///< u8, SYNC start value (TPDO)
}  // namespace pdo_comm_sub

/// Sub-index of the communication error entry of the error behaviour object 0x1029 (u8: 0 =
/// enter pre-operational if operational, 1 = no change, 2 = enter stopped).
inline constexpr std::uint8_t kErrorBehaviourCommunicationSub = 1;

/// Index range tests.
constexpr bool IsRpdoComm(std::uint16_t i) noexcept {
  return i >= idx::kRpdoCommFirst && i <= idx::kRpdoCommLast;
}
constexpr bool IsRpdoMap(std::uint16_t i) noexcept {
  return i >= idx::kRpdoMapFirst && i <= idx::kRpdoMapLast;
}
constexpr bool IsTpdoComm(std::uint16_t i) noexcept {
  return i >= idx::kTpdoCommFirst && i <= idx::kTpdoCommLast;
}
constexpr bool IsTpdoMap(std::uint16_t i) noexcept {
  return i >= idx::kTpdoMapFirst && i <= idx::kTpdoMapLast;
}
/// True for any PDO communication or mapping parameter (0x1400..0x1BFF).
constexpr bool IsPdoParameter(std::uint16_t i) noexcept {
  return i >= idx::kRpdoCommFirst && i <= idx::kTpdoMapLast;
}

}  // namespace exo::hil::canopen
