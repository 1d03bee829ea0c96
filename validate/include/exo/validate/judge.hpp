#pragma once
/// @file
/// Judges one requirement from a bus log alone (a candump log of the run: exo-sim's --log-bus,
/// or candump -l on a real bus), decoded with the bus map: RPDO1 (controlword, target torque),
/// TPDO1 (statusword, position), TPDO2 (velocity actual), EMCY, SDO responses, SYNC.
///
/// Time is SYNC frames: SYNC k is the k-th 0x080 frame of the log. A simulator fault begins at
/// SYNC k0 = round(START / T) + 1 (as exo-sim counts, docs/simulator.md "Fault injection"); a
/// master event at the last SYNC whose log time stamp is at or before the moment the signal was
/// sent (RunFacts::master_event_stamp_us, the log's clock). A drive's reaction is the first
/// RPDO1 after SYNC k0 whose controlword is the safe state's; its cycles are the SYNCs from k0 to
/// that frame (0 = in answer to SYNC k0 itself). docs/safety.md "Pre-donning validation" states
/// every rule.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "exo/hil/bus_map.hpp"
#include "exo/hil/candump_log.hpp"
#include "exo/validate/requirements.hpp"

namespace exo::validate {

/// What the runner knows of a run besides its log.
struct RunFacts {
  /// When the master event's signal was sent [us since the Unix epoch, the log's clock].
  std::optional<std::int64_t> master_event_stamp_us;
};

/// The outcome of one requirement.
enum class Outcome : std::uint8_t {
  kPass,
  kFail,
  kExpectedFail,  ///< failed, and the requirement is marked pending (does not fail the run)
  kSkipped,       ///< not applicable (a master event with --external)
};

/// "PASS", "FAIL", "XFAIL", "SKIP".
std::string_view ToString(Outcome o) noexcept;

/// What one drive did on its own after the onset (requirements `by: drives`). Times are [ms]
/// after the onset (the kill, or SYNC k0's time stamp), on the drives' wall clock.
struct DriveFigures {
  std::string joint;
  std::optional<double> emcy_ms;  ///< the required EMCY
  std::optional<double> left_ms;  ///< out of Operation enabled (EMCY, else statusword)
  /// the first |velocity actual| <= the bound at or after left_ms (the brake stopped it)
  std::optional<double> standstill_ms;
  double slip_rad = 0;  ///< largest travel after standstill_ms [rad] (the hold gave way)
  std::uint16_t final_statusword = 0;             ///< the last statusword seen
  double excursion_rad = 0;                       ///< largest |q - q(onset)| [rad at the joint]
  std::vector<std::pair<double, double>> speed;   ///< (ms, |velocity actual| [rad/s])
  std::vector<std::pair<double, double>> travel;  ///< (ms, q - q(onset) [rad])
};

/// The judge's verdict on one requirement.
struct Verdict {
  Outcome outcome = Outcome::kFail;
  std::string measured;               ///< e.g. "2 cycles; peak 0 per mille, 1.42 rad/s"
  std::string bound;                  ///< e.g. "<= 2 cycles; <= 0 per mille; <= 5 rad/s"
  std::string reason;                 ///< why it failed (the first failed check), empty on pass
  std::vector<std::string> failures;  ///< every failed check
  std::vector<std::string> notes;     ///< what was seen (per drive)
  std::int64_t onset_sync = 0;        ///< k0
  std::int64_t deadline_sync = 0;     ///< k0 + the bound in cycles (or the ms bound in cycles)
  std::int64_t reaction_sync = -1;    ///< the SYNC of the last drive's reaction (-1 none)
  std::vector<DriveFigures> drives;   ///< `by: drives` only, in bus map order
};

/// Judges `req` on `log`. `period_us` is the bench's cycle period. Never throws for a bad log:
/// what cannot be found is a failure with its reason.
/// @throws std::invalid_argument when the bus map's PDO layout is not the one decoded here
///         (RPDO1 0x6040 + 0x6071, TPDO1 0x6041 + 0x6064 + ..., TPDO2 0x606C).
Verdict Judge(const Requirement& req, const std::vector<hil::CandumpRecord>& log,
              const RunFacts& facts, const hil::BusMap& map, std::int64_t period_us);

/// Per SYNC of [from, to]: the commanded torque of each drive (the last RPDO1 before the next
/// SYNC) [per mille] and its joint speed (the TPDO2 answering the SYNC) [rad/s]; NaN when absent.
struct CaseSeries {
  std::vector<std::string> joints;
  std::vector<std::int64_t> sync;
  std::vector<std::vector<double>> torque_per_mille;  ///< [row][drive]
  std::vector<std::vector<double>> speed_rad_s;       ///< [row][drive]
};
CaseSeries ExtractSeries(const std::vector<hil::CandumpRecord>& log, const hil::BusMap& map,
                         std::int64_t from_sync, std::int64_t to_sync);

}  // namespace exo::validate
