#pragma once
/// @file
/// Motion tasks of the simulated human (the seed paper's experiments): reference generators that
/// give, for a time t [s], the human's joint references q_ref [rad], qd_ref [rad/s] and
/// qdd_ref [rad/s^2] for the 9 joints of the generated arm (exo::model::GenerateArmUrdf,
/// chain order sc_elevation .. wrist_deviation), and for target-oriented tasks the Cartesian
/// reference of the hand point (frame `hand_end`, MET3 head) in the arm's base frame (thorax at
/// the right SC joint: x anterior, y left, z up) [m, m/s, m/s^2].
///
/// Joint-oriented tasks (pendulums): q_j(t) = c_j - a_j cos(w t) for the moving joints, the
/// others at the task's posture; |a_j| w = peak speed exactly, the motion starts at rest at one
/// end. Target-oriented tasks: an analytic Cartesian path (C1 speed profile, C2 position) turned
/// into joint references by damped-least-squares inverse kinematics with a posture term
/// (ArmIk), qd_ref and qdd_ref by central differences of the IK solution (h = 1 ms).
///
/// Construction is configuration (throws std::runtime_error naming the label); Sample() is
/// noexcept, allocates nothing and depends only on t (the IK starts from the posture each call).

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "exo/model/model.hpp"
#include "exo/sim/human/arm_ik.hpp"

namespace exo::sim::human {

/// What the human does.
enum class TaskKind : std::uint8_t {
  kElbowFlexion,       ///< elbow flexion/extension pendulum
  kShoulderFlexion,    ///< shoulder flexion/extension pendulum
  kShoulderRotation,   ///< shoulder internal/external rotation pendulum (elbow at 90 deg)
  kShoulderAbduction,  ///< shoulder abduction/adduction pendulum
  kArmLift,            ///< compound: elbow flexion with shoulder flexion, in phase
  kArmOutwardSwing,    ///< compound: shoulder external rotation with abduction, in phase
  kSliderTrack,        ///< hand moves a slider along a rounded square track
  kTraceCircle,        ///< hand traces a circle on a table (one trace)
  kTraceSquare,        ///< hand traces a square on a table, stopping at the corners
  kPunch,              ///< fast punches forward from a guard position
  kFastCircle,         ///< fast circles in the air
};

/// Scenario-file name of a kind ("elbow_flexion", "slider_track", ...).
std::string_view TaskKindName(TaskKind kind) noexcept;
/// The kind named `name`, or nullopt.
std::optional<TaskKind> ParseTaskKind(std::string_view name) noexcept;
/// All names, comma separated (for error messages).
std::string TaskKindNames();
/// True for the pendulum tasks (joint-oriented), false for the hand tasks.
bool IsJointTask(TaskKind kind) noexcept;

/// Plane of a planar hand path, spanned by (u, v) in the arm's base frame.
enum class PathPlane : std::uint8_t {
  kFrontal,     ///< u = to the subject's right (-y), v = up (z): a board in front
  kSagittal,    ///< u = forward (x), v = up (z)
  kHorizontal,  ///< u = forward (x), v = left (y): a table
};

/// One moving joint of a pendulum task.
struct PendulumJoint {
  int joint = 0;           ///< joint index in [0, 9)
  double center = 0.0;     ///< c_j [rad]
  double amplitude = 0.0;  ///< a_j [rad]; the sign sets the phase (q starts at c_j - a_j)
};

/// Everything that defines a task (units SI; defaults per kind from DefaultTaskParameters()).
struct TaskParameters {
  TaskKind kind = TaskKind::kElbowFlexion;
  double duration = 10.0;             ///< [s]
  Vector9 posture = Vector9::Zero();  ///< resting joints / IK posture [rad]

  // Pendulums.
  double peak_speed = 1.0;  ///< peak angular speed of every moving joint [rad/s], 0.5 .. 3.5
  int num_joints = 1;       ///< moving joints (1 or 2)
  std::array<PendulumJoint, 2> pendulum{};  ///< first num_joints entries used

