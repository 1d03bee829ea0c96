#pragma once
/// @file
/// Small pieces the command-line tools share: a monotonic clock in ns, a SIGINT/SIGTERM flag,
/// the drives a tool's --nodes selects and the default location of config/. Their option
/// parsing is exo::cli's (cli/include/exo/cli/tool_options.hpp, on CLI11).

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
