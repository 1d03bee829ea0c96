#include <array>
#include <cstdio>

#include "exo/hil/canopen/sdo.hpp"
#include "exo/hil/canopen/types.hpp"
#include "exo/hil/cia402/frame_decoder.hpp"
#include "exo/hil/cia402/objects.hpp"
#include "exo/hil/cia402/pdo_codec.hpp"
#include "exo/hil/cia402/state_machine.hpp"

namespace exo::hil::cia402 {
namespace {

template <typename... Args>
std::string Fmt(const char* format, Args... args) {
  std::array<char, 256> buf{};
  const int n = std::snprintf(buf.data(), buf.size(), format, args...);
  return std::string(
      buf.data(), n < 0 ? 0 : std::min<std::size_t>(static_cast<std::size_t>(n), buf.size() - 1));
}

std::string Hex(std::span<const std::uint8_t> bytes) {
  std::string s;
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    if (i != 0) s += ' ';
    s += Fmt("%02X", bytes[i]);
  }
  return s;
}

std::string_view EmcyClass(std::uint16_t code) {
  if (code == 0) return "error reset / no error";
  switch (code) {
    case 0x8110: return "CAN overrun";
    case 0x8120: return "CAN error passive";
    case 0x8130: return "life guard / heartbeat error";
    case 0x8140: return "recovered from bus-off";
    case 0x8210: return "PDO not processed: length error";
    case 0x8220: return "PDO length exceeded";
    case 0x8240: return "unexpected SYNC data length";
    case 0x8250: return "RPDO timeout";
    case 0x8611: return "following error";
    default: break;
  }
  switch (code >> 12) {
    case 0x1: return "generic error";
    case 0x2: return "current";
    case 0x3: return "voltage";
    case 0x4: return "temperature";
    case 0x5: return "device hardware";
    case 0x6: return "device software";
    case 0x7: return "additional modules";
    case 0x8: return "monitoring";
    case 0x9: return "external error";
    case 0xF: return code >= 0xFF00 ? "device specific" : "additional functions";
    default: return "unknown error class";
  }
}

std::string StatuswordText(std::uint16_t sw) {
  const auto s = StateFromStatusword(sw);
  std::string t = Fmt("statusword 0x%04X ", sw);
  t += s ? ToString(*s) : std::string_view("(no valid state)");
  if ((sw & sw::kWarning) != 0U) t += " +warning";
  if ((sw & sw::kInternalLimit) != 0U) t += " +limit";
  return t;
}

std::string ModeName(std::int64_t m) {
  switch (m) {
    case mode::kNoMode: return "no mode";
    case mode::kCsp: return "CSP";
    case mode::kCsv: return "CSV";
    case mode::kCst: return "CST";
    default: return "unknown mode";
  }
}

// "statusword 0x0027 Operation enabled", "position 12345 counts", ...
std::string ValueText(std::uint16_t index, std::uint8_t sub, std::int64_t v) {
  switch (index) {
    case idx::kStatusword: return StatuswordText(static_cast<std::uint16_t>(v));
    case idx::kControlword:
      return Fmt("controlword 0x%04X ", static_cast<unsigned>(v)) +
             std::string(ControlwordCommand(static_cast<std::uint16_t>(v)));
    case idx::kPositionActual: return "position " + std::to_string(v) + " counts";
    case idx::kVelocityActual: return "velocity " + std::to_string(v) + " counts/s";
    case idx::kTorqueActual: return Fmt("torque %.1f %%", static_cast<double>(v) / 10.0);
    case idx::kTargetTorque: return Fmt("target torque %.1f %%", static_cast<double>(v) / 10.0);
    case idx::kTorqueOffset: return Fmt("torque offset %.1f %%", static_cast<double>(v) / 10.0);
    case idx::kModesOfOperation: return "mode " + ModeName(v);
    case idx::kModesDisplay: return "mode display " + ModeName(v);
    case idx::kErrorCode: return Fmt("error code 0x%04X", static_cast<unsigned>(v));
    default: break;
  }
  const KnownObject* k = FindKnownObject(index);
  std::string t = DescribeObject(index, sub) + " = " + std::to_string(v);
  if (k != nullptr && !k->unit.empty()) t += " " + std::string(k->unit);
  return t;
}

std::string SdoValue(std::uint16_t index, std::span<const std::uint8_t> d) {
  if ((index == idx::kStatusword || index == idx::kControlword) && d.size() == 2) {
    const std::string t = ValueText(index, 0, GetLe<std::uint16_t>(d));
    return t.substr(t.find(' ') + 1);  // drop the leading "statusword " / "controlword "
  }
  if ((index == idx::kModesOfOperation || index == idx::kModesDisplay) && d.size() == 1) {
    return ModeName(static_cast<std::int8_t>(d[0])) + " (" +
           std::to_string(static_cast<std::int8_t>(d[0])) + ")";
  }
  const KnownObject* k = FindKnownObject(index);
  if (k != nullptr && k->kind == ValueKind::kString) {
    std::string s = "\"";
    for (const std::uint8_t c : d) s += (c >= 0x20 && c < 0x7F) ? static_cast<char>(c) : '?';
    return s + "\"";
  }
  std::uint64_t u = 0;
  for (std::size_t i = 0; i < d.size(); ++i) u |= std::uint64_t{d[i]} << (8 * i);
  std::int64_t v = static_cast<std::int64_t>(u);
  if (k != nullptr && k->kind == ValueKind::kSigned && !d.empty() && d.size() < 8 &&
      (u >> (8 * d.size() - 1)) != 0U) {
    v = static_cast<std::int64_t>(u | (~std::uint64_t{0} << (8 * d.size())));
  }
  const std::string unit = k != nullptr && !k->unit.empty() ? " " + std::string(k->unit) : "";
  if (k != nullptr && k->kind == ValueKind::kSigned) return std::to_string(v) + unit;
  return Fmt("%llu", static_cast<unsigned long long>(u)) + unit +
         Fmt(" (0x%llX)", static_cast<unsigned long long>(u));
}

std::string SdoText(bool request, const CanFrame& f) {
  if (f.len != 8) return Fmt("malformed SDO (DLC %u, expected 8)", unsigned{f.len});
  const std::uint8_t cs = f.data[0];
  const auto index = GetLe<std::uint16_t>(f.Payload(), 1);
  const std::uint8_t sub = f.data[3];
  const std::string obj = DescribeObject(index, sub);
  const unsigned cmd = cs >> 5;
  if (cs == 0x80) {
    const auto code = GetLe<std::uint32_t>(f.Payload(), 4);
    return Fmt("abort 0x%08X ", code) +
           std::string(canopen::ToString(static_cast<canopen::SdoAbortCode>(code))) + " (" + obj +
           ")";
  }
  const bool expedited = (cs & 0x02U) != 0U;
  const bool sized = (cs & 0x01U) != 0U;
  const std::size_t n = expedited ? canopen::sdo_cs::ExpeditedSize(cs) : 0U;
  const auto bytes = f.Payload().subspan(4, n);
  if (request) {
    switch (cmd) {
      case 1:  // initiate download
        if (expedited) return "download " + obj + " = " + SdoValue(index, bytes);
        return "initiate segmented download " + obj +
               (sized ? Fmt(", %u bytes", GetLe<std::uint32_t>(f.Payload(), 4)) : "");
      case 0:
        return Fmt("download segment, toggle %u, %zu bytes%s", (cs >> 4) & 1U,
                   canopen::sdo_cs::SegmentSize(cs), (cs & 1U) != 0U ? ", last" : "");
      case 2: return "upload " + obj;
      case 3: return Fmt("upload segment request, toggle %u", (cs >> 4) & 1U);
      case 5: return "block upload (not supported by exohil)";
      case 6: return "block download (not supported by exohil)";
      default: return Fmt("unknown client command 0x%02X", cs);
    }
  }
  switch (cmd) {
    case 2:  // initiate upload response
      if (expedited) return "upload " + obj + " = " + SdoValue(index, bytes);
      return "initiate segmented upload " + obj +
             (sized ? Fmt(", %u bytes", GetLe<std::uint32_t>(f.Payload(), 4)) : "");
    case 3: return "download " + obj + " done";
    case 0:
      return Fmt("upload segment, toggle %u, %zu bytes%s", (cs >> 4) & 1U,
                 canopen::sdo_cs::SegmentSize(cs), (cs & 1U) != 0U ? ", last" : "");
    case 1: return Fmt("download segment done, toggle %u", (cs >> 4) & 1U);
    default: return Fmt("unknown server command 0x%02X", cs);
  }
}

std::string_view NmtStateName(std::uint8_t b) {
  if (b == 0x00) return "boot-up";
  if (!canopen::IsNmtState(b)) return "";
  return canopen::ToString(static_cast<canopen::NmtState>(b));
}

std::string OverloadText(std::uint8_t mask) {
  if (mask == 0) return "no overload";
  static constexpr std::array<std::string_view, 6> kAxis = {"Fx", "Fy", "Fz", "Tx", "Ty", "Tz"};
  std::string s = "OVERLOAD";
  for (std::size_t i = 0; i < kAxis.size(); ++i) {
    if ((mask >> i) & 1U) s += " " + std::string(kAxis[i]);
  }
  return s;
}

}  // namespace