  // Hand paths.
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  ///< path centre / punch guard [m]
  PathPlane plane = PathPlane::kFrontal;
  double side = 0.4;           ///< square side or circle diameter [m]
  double corner_radius = 0.1;  ///< rounded-square corner radius [m] (circle: side / 2)
  double laps = 1.0;           ///< number of laps in `duration` (constant-speed part)
  double ramp = 1.0;           ///< speed ramp-in and ramp-out time [s]
  double pause = 0.3;          ///< trace_square: rest at each corner [s]
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();  ///< punch direction (normalised)
  double distance = 0.3;                                 ///< punch reach [m]
  double strike = 0.2;                                   ///< punch out time [s]
  double hold = 0.1;                                     ///< punch hold at full reach [s]
  double retract = 0.4;                                  ///< punch return time [s]
  double rest = 0.5;                                     ///< rest in guard before each punch [s]
};

/// Defaults of `kind` (posture, amplitudes, path geometry; see docs/scenarios.md).
TaskParameters DefaultTaskParameters(TaskKind kind);

/// Period of a pendulum task, 2 pi |a| / peak_speed [s].
double PendulumPeriod(const TaskParameters& parameters) noexcept;

/// Length of the closed path of a slider/circle task [m] (rounded square: 4 (side - 2 r) +
/// 2 pi r).
double ClosedPathLength(const TaskParameters& parameters) noexcept;

/// Constant path speed of a slider/circle task after the ramp: laps * length /
/// (duration - ramp) [m/s].
double ClosedPathSpeed(const TaskParameters& parameters) noexcept;

/// One sample of a task.
struct TaskSample {
  Vector9 q = Vector9::Zero();                  ///< joint reference [rad]
  Vector9 qd = Vector9::Zero();                 ///< [rad/s]
  Vector9 qdd = Vector9::Zero();                ///< [rad/s^2]
  bool has_target = false;                      ///< true for hand tasks: the fields below are valid
  Eigen::Vector3d p = Eigen::Vector3d::Zero();  ///< hand reference [m]
  Eigen::Vector3d pd = Eigen::Vector3d::Zero();   ///< [m/s]
  Eigen::Vector3d pdd = Eigen::Vector3d::Zero();  ///< [m/s^2]
  double ik_residual = 0.0;                       ///< worst IK position residual of this sample [m]
  /// Weight of the hand target in the motor model's hand impedance, in [0, 1]: 1 in a hand
  /// task; the driver's lead-in ramps it in (devices::HumanArmDriver), so the intent in task
  /// space starts without a step.
  double hand_weight = 1.0;
};

/// Counters of Task::Sample().
struct TaskStats {
  std::uint64_t samples = 0;
  std::uint64_t ik_failures = 0;  ///< samples whose IK did not converge (reference still given)
};

/// A task on one subject's arm. Not copyable across threads (owns IK workspace).
class Task {
 public:
  /// IK central-difference step for qd_ref / qdd_ref [s].
  static constexpr double kDifferenceStep = 1e-3;

  /// @param[in] parameters  the task (checked: peak speed 0.5 .. 3.5 rad/s, pendulum range and
  ///                        IK solutions within the joint limits, hand path reachable)
  /// @param[in] model       the subject's arm (9 joints, frame `hand_end`)
  /// @param[in] label       for error messages (scenario file and name)
  /// @throws std::runtime_error naming `label` and what is wrong
  Task(const TaskParameters& parameters, std::shared_ptr<const Model9> model,
       std::string_view label);

  /// References at time t [s] (clamped to [0, duration]).
  void Sample(double t, TaskSample& out) noexcept;

  /// Cartesian hand reference at t (hand tasks; zero for pendulums), analytic.
  void SampleCartesian(double t, Eigen::Vector3d& p, Eigen::Vector3d& pd,
                       Eigen::Vector3d& pdd) const noexcept;

  [[nodiscard]] const TaskParameters& parameters() const noexcept { return parameters_; }
  [[nodiscard]] const Model9& model() const noexcept { return *model_; }
  [[nodiscard]] double duration() const noexcept { return parameters_.duration; }
  [[nodiscard]] int hand_frame() const noexcept { return ik_.frame(); }
  [[nodiscard]] const TaskStats& stats() const noexcept { return stats_; }
  /// Restores the counters (a saved simulator state).
  void SetStats(const TaskStats& stats) noexcept { stats_ = stats; }

 private:
  bool SolveAt(double t, const Vector9& seed, Vector9& q, double& residual) noexcept;

  TaskParameters parameters_;
  std::shared_ptr<const Model9> model_;
  ArmIk ik_;
  TaskStats stats_;
};

}  // namespace exo::sim::human
