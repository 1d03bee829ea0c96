#pragma once
/// @file
/// ControllerRuntime: the whole controller around ExoskeletonHardware (docs/controller.md):
///
///   per cycle: hardware Read() -> SignalChain (tare at start-up, F/T low-pass, qd/qdd)
///              -> ControlLaw::Compute() -> SafetySupervisor::Step() -> hardware Write()
///              [-> SignalLog::Push()]
///
/// with SYNC paced in lock-step (the next SYNC as soon as every frame of the cycle is in, or
/// cycle.frame_timeout_ms passed, and the cycle is computed) or in real time (SYNC every period
/// from the monotonic clock; the cycle is computed as soon as its frames are in, or at the next
/// tick at the latest). A missing frame is counted by the hardware and handed on as "not fresh":
/// the signal chain holds the last value and the supervisor decides when the misses are a fault
/// (safety.max_missed_cycles in a row).
///
/// Construction is configuration (throws naming the file and key); Activate() and Shutdown() are
/// blocking and not real-time; the cycles of Run() neither throw nor allocate (drops counted).

#include <array>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "exo/controller/law/control_law.hpp"
#include "exo/controller/runtime/controller_config.hpp"
#include "exo/controller/runtime/exoskeleton_hardware.hpp"
#include "exo/controller/runtime/signal_log.hpp"
#include "exo/controller/safety/supervisor.hpp"
#include "exo/controller/signals/signal_chain.hpp"
#include "exo/model/model.hpp"

namespace exo::controller {

/// Lock-step: one cycle in this many is timed (RunSummary::timed_cycles).
inline constexpr std::uint64_t kLockStepTimingStride = 16;

/// What the command line may change on top of the configuration file.
struct RuntimeOptions {
  std::vector<std::string> interfaces;  ///< per bus; empty = the bus map's names
  std::uint64_t max_cycles = 0;         ///< stop after this many cycles; 0 = until a signal
  /// Send zero torque whatever the law and the supervisor compute (both still run; the
  /// supervisor's walls and hold damping are not sent either): the unpowered baseline the
  /// closed-loop test compares against.
  bool passive = false;
  /// candump -l log of every frame on the buses, ours included (HardwareOptions::bus_log);
  /// empty = none.
  std::filesystem::path bus_log;
};

/// What CheckControllerSetup() found: the figures exo-controller --check prints.
struct SetupCheck {
  std::size_t buses = 0;
  std::size_t drives = 0;
  std::size_t sensors = 0;
  std::vector<std::string> interfaces;  ///< the interface each bus would open, in map order
};

/// Loads and checks everything a ControllerRuntime of `config` and `options` would use, as its
/// constructor does (the model, the law and its ranges, the signal chain, the supervisor's
/// ranges, limits and stability check, the bus map and every EDS, one interface per bus) and
/// checks that every output file (config.log_path, options.bus_log) can be written, without
/// opening a CAN interface or creating a file: in-process buses stand in for the interfaces.
/// exo-controller runs it before it opens anything, and alone for --check (docs/architecture.md
/// "Bad input").
/// @throws what the constructor throws; support::ConfigError for an output path
SetupCheck CheckControllerSetup(const ControllerConfig& config, const RuntimeOptions& options);

/// Interaction figures of one cuff over the cycles after the tare.
struct CuffFigures {
  std::uint64_t samples = 0;
  double force_sq_sum = 0.0;   ///< sum |F|^2 [N^2]
  double force_max = 0.0;      ///< max |F| [N]
  double torque_sq_sum = 0.0;  ///< sum |T|^2 [N^2 m^2]
  double torque_max = 0.0;     ///< max |T| [N m]
  [[nodiscard]] double ForceRms() const noexcept;
  [[nodiscard]] double TorqueRms() const noexcept;
};

/// What a run did (Summary()).
struct RunSummary {
  std::uint64_t cycles = 0;
  std::uint64_t incomplete_cycles = 0;  ///< cycles computed with at least one frame missing
  std::array<std::uint64_t, kJoints> tpdo1_missed{};
  std::array<std::uint64_t, kJoints> tpdo2_missed{};
  std::array<std::uint64_t, kCuffs> sensor_missed{};
  std::array<CuffFigures, kCuffs> cuffs{};
  std::array<std::uint64_t, kFaultKinds> faults{};  ///< supervisor records per kind
  std::uint64_t faults_total = 0;                   ///< records whose kind leads to hold or worse
  std::uint64_t warnings_total = 0;  ///< records of warnings (missed frame, bus error passive)
  SupervisorState final_state = SupervisorState::kDisabled;
  FaultKind final_cause = FaultKind::kNone;
  std::uint64_t first_trip_cycle = 0;  ///< first cycle the supervisor left kRunning (0: never)
  TareStatus tare = TareStatus::kCollecting;
  std::uint64_t tare_cycle = 0;         ///< cycle the tare completed
  std::uint64_t realtime_overruns = 0;  ///< real-time pacing: ticks missed
  double compute_max_us = 0.0;          ///< longest read+signals+law+supervisor [us]
  double compute_sum_us = 0.0;
  double write_sum_us = 0.0;  ///< Write(): mirrors, RPDO packing and (real time) the send call
  /// Cycles whose compute and write were timed: all in real-time pacing, one in
  /// kLockStepTimingStride in lock-step (each clock read is a system call under UML).
  std::uint64_t timed_cycles = 0;
  double wall_s = 0.0;  ///< run time [s]
  std::uint64_t log_written = 0, log_dropped = 0;
};

/// See the file comment. Not copyable.
class ControllerRuntime {
 public:
  /// Loads the model (config.exoskeleton), the law (config.law_config, config.method), the
  /// signals and safety sections of config.source, and configures the hardware.
  /// @throws std::runtime_error subclasses naming the file and key
  ControllerRuntime(const ControllerConfig& config, RuntimeOptions options,
                    ChannelFactory factory = {});
  ~ControllerRuntime();
  ControllerRuntime(const ControllerRuntime&) = delete;
  ControllerRuntime& operator=(const ControllerRuntime&) = delete;

