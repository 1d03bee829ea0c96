#pragma once
/// @file
/// The bus map: which device sits on which CAN bus with which identifiers, PDO layout and
/// scaling. Loaded from YAML (config/can/bus_map.yaml is the default, equal to DefaultBusMap()).
///
/// YAML layout (every key listed is required unless marked optional; unknown keys are errors):
/// ```yaml
/// buses:                       # at least one
///   - {name: vcan0, bitrate: 1000000}          # interface name, [bit/s]
/// pdos:                        # PDO layout of every drive (a drive may override with `pdos`)
///   rpdo1: {transmission: 1, map: [0x60400010, 0x60710010], event_timer_ms: 50}
///   tpdo1: {transmission: 1, map: [0x60410010, 0x60640020, 0x60770010]}
///   tpdo2: {transmission: 1, map: [0x606C0020]}
/// drives:
///   - {joint: SC1, node: 1, bus: vcan0, eds: ../devices/cst_drive.eds,
///      counts_per_rev: 16384, gear_ratio: 100, rated_torque_mnm: 300}
/// sensors:
///   - {name: UA, profile: robotous-rft, bus: vcan0, ids: [0xF0, 0xF1, 0xF2],
///      force_range_n: 50, torque_range_nm: 5, serial: EXOHIL-UA-0001}
/// ```
/// `serial` (optional): the sensor's serial number, checked against its answer to the identity
/// read by the bring-up (at most 15 printable ASCII characters, unique).
/// `event_timer_ms` (optional, 0..65535, 0 = off) is written to the PDO's 0x1400/0x1800 sub 5:
/// for an RPDO the drive's deadline (CiA 301: no RPDO for that long triggers the drive's 0x6007
/// reaction, EMCY 0x8250), for a TPDO its event timer. The default map gives RPDO1 50 ms, four
/// cycles of the controller's 12.5 ms (a drive tolerates three lost commands).
/// PDO keys are rpdo1..rpdo4 / tpdo1..tpdo4; a PDO absent from the map is disabled. Mapping
/// entries are CiA 301 u32 values (index << 16 | sub << 8 | bit length, lengths 8/16/32, at most
/// 64 bits per PDO); transmission types 0..240 or 252..255. Integers may be decimal or 0x-hex
/// (a leading 0 is NOT octal). `eds` is relative to the bus map file's folder.
///
/// Checks (each a BusMapError naming the file, the line and the key): node ids 1..127, a node
/// listed twice on one bus, a joint or sensor name used twice, an undeclared bus, sensor ids
/// above 0x7FF, any two devices on one bus sharing a CAN id (drives use the CiA 301 predefined
/// connection set), non-positive counts/gear/torque/ranges, a serial too long, not printable or
/// used twice.

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "exo/hil/rft/robotous_rft.hpp"
#include "exo/support/config_error.hpp"

namespace exo::hil {

/// A configuration error in a bus map; what() is "<file>:<line>: <key>: <problem>".
using BusMapError = support::ConfigError;

/// RPDO1 deadline of the default bus map [ms]: four 12.5 ms cycles (see the file comment).
inline constexpr std::uint16_t kDefaultRpdo1EventTimerMs = 50;

/// One PDO: transmission type (0x1400/0x1800 sub2) and mapping entries (0x1600/0x1A00 sub1..n).
struct PdoLayout {
  std::uint8_t transmission = 1;                ///< 0..240 synchronous, 252..255 RTR / event-driven
  std::vector<std::uint32_t> mapping;           ///< index << 16 | sub << 8 | bits
  std::optional<std::uint16_t> event_timer_ms;  ///< sub 5 [ms], written when set; 0 = off
  friend bool operator==(const PdoLayout&, const PdoLayout&) = default;
};

/// The four RPDOs and four TPDOs of a drive; nullopt = PDO disabled.
struct DrivePdos {
  std::array<std::optional<PdoLayout>, 4> rpdo;
  std::array<std::optional<PdoLayout>, 4> tpdo;
  friend bool operator==(const DrivePdos&, const DrivePdos&) = default;
};

/// One CAN bus.
struct BusEntry {
  std::string name;                 ///< interface name, e.g. "vcan0"
  std::uint32_t bitrate = 1000000;  ///< [bit/s]
  friend bool operator==(const BusEntry&, const BusEntry&) = default;
};

/// One CiA 402 drive.
struct DriveEntry {
  std::string joint;                   ///< joint name, e.g. "SC1"
  std::uint8_t node = 0;               ///< CANopen node id 1..127
  std::string bus;                     ///< BusEntry::name
  std::string eds;                     ///< EDS path, relative to the bus map's folder
  std::int32_t counts_per_rev = 0;     ///< encoder counts per MOTOR revolution (0x6064 units)
  double gear_ratio = 0;               ///< motor revolutions per joint revolution, > 0
  std::uint32_t rated_torque_mnm = 0;  ///< 0x6076: motor torque of 1000 per mille [mN m]
  DrivePdos pdos;

  /// Joint angle [rad] for a 0x6064 value [counts].
  [[nodiscard]] double CountsToRad(std::int32_t counts) const noexcept;
  /// Joint torque [N m] for a 0x6071/0x6077 value [per mille] (ideal gear: motor x ratio).
  [[nodiscard]] double PerMilleToJointNm(std::int16_t per_mille) const noexcept;
  friend bool operator==(const DriveEntry&, const DriveEntry&) = default;
};

/// One force/torque sensor.
struct SensorEntry {
  std::string name;                      ///< e.g. "UA"
  std::string profile = "robotous-rft";  ///< the only profile so far
  std::string bus;
  rft::RftParams rft;
  /// The sensor's serial number (its answer to the identity read, RFT 0x02; at most 15
  /// printable ASCII characters, unique in the map); empty: not checked by the bring-up.
  std::string serial;
  friend bool operator==(const SensorEntry&, const SensorEntry&) = default;
};

/// The whole bus map.
struct BusMap {
  std::vector<BusEntry> buses;
  std::vector<DriveEntry> drives;
  std::vector<SensorEntry> sensors;

  /// The drive with node id `node` on `bus` (any bus when `bus` is empty), or nullptr.
  [[nodiscard]] const DriveEntry* FindDrive(std::uint8_t node, std::string_view bus = {}) const;
  /// The sensor with `id` as command or response id on `bus` (any when empty), or nullptr.
  [[nodiscard]] const SensorEntry* FindSensorById(std::uint32_t id,
                                                  std::string_view bus = {}) const;
  friend bool operator==(const BusMap&, const BusMap&) = default;
};

/// The default bus map of the design brief (equal to config/can/bus_map.yaml).
BusMap DefaultBusMap();

/// Parses and checks a bus map. `source` names it in errors. Throws BusMapError.
BusMap ParseBusMap(std::string_view yaml_text, const std::string& source);
/// Reads and checks a bus map file. Throws BusMapError (also when it cannot be read).
BusMap LoadBusMap(const std::filesystem::path& path);
/// Checks the cross-entry rules above on an assembled map. Throws BusMapError.
void ValidateBusMap(const BusMap& map, const std::string& source);

}  // namespace exo::hil
