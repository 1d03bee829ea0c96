#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <set>
#include <sstream>

#include "exo/hil/bus_map.hpp"
#include "exo/hil/canopen/pdo.hpp"
#include "exo/hil/cia402/objects.hpp"
#include "exo/hil/hex_text.hpp"
#include "exo/support/format.hpp"
#include "exo/support/input_files.hpp"
#include "exo/support/yaml_reader.hpp"

namespace exo::hil {
namespace {

// Where an entry came from, for messages: 1-based line (0 = unknown) and key path.
struct Where {
  std::size_t line = 0;
  std::string key;
};

[[noreturn]] void Fail(const std::string& source, const Where& w, const std::string& problem) {
  std::ostringstream msg;
  msg << source;
  if (w.line != 0) msg << ':' << w.line;
  msg << ": " << w.key << ": " << problem;
  throw BusMapError(msg.str());
}

// "drives[0].pdos" + "rpdo1" -> "drives[0].pdos.rpdo1".
std::string Child(const std::string& key, std::string_view field) {
  std::string out;
  out.reserve(key.size() + 1 + field.size());
  out += key;
  out += '.';
  out += field;
  return out;
}

Where At(const YAML::Node& n, const std::string& key) {
  const YAML::Mark m = n.Mark();
  return {m.line >= 0 ? static_cast<std::size_t>(m.line) + 1 : 0, key};
}

/// The bus map's shapes on the shared configuration reader (exo::support::YamlReader): its
/// messages, mappings, required keys and strings; hex integers and PDO layouts are the map's own.
class Parser {
 public:
  explicit Parser(const support::YamlReader& r) : r_(r) {}

  [[noreturn]] void Fail(const YAML::Node& n, const std::string& key, const std::string& p) const {
    r_.Fail(n, key, p);
  }

  // Requires `n` to be a map whose keys are all in `allowed`.
  void CheckMap(const YAML::Node& n, const std::string& key,
                std::initializer_list<std::string_view> allowed) const {
    r_.CheckKeys(n, key, allowed);
  }

  YAML::Node Required(const YAML::Node& map, const std::string& key, const char* field) const {
    return r_.Required(map, key, field, "a value");
  }

  std::string String(const YAML::Node& n, const std::string& key) const {
    return r_.NonEmptyString(n, key);
  }

  // Decimal or 0x-hex unsigned integer in [lo, hi].
  std::uint64_t Unsigned(const YAML::Node& n, const std::string& key, std::uint64_t lo,
                         std::uint64_t hi) const {
    if (!n.IsScalar()) Fail(n, key, "expected an integer");
    const std::string& s = n.Scalar();
    std::string_view digits = s;
    int base = 10;
    if (digits.size() > 2 && digits[0] == '0' && (digits[1] == 'x' || digits[1] == 'X')) {
      digits.remove_prefix(2);
      base = 16;
    }
    // A negative number is an integer out of range, not "not an integer".
    const bool negative = digits.size() > 1 && digits[0] == '-';
    if (negative) digits.remove_prefix(1);
    std::uint64_t v = 0;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v, base);
    if (ec != std::errc() || end != digits.data() + digits.size() || digits.empty()) {
      Fail(n, key, "expected an integer (decimal or 0x-hex), got '" + s + "'");
    }
    if (negative || v < lo || v > hi) {
      std::ostringstream m;
      m << "value " << s << " out of range [" << lo << ", " << hi << "]";
      if (hi > 255) m << " (0x" << std::hex << lo << "..0x" << hi << ")";
      Fail(n, key, m.str());
    }
    return v;
  }

  double Positive(const YAML::Node& n, const std::string& key) const { return r_.Positive(n, key); }

