#pragma once
/// @file
/// The comparison engine of exo-candiff: two candump logs of one bus, compared per CAN id (frame
/// counts, periods, jitter) and cycle by cycle from each log's first enabled cycle.
///
/// Terms (docs/protocol.md "Comparing two logs"):
/// - a **cycle** k is the frames after the k-th SYNC (COB-ID 0x080, 1-based) up to the next SYNC
///   (or the end of the log); the SYNC itself opens the cycle and is compared with it;
/// - the **first enabled cycle** is the first cycle at whose end the latest TPDO1 statusword of
///   every drive of the bus map is "Operation enabled" (CiA 402: (sw & 0x6F) == 0x27), the
///   statusword found through the drive's TPDO1 mapping (object 0x6041);
/// - **asynchronous** frames, whose time is the wall clock by CiA 301 (NMT 0x000, heartbeat and
///   boot-up 0x701..0x77F), are left out of the cycle comparison and compared by count and period
///   only.
/// Two cycles are identical when their remaining frames are equal in order, identifier, flags,
/// length and bytes. Timestamps and interface names are never compared in a cycle.
///
/// Not real-time: builds std::vector and std::string freely.

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "exo/hil/bus_map.hpp"
#include "exo/hil/candump_log.hpp"

namespace exo::hil::candiff {

/// The CiA 301 default SYNC COB-ID (object 0x1005).
inline constexpr std::uint32_t kSyncId = 0x080;

/// A frame's identity for grouping: the identifier with the extended (0x80000000) and error
/// (0x20000000) flags folded in, as candump prints them.
using IdKey = std::uint32_t;
/// The key of `frame`.
IdKey KeyOf(const CanFrame& frame) noexcept;
/// The key as candump prints the identifier: 3 hex digits for a base frame, 8 otherwise.
std::string KeyText(IdKey key);

/// True for the ids left out of the cycle comparison: NMT (0x000) and heartbeat / boot-up
/// (0x701..0x77F), base format, not error frames.
bool IsAsynchronousId(IdKey key) noexcept;
/// IsAsynchronousId() of the frame's key.
bool IsAsynchronous(const CanFrame& frame) noexcept;

/// One candump log, read whole, with the line number of every record.
struct Log {
  std::string source;  ///< the name used in messages (the file name)
  std::vector<CandumpRecord> records;
  std::vector<std::size_t> lines;   ///< 1-based line of each record, parallel to records
  std::vector<std::string> ifaces;  ///< the interfaces met, in order of appearance
};

/// Reads a candump -l / -L log; blank lines and lines starting with '#' are skipped. Throws
/// CandumpParseError ("<source>:<line>: <reason>: '<text>'") at the first corrupt line.
Log ReadLog(std::istream& in, const std::string& source);
/// Reads a log file; throws std::runtime_error naming the file when it cannot be opened.
Log ReadLog(const std::string& path);

/// The cycles of one log.
struct Cycles {
  std::vector<std::size_t> sync_records;  ///< record index of SYNC 1, 2, ... (cycle k opens at
                                          ///< sync_records[k-1])
  /// The first enabled cycle as a 0-based index into sync_records (SYNC number = index + 1), or
  /// nullopt when no cycle has every drive enabled (or the map has no drive).
  std::optional<std::size_t> first_enabled;
  std::size_t drives_seen_enabled = 0;  ///< drives whose TPDO1 ever said Operation enabled
};
/// Splits `log` into cycles and finds the first enabled cycle with `map`'s drives.
Cycles FindCycles(const Log& log, const BusMap& map);

/// Frame count and timing of one CAN id in one log, over the whole log.
struct IdTiming {
  std::uint64_t frames = 0;
  /// Period statistics over the gaps between consecutive frames of the id [us]; valid when
  /// frames >= 2.
  double mean_period_us = 0;
  double period_sd_us = 0;       ///< standard deviation of the gaps (jitter)
  double period_max_dev_us = 0;  ///< largest |gap - mean| (worst jitter)
};

/// One row of the per-id table.
struct IdRow {
  IdKey key = 0;
  std::string name;  ///< from the bus map: "SYNC", "TPDO1 node 3 (SH1)", "sensor UA response 1"
  IdTiming a, b;
  std::uint64_t differing_frames = 0;  ///< frames of this id that differ in the compared cycles
};

/// One frame that differs in a cycle: the n-th frame of an id in A against the n-th of the same
/// id in B (one of them absent when a log has fewer frames of that id in the cycle).
struct FrameDifference {
  IdKey key = 0;
  std::optional<CanFrame> a, b;
  std::size_t line_a = 0, line_b = 0;  ///< the frames' lines in their logs (0 = absent)
};

/// The whole comparison.
struct Comparison {
  std::vector<IdRow> ids;  ///< every id of either log, by key
  std::size_t syncs_a = 0, syncs_b = 0;
  std::optional<std::size_t> enabled_a, enabled_b;  ///< SYNC number (1-based) of the first enabled
                                                    ///< cycle of each log
  std::size_t cycles_a = 0, cycles_b = 0;  ///< cycles from the first enabled one to the end
  std::size_t compared = 0;                ///< min(cycles_a, cycles_b)
  std::size_t identical = 0;               ///< compared cycles that are identical
  /// The first divergent cycle, counted from the first enabled cycle (0 = the first enabled
  /// cycle itself); also set (= compared) when every compared cycle is identical but one log
  /// has more cycles than the other.
  std::optional<std::size_t> first_divergent;
  std::size_t first_divergent_sync_a = 0, first_divergent_sync_b = 0;  ///< its SYNC numbers
  std::size_t first_divergent_line_a = 0, first_divergent_line_b = 0;  ///< its SYNC's lines
  /// The frames that differ in the first divergent cycle; empty when the cycle's frames are the
  /// same but in another order (order_differs), or when it is only missing in one log.
  std::vector<FrameDifference> differences;
  bool order_differs = false;  ///< the first divergent cycle has the same frames in another order
  bool enabled_in_both() const noexcept { return enabled_a.has_value() && enabled_b.has_value(); }
  /// True when both logs have an enabled cycle and are identical from it to their ends.
  bool Identical() const noexcept { return enabled_in_both() && !first_divergent.has_value(); }
};

/// Compares two logs of the same bus (see the file comment). `map` names the ids and gives the
/// drives and their TPDO1 layout.
Comparison Compare(const Log& a, const Log& b, const BusMap& map);

/// The name of an id on the bus of `map`: "NMT", "SYNC", "EMCY node 3 (SH1)", "TPDO1 node 3
/// (SH1)", "RPDO1 ...", "SDO response ...", "SDO request ...", "heartbeat node 3 (SH1)",
/// "sensor UA command", "sensor UA response 1"; "" for an id the map does not explain.
std::string IdName(IdKey key, const BusMap& map);

/// Writes the report of `c` (tables, the first divergent cycle, the verdict as the last line).
void PrintReport(std::ostream& out, const Comparison& c, const Log& a, const Log& b,
                 const BusMap& map);

/// The one-line verdict (the report's last line, without the newline).
std::string Verdict(const Comparison& c);

}  // namespace exo::hil::candiff