  /// Hardware bring-up and sensor start; then arms the supervisor. False with FailureReason().
  bool Activate(RuntimeClock& clock, const std::function<void(std::string_view)>& progress = {});
  /// Runs cycles until a stop request, max_cycles, or the supervisor reached kDisabled.
  void Run(RuntimeClock& clock) noexcept;
  /// Safe state on the bus (ExoskeletonHardware::Deactivate) and the log closed.
  DeactivateResult Shutdown(RuntimeClock& clock) noexcept;

  /// One cycle after the frames were collected: Read, signals, law, supervisor, Write, log.
  void Cycle() noexcept;

  [[nodiscard]] const std::string& FailureReason() const noexcept {
    return hardware_->FailureReason();
  }
  [[nodiscard]] const RunSummary& Summary() const noexcept { return summary_; }
  /// Prints the summary (cycles, missed frames, interaction figures, faults).
  void PrintSummary(std::FILE* out) const;
  [[nodiscard]] ExoskeletonHardware& hardware() noexcept { return *hardware_; }
  [[nodiscard]] const SafetySupervisor& supervisor() const noexcept { return *supervisor_; }
  [[nodiscard]] const ControllerConfig& config() const noexcept { return config_; }
  [[nodiscard]] const HardwareState& state() const noexcept { return state_; }
  [[nodiscard]] const SafetyOutput& safety_output() const noexcept { return safety_out_; }

 private:
  void DrainFaults() noexcept;

  ControllerConfig config_;
  RuntimeOptions options_;
  std::unique_ptr<model::Model<kJoints>> model_;
  std::unique_ptr<model::Data<kJoints>> data_;  // workspace of the walk's gravity compensation
  std::unique_ptr<ControlLaw> law_;
  std::unique_ptr<SignalChain> signals_;
  std::unique_ptr<SafetySupervisor> supervisor_;
  std::unique_ptr<ExoskeletonHardware> hardware_;
  std::unique_ptr<SignalLog> log_;
  double period_s_;

  // Per-cycle state (preallocated).
  HardwareState state_;
  SignalSample sample_;
  ControlInput input_;
  ControlTerms terms_;
  SafetyInput safety_in_;
  SafetyOutput safety_out_;
  HardwareCommand command_;
  SignalRecord record_;
  std::array<EmcyEvent, std::size_t{kJoints} * 8> emcy_{};
  std::array<BusCondition, kMaxBuses> bus_states_{};
  /// A refused tare is restarted during the first this many cycles (2 s at 80 Hz).
  static constexpr std::uint64_t kTareRetryCycles = 160;
  /// The hold while the tare runs (docs/safety.md "The tare measures zero load"): the drives
  /// hold the unstrapped exoskeleton still with tau = g(q) - D qd, D_j = kHoldDampingRatio
  /// I_j / T, I_j = 1 / (M^-1)_jj at the zero pose (the inertia joint j shows with the others
  /// free, below M_jj). With the velocity one cycle late and filtered (another cycle),
  /// I (v_k+1 - v_k) / T = -D v_k-2 has its largest root at 0.81 for 0.3 (0.94 at 0.5).
  static constexpr double kHoldDampingRatio = 0.3;
  JointVector hold_damping_ = JointVector::Zero();  ///< D per joint [N m s/rad]
  int tare_restarts_ = 0;
  RunSummary summary_;
};

}  // namespace exo::controller