  PdoLayout Pdo(const YAML::Node& n, const std::string& key) const {
    CheckMap(n, key, {"transmission", "map", "event_timer_ms"});
    PdoLayout p;
    if (n["event_timer_ms"]) {
      p.event_timer_ms = static_cast<std::uint16_t>(
          Unsigned(n["event_timer_ms"], key + ".event_timer_ms", 0, 0xFFFF));
    }
    const YAML::Node t = Required(n, key, "transmission");
    p.transmission = static_cast<std::uint8_t>(Unsigned(t, key + ".transmission", 0, 255));
    if (p.transmission > 240 && p.transmission < 252) {
      Fail(t, key + ".transmission", "reserved transmission type (expected 0..240 or 252..255)");
    }
    const YAML::Node m = Required(n, key, "map");
    if (!m.IsSequence() || m.size() == 0) Fail(m, key + ".map", "expected a non-empty list");
    unsigned bits = 0;
    for (std::size_t i = 0; i < m.size(); ++i) {
      const std::string k = key + ".map[" + std::to_string(i) + "]";
      const auto e = static_cast<std::uint32_t>(Unsigned(m[i], k, 0, 0xFFFFFFFFU));
      const unsigned len = e & 0xFFU;
      if (len != 8 && len != 16 && len != 32) {
        Fail(m[i], k, "bit length (low byte) must be 8, 16 or 32");
      }
      if ((e >> 16) == 0) Fail(m[i], k, "object index 0 cannot be mapped");
      bits += len;
      p.mapping.push_back(e);
    }
    if (bits > 64) Fail(m, key + ".map", "mapping is " + std::to_string(bits) + " bits (max 64)");
    return p;
  }

  DrivePdos Pdos(const YAML::Node& n, const std::string& key) const {
    CheckMap(n, key, {"rpdo1", "rpdo2", "rpdo3", "rpdo4", "tpdo1", "tpdo2", "tpdo3", "tpdo4"});
    DrivePdos d;
    for (std::size_t i = 0; i < 4; ++i) {
      const std::string r = "rpdo" + std::to_string(i + 1);
      const std::string t = "tpdo" + std::to_string(i + 1);
      if (n[r]) d.rpdo[i] = Pdo(n[r], Child(key, r));
      if (n[t]) d.tpdo[i] = Pdo(n[t], Child(key, t));
    }
    return d;
  }

  const std::string& source() const { return r_.source(); }