std::string_view ControlwordCommand(std::uint16_t c) noexcept {
  if ((c & cw::kFaultReset) != 0U) return "fault reset";
  if ((c & 0x0002U) == 0U) return "disable voltage";
  if ((c & 0x0006U) == 0x0002U) return "quick stop";
  if ((c & 0x0007U) == 0x0006U) return "shutdown";
  if ((c & 0x000FU) == 0x0007U) return "switch on / disable operation";
  if ((c & 0x000FU) == 0x000FU) return "enable operation";
  return "no command";
}

FrameDecoder::FrameDecoder(BusMap map) : map_(std::move(map)) {
  for (const SensorEntry& s : map_.sensors) {
    profiles_.push_back(std::make_unique<rft::RobotousRft>(s.rft));
    states_.emplace_back();
  }
}

std::string FrameDecoder::DescribeSensor(std::size_t i, const CanFrame& f) {
  const SensorEntry& s = map_.sensors[i];
  const rft::RobotousRft& p = *profiles_[i];
  const std::string who = "sensor " + s.name + " ";
  if (f.id == s.rft.ids.command) {
    switch (p.DecodeCommand(f)) {
      case rft::SensorCommand::kStart: return who + "command: start continuous output";
      case rft::SensorCommand::kStop: return who + "command: stop output";
      case rft::SensorCommand::kReadIdentity: return who + "command: read serial number";
      default: return who + "command: malformed (" + Hex(f.Payload()) + ")";
    }
  }
  rft::FtDecodeState& st = states_[i];
  const rft::FtDecodeState before = st;
  rft::FtReading r;
  const rft::DecodeStatus status = p.Decode(f, st, r);
  const auto force = [&](std::size_t off) {
    return GetBe<std::int16_t>(f.Payload(), off) / rft::kRftForceCountsPerN;
  };
  const auto torque = [&](std::size_t off) {
    return GetBe<std::int16_t>(f.Payload(), off) / rft::kRftTorqueCountsPerNm;
  };
  switch (status) {
    case rft::DecodeStatus::kPending: {
      if (st.pending_answer == rft::kRftReadSerial) {
        return who + "response 1/2: serial number answer";
      }
      std::string t =
          who + Fmt("response 1/2: Fx %.2f N, Fy %.2f N, Fz %.2f N", force(1), force(3), force(5));
      if (st.dropped_unpaired != before.dropped_unpaired) {
        t += " (the previous response 1/2 had no 2/2: dropped)";
      }
      return t;
    }
    case rft::DecodeStatus::kReading:
      return who +
             Fmt("response 2/2: Tx %.4f N m, Ty %.4f N m, Tz %.4f N m; ", r.wrench[3], r.wrench[4],
                 r.wrench[5]) +
             OverloadText(r.overload_mask) +
             Fmt(" | reading Fx %.2f Fy %.2f Fz %.2f N, Tx %.4f Ty %.4f Tz %.4f N m", r.wrench[0],
                 r.wrench[1], r.wrench[2], r.wrench[3], r.wrench[4], r.wrench[5]);
    case rft::DecodeStatus::kIdentity:
      return who + "response 2/2: serial number '" +
             std::string(st.identity.data(), st.identity_length) + "'";
    case rft::DecodeStatus::kDropped:
      if (st.dropped_orphan != before.dropped_orphan) {
        return who + Fmt("response 2/2 without 1/2 (dropped): Ty %.4f N m, Tz %.4f N m", torque(1),
                         torque(3));
      }
      return who + "response malformed (dropped): " + Hex(f.Payload());
    case rft::DecodeStatus::kNotForThisSensor: break;
  }
  ++unknown_;
  return "unknown";
}

