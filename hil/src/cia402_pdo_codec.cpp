#include <algorithm>
#include <array>
#include <cstdio>
#include <optional>

#include "exo/hil/canopen/objects.hpp"
#include "exo/hil/cia402/pdo_codec.hpp"

namespace exo::hil::cia402 {
namespace {

using K = ValueKind;

// Sorted by index.
constexpr std::array kKnown = {
    KnownObject{0x1000, "Device type", K::kUnsigned, ""},
    KnownObject{0x1001, "Error register", K::kUnsigned, ""},
    KnownObject{0x1003, "Pre-defined error field", K::kComposite, ""},
    KnownObject{0x1005, "COB-ID SYNC", K::kUnsigned, ""},
    KnownObject{0x1006, "Communication cycle period", K::kUnsigned, "us"},
    KnownObject{0x1007, "Synchronous window length", K::kUnsigned, "us"},
    KnownObject{0x1008, "Manufacturer device name", K::kString, ""},
    KnownObject{0x1009, "Manufacturer hardware version", K::kString, ""},
    KnownObject{0x100A, "Manufacturer software version", K::kString, ""},
    KnownObject{0x1010, "Store parameters", K::kComposite, ""},
    KnownObject{0x1011, "Restore default parameters", K::kComposite, ""},
    KnownObject{0x1014, "COB-ID EMCY", K::kUnsigned, ""},
    KnownObject{0x1015, "Inhibit time EMCY", K::kUnsigned, "100 us"},
    KnownObject{0x1016, "Consumer heartbeat time", K::kComposite, ""},
    KnownObject{0x1017, "Producer heartbeat time", K::kUnsigned, "ms"},
    KnownObject{0x1018, "Identity object", K::kComposite, ""},
    KnownObject{0x1019, "Synchronous counter overflow value", K::kUnsigned, ""},
    KnownObject{0x1029, "Error behaviour", K::kComposite, ""},
    KnownObject{0x1400, "RPDO communication parameter", K::kComposite, ""},
    KnownObject{0x1600, "RPDO mapping parameter", K::kComposite, ""},
    KnownObject{0x1800, "TPDO communication parameter", K::kComposite, ""},
    KnownObject{0x1A00, "TPDO mapping parameter", K::kComposite, ""},
    KnownObject{0x6007, "Abort connection option code", K::kSigned, ""},
    KnownObject{0x603F, "Error code", K::kUnsigned, ""},
    KnownObject{0x6040, "Controlword", K::kUnsigned, ""},
    KnownObject{0x6041, "Statusword", K::kUnsigned, ""},
    KnownObject{0x605A, "Quick stop option code", K::kSigned, ""},
    KnownObject{0x605B, "Shutdown option code", K::kSigned, ""},
    KnownObject{0x605C, "Disable operation option code", K::kSigned, ""},
    KnownObject{0x605E, "Fault reaction option code", K::kSigned, ""},
    KnownObject{0x6060, "Modes of operation", K::kSigned, ""},
    KnownObject{0x6061, "Modes of operation display", K::kSigned, ""},
    KnownObject{0x6064, "Position actual value", K::kSigned, "counts"},
    KnownObject{0x606C, "Velocity actual value", K::kSigned, "counts/s"},
    KnownObject{0x6071, "Target torque", K::kSigned, "permille"},
    KnownObject{0x6072, "Max torque", K::kUnsigned, "permille"},
    KnownObject{0x6076, "Motor rated torque", K::kUnsigned, "mN m"},
    KnownObject{0x6077, "Torque actual value", K::kSigned, "permille"},
    KnownObject{0x607A, "Target position", K::kSigned, "counts"},
    KnownObject{0x607D, "Software position limit", K::kComposite, "counts"},
    KnownObject{0x60B1, "Velocity offset", K::kSigned, "counts/s"},
    KnownObject{0x60B2, "Torque offset", K::kSigned, "permille"},
    KnownObject{0x60C2, "Interpolation time period", K::kComposite, ""},
    KnownObject{0x60FF, "Target velocity", K::kSigned, "counts/s"},
    KnownObject{0x6502, "Supported drive modes", K::kUnsigned, ""},
};

// Collapses the PDO parameter ranges onto their first index.
std::uint16_t Canonical(std::uint16_t index) noexcept {
  namespace co = canopen;
  if (co::IsRpdoComm(index)) return co::idx::kRpdoCommFirst;
  if (co::IsRpdoMap(index)) return co::idx::kRpdoMapFirst;
  if (co::IsTpdoComm(index)) return co::idx::kTpdoCommFirst;
  if (co::IsTpdoMap(index)) return co::idx::kTpdoMapFirst;
  return index;
}

/// Where each mapped entry sits in the payload.
struct Layout {
  std::array<std::uint8_t, kMaxPdoEntries> size{};    ///< bytes of entry i: 1, 2 or 4
  std::array<std::uint8_t, kMaxPdoEntries> offset{};  ///< first payload byte of entry i
  std::uint8_t total = 0;                             ///< payload length [bytes]
};

/// The layout of `mapping`, or nullopt when no classic PDO can carry it (more than 8 entries, a
/// length other than 8/16/32 bits, more than 64 bits in total).
std::optional<Layout> MappingLayout(std::span<const std::uint32_t> mapping) noexcept {
  if (mapping.size() > kMaxPdoEntries) return std::nullopt;
  Layout l;
  std::size_t total = 0;
  for (std::size_t i = 0; i < mapping.size(); ++i) {
    const unsigned bits = mapping[i] & 0xFFU;
    if (bits != 8 && bits != 16 && bits != 32) return std::nullopt;
    l.size[i] = static_cast<std::uint8_t>(bits / 8);
    l.offset[i] = static_cast<std::uint8_t>(total);
    total += bits / 8;
  }
  if (total > kCanMaxDlen) return std::nullopt;
  l.total = static_cast<std::uint8_t>(total);
  return l;
}

/// The little-endian value of `size` (1, 2 or 4) bytes at `p`, sign-extended when `is_signed`.
std::int64_t ReadEntry(std::span<const std::uint8_t> p, std::size_t size, bool is_signed) noexcept {
  // Each branch converts to int64 itself: a ?: of int32 and uint32 would be uint32.
  switch (size) {
    case 1: return is_signed ? std::int64_t{GetLe<std::int8_t>(p)} : GetLe<std::uint8_t>(p);
    case 2: return is_signed ? std::int64_t{GetLe<std::int16_t>(p)} : GetLe<std::uint16_t>(p);
    default:
      if (is_signed) return GetLe<std::int32_t>(p);
      return GetLe<std::uint32_t>(p);
  }
}

}  // namespace

const KnownObject* FindKnownObject(std::uint16_t index) noexcept {
  const std::uint16_t c = Canonical(index);
  const auto it =
      std::lower_bound(kKnown.begin(), kKnown.end(), c,
                       [](const KnownObject& o, std::uint16_t i) { return o.index < i; });
  return it != kKnown.end() && it->index == c ? &*it : nullptr;
}

std::string DescribeObject(std::uint16_t index, std::uint8_t sub) {
  char head[16];
  std::snprintf(head, sizeof head, "0x%04X", index);
  std::string s = head;
  const KnownObject* k = FindKnownObject(index);
  if (k == nullptr) {
    s += " (unknown object)";
  } else if (canopen::IsPdoParameter(index)) {
    const std::uint16_t c = Canonical(index);
    const unsigned n = index - c + 1U;
    const std::string_view name = k->name;  // "RPDO communication parameter"
    s += ' ';
    s += name.substr(0, 4);
    s += std::to_string(n);
    s += name.substr(4);
  } else {
    s += ' ';
    s += k->name;
  }
  if (sub != 0 || (k != nullptr && k->kind == ValueKind::kComposite)) {
    char tail[8];
    std::snprintf(tail, sizeof tail, ":%u", static_cast<unsigned>(sub));
    s += tail;
  }
  return s;
}

bool PackPdo(std::span<const std::uint32_t> mapping, std::span<const std::int64_t> values,
             std::uint32_t cob_id, CanFrame& out) noexcept {
  const std::optional<Layout> l = MappingLayout(mapping);
  if (!l || values.size() < mapping.size()) return false;
  CanFrame f;
  f.id = cob_id;
  f.extended = cob_id > kCanSffMask;
  f.len = l->total;
  for (std::size_t i = 0; i < mapping.size(); ++i) {
    // Two's complement truncated to the entry's length, as the entry's own type would hold it.
    const auto u = static_cast<std::uint64_t>(values[i]);
    for (std::size_t b = 0; b < l->size[i]; ++b) {
      f.data[l->offset[i] + b] = static_cast<std::uint8_t>(u >> (8 * b));
    }
  }
  out = f;
  return true;
}

bool UnpackPdo(std::span<const std::uint32_t> mapping, const CanFrame& frame,
               std::span<std::int64_t> values) noexcept {
  const std::optional<Layout> l = MappingLayout(mapping);
  if (!l || values.size() < mapping.size()) return false;
  if (frame.remote || frame.fd || frame.error || frame.len != l->total) return false;
  for (std::size_t i = 0; i < mapping.size(); ++i) {
    const KnownObject* k = FindKnownObject(static_cast<std::uint16_t>(mapping[i] >> 16));
    const bool is_signed = k != nullptr && k->kind == ValueKind::kSigned;
    values[i] = ReadEntry(frame.Payload().subspan(l->offset[i], l->size[i]), l->size[i], is_signed);
  }
  return true;
}

}  // namespace exo::hil::cia402