 private:
  const support::YamlReader& r_;
};

struct Lines {
  std::vector<std::size_t> buses, drives, sensors;
};

void Validate(const BusMap& map, const std::string& source, const Lines& lines) {
  const auto line = [](const std::vector<std::size_t>& v, std::size_t i) -> std::size_t {
    return i < v.size() ? v[i] : 0;
  };
  if (map.buses.empty()) Fail(source, {0, "buses"}, "at least one bus is required");
  std::set<std::string> bus_names;
  for (std::size_t i = 0; i < map.buses.size(); ++i) {
    const Where w{line(lines.buses, i), "buses[" + std::to_string(i) + "].name"};
    if (map.buses[i].name.empty()) Fail(source, w, "empty bus name");
    if (!bus_names.insert(map.buses[i].name).second) {
      Fail(source, w, "bus '" + map.buses[i].name + "' listed twice");
    }
    if (map.buses[i].bitrate == 0) Fail(source, w, "bitrate must be > 0");
  }
  // CAN ids in use per bus -> the device that owns them.
  std::map<std::pair<std::string, std::uint32_t>, std::string> owner;
  std::set<std::string> names;
  const auto claim = [&](const Where& w, const std::string& bus, std::uint32_t id,
                         const std::string& who) {
    const auto [it, fresh] = owner.emplace(std::make_pair(bus, id), who);
    if (!fresh) {
      Fail(source, w,
           "CAN id " + HexText(id) + " of " + who + " is already used by " + it->second +
               " on bus '" + bus + "'");
    }
  };
  std::set<std::pair<std::string, unsigned>> nodes;
  for (std::size_t i = 0; i < map.drives.size(); ++i) {
    const DriveEntry& d = map.drives[i];
    const std::string key = "drives[" + std::to_string(i) + "]";
    const Where w{line(lines.drives, i), key};
    if (d.node < 1 || d.node > 127) {
      Fail(source, {w.line, key + ".node"},
           "node id " + std::to_string(d.node) + " out of range (expected 1..127)");
    }
    if (bus_names.count(d.bus) == 0) {
      Fail(source, {w.line, key + ".bus"}, "bus '" + d.bus + "' is not declared under buses");
    }
    if (!nodes.emplace(d.bus, d.node).second) {
      Fail(source, {w.line, key + ".node"},
           "node " + std::to_string(d.node) + " listed twice on bus '" + d.bus + "'");
    }
    if (!names.insert(d.joint).second) {
      Fail(source, {w.line, key + ".joint"}, "name '" + d.joint + "' used twice");
    }
    if (!(d.counts_per_rev > 0) || !(d.gear_ratio > 0) || d.rated_torque_mnm == 0) {
      Fail(source, w, "counts_per_rev, gear_ratio and rated_torque_mnm must be > 0");
    }
    const std::string who = "drive " + d.joint + " (node " + std::to_string(d.node) + ")";
    for (const std::uint32_t base : {0x080U, 0x180U, 0x280U, 0x380U, 0x480U, 0x200U, 0x300U, 0x400U,
                                     0x500U, 0x580U, 0x600U, 0x700U}) {
      claim({w.line, key + ".node"}, d.bus, base + d.node, who);
    }
  }
  // NMT and SYNC on every bus that has drives.
  for (const auto& b : map.buses) {
    owner.emplace(std::make_pair(b.name, 0x000U), "NMT");
    owner.emplace(std::make_pair(b.name, 0x080U), "SYNC");
  }
  for (std::size_t i = 0; i < map.sensors.size(); ++i) {
    const SensorEntry& s = map.sensors[i];
    const std::string key = "sensors[" + std::to_string(i) + "]";
    const Where w{line(lines.sensors, i), key};
    if (s.profile != "robotous-rft") {
      Fail(source, {w.line, key + ".profile"},
           "unknown profile '" + s.profile + "' (expected robotous-rft)");
    }
    if (bus_names.count(s.bus) == 0) {
      Fail(source, {w.line, key + ".bus"}, "bus '" + s.bus + "' is not declared under buses");
    }
    if (!names.insert(s.name).second) {
      Fail(source, {w.line, key + ".name"}, "name '" + s.name + "' used twice");
    }
    try {
      const rft::RobotousRft check(s.rft);
    } catch (const std::invalid_argument& e) {
      Fail(source, w, e.what());
    }
    // The serial number is what the sensor answers to an identity read (RFT 0x02: 15 ASCII
    // characters): the bring-up refuses a sensor on these ids that answers with another.
    if (!s.serial.empty()) {
      const bool printable = std::all_of(s.serial.begin(), s.serial.end(),
                                         [](char c) { return c >= 0x20 && c <= 0x7E; });
      if (s.serial.size() > rft::kRftSerialChars || !printable) {
        Fail(source, {w.line, key + ".serial"},
             "'" + s.serial +
                 "': expected at most 15 printable ASCII characters (the RFT's "
                 "serial number answer)");
      }
      for (std::size_t k = 0; k < i; ++k) {
        if (map.sensors[k].serial == s.serial) {
          Fail(source, {w.line, key + ".serial"},
               "'" + s.serial + "' is also sensor " + map.sensors[k].name +
                   "'s: serial numbers "
                   "tell the sensors apart");
        }
      }
    }
    for (const std::uint32_t id : {s.rft.ids.command, s.rft.ids.response1, s.rft.ids.response2}) {
      claim({w.line, key + ".ids"}, s.bus, id, "sensor " + s.name);
    }
  }
}

}  // namespace

double DriveEntry::CountsToRad(std::int32_t counts) const noexcept {
  return counts * (2.0 * std::numbers::pi) / (counts_per_rev * gear_ratio);
}

double DriveEntry::PerMilleToJointNm(std::int16_t per_mille) const noexcept {
  return per_mille / 1000.0 * (rated_torque_mnm / 1000.0) * gear_ratio;
}

const DriveEntry* BusMap::FindDrive(std::uint8_t node, std::string_view bus) const {
  for (const DriveEntry& d : drives) {
    if (d.node == node && (bus.empty() || d.bus == bus)) return &d;
  }
  return nullptr;
}

const SensorEntry* BusMap::FindSensorById(std::uint32_t id, std::string_view bus) const {
  for (const SensorEntry& s : sensors) {
    const auto& i = s.rft.ids;
    if ((id == i.command || id == i.response1 || id == i.response2) &&
        (bus.empty() || s.bus == bus)) {
      return &s;
    }
  }
  return nullptr;
}