std::string FrameDecoder::DescribeCanopen(std::string_view bus, const CanFrame& f) {
  const std::uint32_t id = f.id;
  const auto payload = f.Payload();
  if (id == 0x000) {
    if (f.len != 2) return Fmt("NMT malformed (DLC %u, expected 2)", unsigned{f.len});
    const std::uint8_t c = f.data[0];
    const std::string target =
        f.data[1] == 0 ? std::string("all nodes") : "node " + std::to_string(f.data[1]);
    if (!canopen::IsNmtCommand(c)) return Fmt("NMT unknown command 0x%02X, ", c) + target;
    return "NMT " + std::string(canopen::ToString(static_cast<canopen::NmtCommand>(c))) + " " +
           target;
  }
  if (id == 0x080) {
    if (f.len == 0) return "SYNC";
    if (f.len == 1) return "SYNC counter " + std::to_string(f.data[0]);
    return Fmt("SYNC malformed (DLC %u)", unsigned{f.len});
  }
  const unsigned function = id & 0x780U;
  const auto node = static_cast<std::uint8_t>(id & 0x7FU);
  if (node == 0) {
    ++unknown_;
    return "unknown";
  }
  const DriveEntry* d = map_.FindDrive(node, bus);
  std::string who = "node " + std::to_string(node);
  if (d != nullptr) who += " (" + d->joint + ")";
  if (function == 0x080) {
    if (f.len != 8) return who + Fmt(" EMCY malformed (DLC %u, expected 8)", unsigned{f.len});
    const auto code = GetLe<std::uint16_t>(payload, 0);
    return who + Fmt(" EMCY 0x%04X ", code) + std::string(EmcyClass(code)) +
           Fmt(", error register 0x%02X, manufacturer ", f.data[2]) + Hex(payload.subspan(3, 5));
  }
  if (function == 0x700) {
    if (f.len != 1) return who + Fmt(" heartbeat malformed (DLC %u, expected 1)", unsigned{f.len});
    const std::string_view s = NmtStateName(f.data[0]);
    if (s.empty()) return who + Fmt(" heartbeat unknown state 0x%02X", f.data[0]);
    return who + " heartbeat " + std::string(s);
  }
  if (function == 0x580) return who + " SDO response: " + SdoText(false, f);
  if (function == 0x600) return who + " SDO request: " + SdoText(true, f);
  int tpdo = 0;
  int rpdo = 0;
  switch (function) {
    case 0x180: tpdo = 1; break;
    case 0x280: tpdo = 2; break;
    case 0x380: tpdo = 3; break;
    case 0x480: tpdo = 4; break;
    case 0x200: rpdo = 1; break;
    case 0x300: rpdo = 2; break;
    case 0x400: rpdo = 3; break;
    case 0x500: rpdo = 4; break;
    default: break;
  }
  if (tpdo == 0 && rpdo == 0) {
    ++unknown_;
    return "unknown";
  }
  const std::string name =
      tpdo != 0 ? "TPDO" + std::to_string(tpdo) : "RPDO" + std::to_string(rpdo);
  const std::optional<PdoLayout>* layout = nullptr;
  if (d != nullptr) {
    layout = tpdo != 0 ? &d->pdos.tpdo[static_cast<std::size_t>(tpdo - 1)]
                       : &d->pdos.rpdo[static_cast<std::size_t>(rpdo - 1)];
  }
  if (layout == nullptr || !layout->has_value()) {
    return who + " " + name + " (no mapping in the bus map): " + Hex(payload);
  }
  std::array<std::int64_t, kMaxPdoEntries> v{};
  const std::vector<std::uint32_t>& mapping = (*layout)->mapping;
  if (!UnpackPdo(mapping, f, v)) {
    return who + " " + name + Fmt(" length mismatch (DLC %u for the mapping): ", unsigned{f.len}) +
           Hex(payload);
  }
  std::string t = who + " " + name;
  for (std::size_t i = 0; i < mapping.size(); ++i) {
    t += i == 0 ? " " : ", ";
    t += ValueText(static_cast<std::uint16_t>(mapping[i] >> 16),
                   static_cast<std::uint8_t>(mapping[i] >> 8), v[i]);
  }
  return t;
}

