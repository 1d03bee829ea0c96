#pragma once
/// @file
/// The safety supervisor (docs/safety.md): outside the control law, it alone
/// decides the torque and the drive commands that reach the bus. Per cycle it is given the
/// measured joint state, the law's tau_cmd and tau_gravity, what arrived from each drive and
/// sensor, statuswords, heartbeat and EMCY events and the bus states; it returns per-joint
/// torques, a command per drive and its state, and logs what it detected.
///
/// Torque path, every cycle, per joint i (walls and limits also in kHold):
///   base  = tau_cmd (kRunning) | tau_gravity - D_hold qd (kHold) | 0 (kQuickStop, kDisabled)
///   wall  = -K_w (q - w_hi) - D_w qd   when q > w_hi = upper - wall_margin_rad
///           -K_w (q - w_lo) - D_w qd   when q < w_lo = lower + wall_margin_rad, else 0
///   tau   = clamp(base + wall, +-torque_limit), then |tau - tau_prev| <= rate T
/// (in kQuickStop / kDisabled tau = 0 at once, not rate-limited: the drive brakes itself).
///
/// Configuration: SafetyConfig (exo/controller/safety/supervisor_config.hpp).

#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <stdexcept>
#include <string_view>

#include "exo/controller/safety/fault_log.hpp"
#include "exo/controller/safety/supervisor_config.hpp"
#include "exo/controller/signals/signal_chain.hpp"
#include "exo/controller/vocabulary.hpp"
#include "exo/model/dynamics.hpp"
#include "exo/model/model.hpp"
#include "exo/support/config_error.hpp"

namespace exo::controller {

/// A bus's fault-confinement state as the supervisor judges it: the same four states as the
/// channel's hil::BusState, which the runtime maps onto these one to one (ToBusCondition()), so
/// that the supervisor needs nothing of the wire.
enum class BusCondition : std::uint8_t { kErrorActive, kErrorWarning, kErrorPassive, kBusOff };

/// What arrived from one drive this cycle.
struct DriveFeedback {
  bool tpdo1_fresh = false;      ///< statusword + position + torque arrived this cycle
  bool tpdo2_fresh = true;       ///< velocity actual arrived (only supervised with kDrive)
  std::uint16_t statusword = 0;  ///< last 0x6041 received
  bool heartbeat_lost = false;   ///< the heartbeat consumer reports the node lost
};

/// One EMCY received this cycle.
struct EmcyEvent {
  std::uint8_t node = 0;            ///< CANopen node id
  std::uint16_t code = 0;           ///< error code 0x603F (0 = error reset, ignored)
  std::uint8_t error_register = 0;  ///< 0x1001
};

/// Everything the supervisor is given in one cycle. Spans are only read during Step().
struct SafetyInput {
  JointVector q = JointVector::Zero();            ///< measured positions [rad]
  JointVector qd = JointVector::Zero();           ///< measured velocities (filtered) [rad/s]
  JointVector tau_cmd = JointVector::Zero();      ///< the law's command [N m]
  JointVector tau_gravity = JointVector::Zero();  ///< the law's gravity term g(q) [N m]
  std::array<DriveFeedback, kJoints> drives{};
  std::array<SensorSample, kCuffs> sensors{};  ///< raw readings (untared) and freshness
  std::span<const EmcyEvent> emcy{};           ///< EMCY frames received this cycle
  std::span<const BusCondition> buses{};       ///< state of every bus
  bool supervise_drive_velocity = false;       ///< TPDO2 misses count (velocity_source drive)
};

/// What the supervisor decided this cycle.
struct SafetyOutput {
  JointVector tau = JointVector::Zero();  ///< torque to send [N m]; always finite
  std::array<DriveCommand, kJoints> drive_command{};
  SupervisorState state = SupervisorState::kDisabled;
  FaultKind cause = FaultKind::kNone;  ///< the fault that latched the current state
  int faults_logged = 0;               ///< records pushed this cycle
};

/// Counters (monotonic since construction; Reset() keeps them).
struct SafetyStats {
  std::uint64_t cycles = 0;
  std::uint64_t torque_clamped = 0;  ///< joint-cycles the torque limit clipped
  std::uint64_t rate_limited = 0;    ///< joint-cycles the rate limit clipped
  std::uint64_t wall_active = 0;     ///< joint-cycles inside a wall
  std::uint64_t non_finite_out = 0;  ///< joint-cycles a non-finite torque was replaced by 0
  std::uint64_t emcy_ignored = 0;    ///< EMCY error resets (code 0) seen
  std::array<std::uint64_t, kJoints> drive_missed{};  ///< cycles without TPDO1
  std::array<std::uint64_t, kCuffs> sensor_missed{};  ///< cycles without a reading
};

/// The supervisor. Construct (validates, may throw); it starts kDisabled. Reset() arms it
/// (kRunning) once the drives are enabled; Step() once per cycle. Step(), Reset(),
/// RequestShutdown() are noexcept and allocate nothing.
class SafetySupervisor {
 public:
  /// @param period_s cycle period T [s], > 0
  /// @throws SafetyConfigError as ValidateSafetyConfig(), ValidateSafetyLimits(), or a bad period
  SafetySupervisor(const SafetyConfig& config, const SafetyLimits& limits, double period_s);