namespace {
/// The joint names of the default map, in node order 1..9 (the wire layer knows them only as the
/// labels of this example map; the controller's vocabulary is exo::model's kJointNames).
constexpr std::array<std::string_view, 9> kDefaultJoints = {"SC1", "SC2", "SH1", "SH2", "EL1",
                                                            "EL2", "WR1", "WR2", "WR3"};
}  // namespace

BusMap DefaultBusMap() {
  BusMap m;
  m.buses.push_back({"vcan0", 1000000});
  DrivePdos pdos;
  using canopen::MappingWord;
  namespace idx = cia402::idx;
  pdos.rpdo[0] =
      PdoLayout{1,
                {MappingWord(idx::kControlword, 0, 16), MappingWord(idx::kTargetTorque, 0, 16)},
                kDefaultRpdo1EventTimerMs};
  pdos.tpdo[0] =
      PdoLayout{1,
                {MappingWord(idx::kStatusword, 0, 16), MappingWord(idx::kPositionActual, 0, 32),
                 MappingWord(idx::kTorqueActual, 0, 16)},
                std::nullopt};
  pdos.tpdo[1] = PdoLayout{1, {MappingWord(idx::kVelocityActual, 0, 32)}, std::nullopt};
  // Shoulder joints carry the arm: larger motors; wrist joints small ones (see bus_map.yaml).
  constexpr std::array<std::uint32_t, 9> kRated = {300, 300, 300, 300, 200, 200, 50, 50, 50};
  for (std::size_t i = 0; i < kDefaultJoints.size(); ++i) {
    DriveEntry d;
    d.joint = std::string(kDefaultJoints[i]);
    d.node = static_cast<std::uint8_t>(i + 1);
    d.bus = "vcan0";
    d.eds = "../devices/cst_drive.eds";
    d.counts_per_rev = 16384;
    d.gear_ratio = 100;
    d.rated_torque_mnm = kRated[i];
    d.pdos = pdos;
    m.drives.push_back(d);
  }
  m.sensors.push_back(
      {"UA", "robotous-rft", "vcan0", {rft::kUpperArmIds, 50.0, 5.0}, "EXOHIL-UA-0001"});
  m.sensors.push_back(
      {"FA", "robotous-rft", "vcan0", {rft::kForearmIds, 50.0, 5.0}, "EXOHIL-FA-0002"});
  m.sensors.push_back(
      {"HA", "robotous-rft", "vcan0", {rft::kHandIds, 50.0, 5.0}, "EXOHIL-HA-0003"});
  return m;
}