std::string FrameDecoder::Describe(std::string_view iface, const CanFrame& f) {
  std::string_view bus;
  for (const BusEntry& b : map_.buses) {
    if (b.name == iface) bus = iface;
  }
  if (f.error) {
    std::string t = Fmt("error frame, classes 0x%08X:", f.id);
    static constexpr std::array<std::pair<std::uint32_t, std::string_view>, 9> kClasses = {{
        {0x001, " tx-timeout"},
        {0x002, " lost-arbitration"},
        {0x004, " controller"},
        {0x008, " protocol"},
        {0x010, " transceiver"},
        {0x020, " no-ack"},
        {0x040, " bus-off"},
        {0x080, " bus-error"},
        {0x100, " restarted"},
    }};
    for (const auto& [bit, name] : kClasses) {
      if ((f.id & bit) != 0U) t += name;
    }
    return t;
  }
  if (f.extended || f.fd) {
    ++unknown_;
    return f.fd ? "unknown (CAN FD frame)" : "unknown (29-bit identifier)";
  }
  if (f.remote) {
    const unsigned function = f.id & 0x780U;
    const unsigned node = f.id & 0x7FU;
    if ((function == 0x180 || function == 0x280 || function == 0x380 || function == 0x480) &&
        node != 0) {
      return Fmt("node %u remote request for TPDO%u", node, (function - 0x180U) / 0x100U + 1U);
    }
    if (function == 0x700 && node != 0) return Fmt("node %u remote request (node guarding)", node);
    ++unknown_;
    return "unknown (remote request)";
  }
  for (std::size_t i = 0; i < map_.sensors.size(); ++i) {
    const SensorEntry& s = map_.sensors[i];
    if (!bus.empty() && s.bus != bus) continue;
    if (f.id == s.rft.ids.command || f.id == s.rft.ids.response1 || f.id == s.rft.ids.response2) {
      return DescribeSensor(i, f);
    }
  }
  return DescribeCanopen(bus, f);
}

}  // namespace exo::hil::cia402
