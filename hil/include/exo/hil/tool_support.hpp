#pragma once
/// @file
/// Small pieces the command-line tools share: a monotonic clock in ns, a SIGINT/SIGTERM flag,
/// the argument cursor of their option loops, node- and interface-list parsing and the default
/// location of config/.

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "exo/hil/bus_map.hpp"

namespace exo::hil::tool {

/// Monotonic time [ns] (CLOCK_MONOTONIC), the clock the CANopen layers run on.
std::int64_t MonotonicNs() noexcept;
/// Wall-clock time [ns since the Unix epoch].
std::int64_t WallNs() noexcept;

/// Puts the calling process under SCHED_BATCH (sched(7)): it keeps its fair share of the
/// processors, but waking it never preempts the task that is running. In a lock-step loop the
/// sender of a batch of frames is then not preempted by their reader after the first frame, so
/// each side wakes once per cycle with the whole batch queued (docs/simulator.md "Closed-loop
/// throughput": 8 to 1 wake-ups per cycle inside User-Mode Linux). Needs no privilege.
/// Not for real-time pacing of real hardware, where a late wake-up is a late cycle.
/// @returns an empty string, or why the kernel refused (errno text).
std::string UseBatchScheduling();

/// Installs handlers so that SIGINT and SIGTERM set StopRequested() instead of killing.
void InstallStopHandlers();
/// True after SIGINT or SIGTERM.
bool StopRequested() noexcept;
/// The signal that set StopRequested() (0 when none).
int StopSignal() noexcept;

/// Walks a tool's arguments: `for (ArgCursor args(argc, argv); args.Next();)`, then
/// `args.Arg()` is the option and `args.Value()` consumes the value after it.
class ArgCursor {
 public:
  ArgCursor(int argc, char** argv) noexcept : argc_(argc), argv_(argv) {}
  /// Moves to the next argument. @returns false when none is left.
  bool Next() noexcept { return ++i_ < argc_; }
  /// The current argument (e.g. "--can").
  [[nodiscard]] std::string_view Arg() const noexcept { return argv_[i_]; }
  /// The argument after the current one, which it consumes.
  /// @throws std::invalid_argument "--can needs a value" when there is none
  std::string Value();

 private:
  int argc_;
  char** argv_;
  int i_ = 0;
};

/// Parses "vcan0,vcan1" into interface names, in order. Throws std::invalid_argument naming
/// `option` for an empty name or an empty list.
std::vector<std::string> ParseInterfaceList(std::string_view text, std::string_view option);

/// Parses "1,2,5-9" into node ids 1..127, in the order given, without duplicates.
/// Throws std::invalid_argument naming `option` and the bad part.
std::vector<std::uint8_t> ParseNodeList(std::string_view text, std::string_view option);

/// Parses the whole of `text` as an unsigned integer in base `base` (10, or 16 for hex digits
/// without a prefix) within [lo, hi]. Throws std::invalid_argument naming `option`, the text and
/// the range (no partial parse: "12.5" or "70000" for a 16-bit option are errors, not 12 / 4464).
std::uint64_t ParseInteger(std::string_view text, std::string_view option, std::uint64_t lo,
                           std::uint64_t hi, int base = 10);
/// Parses the whole of `text` as a finite decimal number within [lo, hi]. Throws
/// std::invalid_argument naming `option`, the text and the range.
double ParseNumber(std::string_view text, std::string_view option, double lo, double hi);

/// The drives of `map` on bus `bus`, in map order; only those in `nodes` when it is not empty.
/// Throws std::invalid_argument naming `source` when a listed node is not a drive on that bus or
/// no drive is left.
std::vector<DriveEntry> SelectDrives(const BusMap& map, std::string_view bus,
                                     std::span<const std::uint8_t> nodes,
                                     const std::string& source);

/// The project's config/ folder: $EXO_CONFIG_DIR if set; else, for an installed tool
/// (PREFIX/bin/exo-...), PREFIX/share/exohil/config; else config/ of the source tree this binary
/// was built from (EXO_SOURCE_CONFIG_DIR).
std::filesystem::path ConfigDir();

}  // namespace exo::hil::tool