BusMap ParseBusMap(std::string_view yaml_text, const std::string& source) {
  const support::YamlReader reader = support::YamlReader::FromText(std::string(yaml_text), source);
  const YAML::Node& root = reader.root();
  const Parser p(reader);
  Lines lines;
  BusMap m;
  try {
    if (!root || root.IsNull()) Fail(source, {0, "(document)"}, "empty bus map");
    p.CheckMap(root, "", {"buses", "pdos", "drives", "sensors"});
    const YAML::Node buses = p.Required(root, "", "buses");
    if (!buses.IsSequence()) p.Fail(buses, "buses", "expected a list");
    for (std::size_t i = 0; i < buses.size(); ++i) {
      const std::string key = "buses[" + std::to_string(i) + "]";
      const YAML::Node b = buses[i];
      p.CheckMap(b, key, {"name", "bitrate"});
      BusEntry e;
      e.name = p.String(p.Required(b, key, "name"), key + ".name");
      e.bitrate = static_cast<std::uint32_t>(
          p.Unsigned(p.Required(b, key, "bitrate"), key + ".bitrate", 10000, 8000000));
      lines.buses.push_back(At(b, key).line);
      m.buses.push_back(e);
    }
    DrivePdos common;
    if (root["pdos"]) common = p.Pdos(root["pdos"], "pdos");
    if (const YAML::Node drives = root["drives"]) {
      if (!drives.IsSequence()) p.Fail(drives, "drives", "expected a list");
      for (std::size_t i = 0; i < drives.size(); ++i) {
        const std::string key = "drives[" + std::to_string(i) + "]";
        const YAML::Node d = drives[i];
        p.CheckMap(d, key,
                   {"joint", "node", "bus", "eds", "counts_per_rev", "gear_ratio",
                    "rated_torque_mnm", "pdos"});
        DriveEntry e;
        e.joint = p.String(p.Required(d, key, "joint"), key + ".joint");
        e.node = static_cast<std::uint8_t>(
            p.Unsigned(p.Required(d, key, "node"), key + ".node", 1, 127));
        e.bus = p.String(p.Required(d, key, "bus"), key + ".bus");
        e.eds = p.String(p.Required(d, key, "eds"), key + ".eds");
        e.counts_per_rev = static_cast<std::int32_t>(p.Unsigned(
            p.Required(d, key, "counts_per_rev"), key + ".counts_per_rev", 1, 0x7FFFFFFFU));
        // Physical ranges (docs/protocol.md "Bus map"): the torque scaling of every drive rests
        // on these two. No arm-exoskeleton joint has a gear above 1000:1 or a motor rated above
        // 20 N m (the largest here: 0.3 N m); 0x6076's UNSIGNED32 would accept 4 MN m.
        e.gear_ratio = p.Positive(p.Required(d, key, "gear_ratio"), key + ".gear_ratio");
        if (e.gear_ratio > 1000.0) {
          p.Fail(d["gear_ratio"], key + ".gear_ratio",
                 "expected a gear ratio in (0, 1000], got " + support::FormatNumber(e.gear_ratio));
        }
        e.rated_torque_mnm = static_cast<std::uint32_t>(p.Unsigned(
            p.Required(d, key, "rated_torque_mnm"), key + ".rated_torque_mnm", 1, 20'000));
        e.pdos = d["pdos"] ? p.Pdos(d["pdos"], key + ".pdos") : common;
        lines.drives.push_back(At(d, key).line);
        m.drives.push_back(e);
      }
    }
    if (const YAML::Node sensors = root["sensors"]) {
      if (!sensors.IsSequence()) p.Fail(sensors, "sensors", "expected a list");
      for (std::size_t i = 0; i < sensors.size(); ++i) {
        const std::string key = "sensors[" + std::to_string(i) + "]";
        const YAML::Node s = sensors[i];
        p.CheckMap(s, key,
                   {"name", "profile", "bus", "ids", "force_range_n", "torque_range_nm", "serial"});
        SensorEntry e;
        e.name = p.String(p.Required(s, key, "name"), key + ".name");
        e.profile = p.String(p.Required(s, key, "profile"), key + ".profile");
        e.bus = p.String(p.Required(s, key, "bus"), key + ".bus");
        const YAML::Node ids = p.Required(s, key, "ids");
        if (!ids.IsSequence() || ids.size() != 3) {
          p.Fail(ids, key + ".ids", "expected [command, response1, response2]");
        }
        std::array<std::uint32_t, 3> v{};
        for (std::size_t k = 0; k < 3; ++k) {
          v[k] = static_cast<std::uint32_t>(
              p.Unsigned(ids[k], key + ".ids[" + std::to_string(k) + "]", 0, kCanSffMask));
        }
        e.rft.ids = {v[0], v[1], v[2]};
        e.rft.force_range_n =
            p.Positive(p.Required(s, key, "force_range_n"), key + ".force_range_n");
        e.rft.torque_range_nm =
            p.Positive(p.Required(s, key, "torque_range_nm"), key + ".torque_range_nm");
        if (s["serial"]) e.serial = p.String(s["serial"], key + ".serial");
        lines.sensors.push_back(At(s, key).line);
        m.sensors.push_back(e);
      }
    }
  } catch (const YAML::Exception& e) {
    Fail(source, {e.mark.line >= 0 ? static_cast<std::size_t>(e.mark.line) + 1 : 0, "YAML"}, e.msg);
  }
  Validate(m, source, lines);
  return m;
}

BusMap LoadBusMap(const std::filesystem::path& path) {
  return ParseBusMap(support::ReadInputFile(path, "a bus map (YAML)"), path.string());
}

void ValidateBusMap(const BusMap& map, const std::string& source) { Validate(map, source, {}); }

}  // namespace exo::hil