  /// One cycle: detect, latch, decide. Returns the state (also in `out.state`).
  SupervisorState Step(const SafetyInput& in, SafetyOutput& out) noexcept;

  /// Explicit reset: back to kRunning, miss/stuck counters and the latched cause cleared, the
  /// previous torque (rate-limit origin) set to `tau_now` (what the drives apply now, normally
  /// zero). A condition still present trips again at the next Step() (and is logged again).
  void Reset(const JointVector& tau_now = JointVector::Zero()) noexcept;
  /// Latches kQuickStop (cause kShutdownRequest) at the next Step(); kDisabled after
  /// quick_stop_cycles as for any quick stop.
  void RequestShutdown() noexcept { now_.shutdown_requested = true; }

  [[nodiscard]] SupervisorState state() const noexcept { return now_.state; }
  [[nodiscard]] FaultKind cause() const noexcept { return now_.cause; }
  [[nodiscard]] const FaultLog& log() const noexcept { return log_; }
  /// The runtime drains the log with log().Pop() through this.
  [[nodiscard]] FaultLog& log() noexcept { return log_; }
  [[nodiscard]] const SafetyStats& stats() const noexcept { return stats_; }
  [[nodiscard]] const SafetyConfig& config() const noexcept { return fixed_.config; }
  [[nodiscard]] const SafetyLimits& limits() const noexcept { return fixed_.limits; }
  /// Effective per-joint torque limit [N m] and per-cycle rate step [N m].
  [[nodiscard]] const JointVector& torque_limit() const noexcept { return fixed_.torque_limit; }
  [[nodiscard]] double rate_step_nm() const noexcept { return fixed_.rate_step; }
  [[nodiscard]] const JointVector& velocity_limit() const noexcept { return fixed_.velocity_limit; }
  /// Wall positions [rad]: lower + margin, upper - margin.
  [[nodiscard]] const JointVector& wall_lower() const noexcept { return fixed_.wall_lo; }
  [[nodiscard]] const JointVector& wall_upper() const noexcept { return fixed_.wall_hi; }

 private:
  void Raise(FaultKind kind, FaultSource source, int index, int axis, double value) noexcept;
  void Condition(bool active, FaultKind kind, FaultSource source, int index, int axis,
                 double value) noexcept;
  void Detect(const SafetyInput& in) noexcept;
  void ComputeTorque(const SafetyInput& in, SafetyOutput& out) noexcept;

  static constexpr int kMaxIndex = 128;  ///< node ids 0..127 for edge tracking

  /// Fixed at construction: the configuration and the limits derived from it.
  struct Fixed {
    SafetyConfig config;
    SafetyLimits limits;
    double period_s = 0.0;  ///< cycle period [s]
    /// Effective torque limit [N m] (the smaller of the joint's and the configuration's), speed
    /// limit [rad/s], soft walls [rad].
    JointVector torque_limit, velocity_limit, wall_lo, wall_hi;
    double rate_step = 0.0;  ///< largest torque change per cycle [N m]
  };
  /// What changes from cycle to cycle (Reset() starts it over).
  struct CycleState {
    SupervisorState state = SupervisorState::kDisabled;
    FaultKind cause = FaultKind::kNone;
    SupervisorState requested = SupervisorState::kRunning;  ///< this cycle's worst
    FaultKind requested_cause = FaultKind::kNone;
    bool shutdown_requested = false;
    bool any_active = false;
    int faults_this_cycle = 0;
    std::uint64_t cycle = 0;
    int quick_stop_elapsed = 0;
    int hold_velocity_elapsed = 0;
    JointVector tau_prev = JointVector::Zero();  ///< last output torque [N m]
    std::array<int, kJoints> drive_misses{};
    std::array<int, kJoints> velocity_misses{};
    std::array<int, kCuffs> sensor_misses{};
    std::array<int, kCuffs> identical{};     ///< consecutive fresh bit-identical readings
    std::array<int, kCuffs> since_change{};  ///< cycles since the reading last changed
    std::array<Wrench, kCuffs> last_reading{};
    std::array<bool, kCuffs> have_reading{};
    /// Edge detection: was (kind, index) active in the previous cycle.
    std::array<std::array<bool, kMaxIndex>, kFaultKinds> was_active{};
    std::array<std::array<bool, kMaxIndex>, kFaultKinds> active{};
  };

  static Fixed MakeFixed(const SafetyConfig& config, const SafetyLimits& limits, double period_s);

  const Fixed fixed_;
  CycleState now_;

  FaultLog log_;
  SafetyStats stats_;
};

}  // namespace exo::controller
