#pragma once
/// @file
/// The safety requirements exo-validate checks (config/validation/*.yaml, docs/safety.md
/// "Pre-donning validation"): each an id that traces to docs/safety.md, the fault or master event
/// that starts it, the scenario it runs in, and the reaction required on the bus.
///
/// YAML layout (unknown keys are errors; errors are "FILE:LINE: KEY: what was expected"):
/// ```yaml
/// cycle_period_us: 12500           # T of the bench [us] (exo-sim's cycle_period_us)
/// defaults: {scenario: elbow_flexion@1.5, seed: 3}
/// requirements:
///   - id: SR-1                     # unique
///     trace: "docs/safety.md 3.3 emergency"
///     title: An EMCY of one drive quick-stops every drive at once
///     fault: emcy=0x2310:EL2@1.5   # an exo-sim --fault spec, passed on unchanged; or
///     # master: sigkill@3.0        # a master event at simulated time T [s]: sigint | sigkill
///     reaction:
///       safe_state: quick_stop     # quick_stop | disable | hold
///       within_cycles: 0           # or within_ms: 6000 (one of the two)
///       max_torque_per_mille_after: 0
///       max_joint_speed_after: 5.0 # [rad/s]
///       no_enable_until: end       # end | recovery (quick_stop / disable only)
///       hold_cycles: 40            # hold only: cycles the hold envelope must last
///       by: drives                 # master (default; sigkill: drives): who must react
///       emcy: 0x8130               # drives: the EMCY every drive must send after the onset
///       standstill_within_ms: 6500 # drives: every joint brought to standstill (|qd| <=
///                                  # max_joint_speed_after) by then, read by SDO
///       max_excursion_rad: 0.5     # drives: largest joint travel after the onset [rad]
///     pending: "why it cannot pass yet"   # optional: a failure is expected and reported
/// ```

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "exo/support/config_error.hpp"

namespace exo::validate {

/// A configuration error in a requirement file; what() is "FILE:LINE: KEY: what was expected".
using RequirementError = support::ConfigError;

/// The state every drive must be commanded into (or, for a master death, reach on its own).
enum class SafeState : std::uint8_t {
  kQuickStop,  ///< controlword 0x0002 (quick stop) or 0x0000 (disable voltage), torque as bounded
  kDisable,    ///< controlword 0x0000 (disable voltage) or 0x0006 (shutdown)
  kHold,       ///< controlword 0x000F kept (enabled, gravity support), torque and speed bounded
};

/// What the master does at a simulated time (the tool sends the signal to the controller).
enum class MasterEvent : std::uint8_t { kSigint, kSigkill };

/// Who must bring the drives to the safe state.
enum class ReactionBy : std::uint8_t {
  /// The master: judged on the controlwords and torques it commands (RPDO1).
  kMaster,
  /// The drives on their own (the master is dead or cannot reach them): judged on what the
  /// drives send (EMCY, TPDOs) and on what exo-validate reads from them by SDO after the onset
  /// (0x6041, 0x6064, 0x606C, polled), on the drives' wall clock.
  kDrives,
};

/// Until when no enable (controlword 0x000F) may follow the reaction.
enum class NoEnableUntil : std::uint8_t {
  kEnd,       ///< never again in the run
  kRecovery,  ///< until the fault has ended and the drive was walked back through 0x0006
};

/// An exo-sim fault spec KIND[=CODE]:TARGET@START[+DURATION] (docs/simulator.md "Fault
/// injection"): the text is passed on unchanged; the times say where the onset is.
struct SimFault {
  std::string spec;                  ///< as written
  std::string kind;                  ///< e.g. "emcy", "drive_silent" (any kind exo-sim knows)
  std::string target;                ///< e.g. "EL2", "FA", "vcan0"
  double start_s = 0;                ///< START [s, simulated]
  std::optional<double> duration_s;  ///< DURATION [s]; none = to the end of the run
};

/// The required reaction.
struct Reaction {
  SafeState safe_state = SafeState::kQuickStop;
  std::optional<int> within_cycles;                  ///< SYNCs from the onset to the safe state
  std::optional<double> within_ms;                   ///< [ms] from the onset to the safe state
  std::optional<double> max_torque_per_mille_after;  ///< peak |target torque| after the reaction
  std::optional<double> max_joint_speed_after;       ///< peak |joint speed| after it [rad/s]
  NoEnableUntil no_enable_until = NoEnableUntil::kEnd;
  int hold_cycles = 40;  ///< hold: cycles the envelope must last
  ReactionBy by = ReactionBy::kMaster;
  std::optional<std::uint16_t> emcy;  ///< drives: the EMCY code each drive must send
  /// drives: [ms] from the onset by which every joint was brought to standstill (the first
  /// |velocity actual| <= max_joint_speed_after after its drive's reaction; what it did after
  /// that is reported as the slip)
  std::optional<double> standstill_within_ms;
  std::optional<double> max_excursion_rad;  ///< drives: largest |q - q(onset)| [rad]
};

/// One requirement.
struct Requirement {
  std::string id;
  std::string trace;  ///< the docs/safety.md section it traces to
  std::string title;
  std::string scenario;  ///< exo-sim --scenario
  int seed = 3;          ///< exo-sim --seed
  std::optional<SimFault> fault;
  std::optional<MasterEvent> master;
  double master_at_s = 0;  ///< simulated time of the master event [s]
  Reaction reaction;
  std::string pending;   ///< non-empty: expected to fail until what it says exists
  std::size_t line = 0;  ///< line of the entry in its file (reports)
};

/// A whole requirement file.
struct RequirementSet {
  std::string source;  ///< the file
  std::int64_t cycle_period_us = 12500;
  std::vector<Requirement> requirements;
};

/// Parses KIND[=CODE]:TARGET@START[+DURATION]. @throws std::invalid_argument with the reason.
SimFault ParseSimFault(std::string_view spec);
/// Parses sigint@T / sigkill@T. @throws std::invalid_argument with the reason.
std::pair<MasterEvent, double> ParseMasterEvent(std::string_view text);

/// Parses a requirement file's text; `source` names it in errors. @throws RequirementError.
RequirementSet ParseRequirements(const std::string& yaml_text, const std::string& source);
/// Reads a requirement file. @throws RequirementError (also when it cannot be read).
RequirementSet LoadRequirements(const std::filesystem::path& path);

/// "quick_stop", "disable", "hold".
std::string_view ToString(SafeState s) noexcept;
/// "sigint", "sigkill".
std::string_view ToString(MasterEvent e) noexcept;
/// "master", "drives".
std::string_view ToString(ReactionBy b) noexcept;
/// How long after the onset exo-validate must keep reading the drives of a `by: drives`
/// requirement [ms]: the larger of within_ms and standstill_within_ms.
double DriveWatchMs(const Reaction& r) noexcept;
/// The last SYNC a fault judged on the master's commands needs in the log: the onset k0, the
/// bound (cycles, or within_ms in cycles), hold_cycles for a hold, and kCaseTailCycles more
/// to show that nothing is enabled again. exo-validate ends such a case there.
std::int64_t CaseEndSync(const Requirement& r, std::int64_t period_us) noexcept;
/// Cycles after the deadline (and the hold) that a case still records.
inline constexpr std::int64_t kCaseTailCycles = 80;

}  // namespace exo::validate
