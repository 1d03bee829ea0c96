#pragma once
/// @file
/// CANopen pre-defined connection set (CiA 301 7.3.5): function codes and COB-ID helpers.
/// All identifiers are 11-bit; node ids are 1..127.

#include <cstdint>

namespace exo::hil::canopen {

/// Lowest and highest valid CANopen node id.
inline constexpr std::uint8_t kMinNodeId = 1;
inline constexpr std::uint8_t kMaxNodeId = 127;
/// True when 1 <= id <= 127.
constexpr bool ValidNodeId(unsigned id) noexcept { return id >= kMinNodeId && id <= kMaxNodeId; }

/// Function code of the pre-defined connection set: the COB-ID base to which the node id is
/// added (NMT, SYNC and TIME carry no node id). EMCY and SYNC share 0x080: id 0x080 is SYNC,
/// 0x081..0x0FF are EMCY.
enum class FunctionCode : std::uint16_t {
  kNmt = 0x000,    ///< NMT module control, master -> all, 2 bytes
  kSync = 0x080,   ///< SYNC, 0 or 1 byte (counter)
  kEmcy = 0x080,   ///< EMCY, 0x080 + node id, 8 bytes
  kTime = 0x100,   ///< TIME stamp
  kTpdo1 = 0x180,  ///< TPDO1 of the node (node -> master)
  kRpdo1 = 0x200,  ///< RPDO1 of the node (master -> node)
  kTpdo2 = 0x280,
  kRpdo2 = 0x300,
  kTpdo3 = 0x380,
  kRpdo3 = 0x400,
  kTpdo4 = 0x480,
  kRpdo4 = 0x500,
  kSdoTx = 0x580,      ///< SDO server -> client (the node's responses)
  kSdoRx = 0x600,      ///< SDO client -> server (requests to the node)
  kHeartbeat = 0x700,  ///< heartbeat / boot-up, 1 byte NMT state
};

inline constexpr std::uint32_t kCobNmt = 0x000;        ///< NMT command
inline constexpr std::uint32_t kCobSync = 0x080;       ///< default SYNC COB-ID (0x1005)
inline constexpr std::uint32_t kCobTime = 0x100;       ///< default TIME COB-ID (0x1012)
inline constexpr std::uint32_t kCobLssSlave = 0x7E4;   ///< LSS slave -> master
inline constexpr std::uint32_t kCobLssMaster = 0x7E5;  ///< LSS master -> slave

/// EMCY COB-ID of node `node` (0x080 + node), the default of 0x1014.
constexpr std::uint32_t EmcyId(std::uint8_t node) noexcept { return 0x080U + node; }
/// Default COB-ID of TPDO `n` (1..4) of node `node`: 0x180/0x280/0x380/0x480 + node.
constexpr std::uint32_t TpdoId(unsigned n, std::uint8_t node) noexcept {
  return 0x080U + 0x100U * n + node;
}
/// Default COB-ID of RPDO `n` (1..4) of node `node`: 0x200/0x300/0x400/0x500 + node.
constexpr std::uint32_t RpdoId(unsigned n, std::uint8_t node) noexcept {
  return 0x100U + 0x100U * n + node;
}
/// COB-ID of the node's SDO responses (server -> client): 0x580 + node.
constexpr std::uint32_t SdoTxId(std::uint8_t node) noexcept { return 0x580U + node; }
/// COB-ID of SDO requests to the node (client -> server): 0x600 + node.
constexpr std::uint32_t SdoRxId(std::uint8_t node) noexcept { return 0x600U + node; }
/// Heartbeat / boot-up COB-ID of node `node`: 0x700 + node.
constexpr std::uint32_t HeartbeatId(std::uint8_t node) noexcept { return 0x700U + node; }

/// An 11-bit identifier split into function code and node id by the pre-defined connection set.
struct DecodedCobId {
  FunctionCode function = FunctionCode::kNmt;
  std::uint8_t node = 0;  ///< 1..127, or 0 for NMT, SYNC, TIME
  bool known = false;     ///< false for ids outside the pre-defined set (e.g. 0x7E4, 0x001)
};

/// Splits an 11-bit id: 0x000 NMT, 0x080 SYNC, 0x081..0x0FF EMCY, 0x100 TIME, and
/// function base + 1..127 for PDO, SDO and heartbeat. Anything else is `known == false`.
constexpr DecodedCobId DecodeCobId(std::uint32_t id) noexcept {
  if (id == kCobNmt) return {FunctionCode::kNmt, 0, true};
  if (id == kCobSync) return {FunctionCode::kSync, 0, true};
  if (id == kCobTime) return {FunctionCode::kTime, 0, true};
  if (id > 0x7FFU) return {};
  const std::uint32_t base = id & 0x780U;
  const auto node = static_cast<std::uint8_t>(id & 0x7FU);
  if (node == 0) return {};
  switch (base) {
    case 0x080: return {FunctionCode::kEmcy, node, true};
    case 0x180: return {FunctionCode::kTpdo1, node, true};
    case 0x200: return {FunctionCode::kRpdo1, node, true};
    case 0x280: return {FunctionCode::kTpdo2, node, true};
    case 0x300: return {FunctionCode::kRpdo2, node, true};
    case 0x380: return {FunctionCode::kTpdo3, node, true};
    case 0x400: return {FunctionCode::kRpdo3, node, true};
    case 0x480: return {FunctionCode::kTpdo4, node, true};
    case 0x500: return {FunctionCode::kRpdo4, node, true};
    case 0x580: return {FunctionCode::kSdoTx, node, true};
    case 0x600: return {FunctionCode::kSdoRx, node, true};
    case 0x700: return {FunctionCode::kHeartbeat, node, true};
    default: return {};
  }
}

/// True for the 11-bit COB-IDs CiA 301 (7.3.5, table 72) reserves and forbids for PDOs, SYNC,
/// EMCY and TIME: 0x000, 0x001..0x07F, 0x101..0x180, 0x581..0x5FF, 0x601..0x67F, 0x6E0..0x6FF,
/// 0x701..0x77F, 0x780..0x7FF.
constexpr bool IsRestrictedCobId(std::uint32_t id) noexcept {
  return id <= 0x07FU || (id >= 0x101U && id <= 0x180U) || (id >= 0x581U && id <= 0x5FFU) ||
         (id >= 0x601U && id <= 0x67FU) || (id >= 0x6E0U && id <= 0x6FFU) || id >= 0x701U;
}

/// Bits of a PDO / SYNC / EMCY COB-ID entry (0x1400.., 0x1800.., 0x1005, 0x1014).
inline constexpr std::uint32_t kCobIdInvalid = 0x80000000U;   ///< PDO/EMCY: object not valid
inline constexpr std::uint32_t kCobIdNoRtr = 0x40000000U;     ///< PDO: no RTR allowed
inline constexpr std::uint32_t kCobIdGenerate = 0x40000000U;  ///< SYNC 0x1005: node produces SYNC
inline constexpr std::uint32_t kCobIdFrame29 = 0x20000000U;   ///< 29-bit identifier
inline constexpr std::uint32_t kCobIdMask11 = 0x7FFU;         ///< the 11-bit identifier
inline constexpr std::uint32_t kCobIdHighBits = 0x1FFFF800U;  ///< bits 11..28 (29-bit ids only)

/// True when a COB-ID entry names an 11-bit identifier: bit 29 and bits 11..28 clear (exohil
/// supports no 29-bit identifiers).
constexpr bool Is11BitCobIdEntry(std::uint32_t entry) noexcept {
  return (entry & kCobIdFrame29) == 0 && (entry & kCobIdHighBits) == 0;
}

}  // namespace exo::hil::canopen
