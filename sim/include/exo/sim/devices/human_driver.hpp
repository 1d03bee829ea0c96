#pragma once
/// @file
/// The simulated person: a human::HumanMotorModel tracking a human::Task, plugged into the
/// SimWorld through its ArmTorqueSource hook (called every physics sub-step); the motor model's
/// noise (if its parameters have any) is evaluated at the sub-step's simulated time.
///
/// Reference timeline (simulated time t [s] from the first physics step):
///   0 <= t < hold_s              hold the donning pose (the pose the arm starts in, normally
///                                the zero pose in which the straps were put on), at rest;
///   hold_s <= t < hold_s + lead  minimum-jerk move (10 s^3 - 15 s^4 + 6 s^5, zero velocity and
///                                acceleration at both ends) from the donning pose to the
///                                task's pose at its time 0; in a hand task the hand target
///                                of this move (the hand point of the joint reference, its
///                                velocity J qd_ref) with the hand weight ramped in by the
///                                same profile, 0 -> 1, so the person's hand intent has no
///                                step where the task begins;
///   after that                   the task, at task time t - hold_s - lead_in_s (the task holds
///                                its final reference once its duration is over).
/// So the arm never has to jump to where the task starts, and the exoskeleton, strapped to it,
/// is taken along smoothly. TaskTime() < 0 during hold and lead-in.
///
/// Joint order: the motor model works in the arm model's chain order (Model9::joint_name); the
/// hook's torques are in the Bullet arm's order (UrdfMultiBody::joint_name); the driver maps by
/// name once at construction. Construction is configuration (throws); ComputeArmTorques() and
/// ReferenceAt() are noexcept and allocate nothing.

#include <array>
#include <memory>
#include <span>
#include <string_view>

#include "exo/sim/human/motor_model.hpp"
#include "exo/sim/human/task.hpp"
#include "exo/sim/sim_world.hpp"

namespace exo::sim::devices {

/// Timeline parameters (see the file comment).
struct HumanTimeline {
  double hold_s = 0.5;     ///< rest in the donning pose [s], >= 0
  double lead_in_s = 1.0;  ///< move to the task's start pose [s], >= 0
};

/// What the simulated person carries from one sub-step to the next (part of SimState): the
/// effort integrals and the counters. The reference itself is a function of simulated time.
struct HumanState {
  human::HumanEffort effort;
  human::MotorStats motor;
  human::TaskStats task;
};

/// See the file comment. Not copyable (the world holds a pointer to it).
class HumanArmDriver final : public ArmTorqueSource {
 public:
  /// @param world      a world with an arm; the joint maps are built from world.arm()
  /// @param model      the subject's arm model (the same URDF as world.arm())
  /// @param task       the task (takes IK workspace; see human::Task)
  /// @param motor      motor-model parameters (human::DefaultMotorParameters)
  /// @param timeline   hold and lead-in
  /// @throws std::runtime_error when the world has no arm, a joint of the model is missing
  ///         from it, or the timeline is negative
  HumanArmDriver(const SimWorld& world, std::shared_ptr<const human::Model9> model,
                 human::Task task, const human::MotorParameters& motor,
                 const HumanTimeline& timeline);

  void ComputeArmTorques(const SimWorld& world, double time_s, double dt_s,
                         std::span<double> tau_nm) noexcept override;

  /// The reference at simulated time `time_s` (see the file comment).
  void ReferenceAt(double time_s, human::TaskSample& out) noexcept;
  /// Task time at simulated time `time_s` [s] (negative during hold and lead-in).
  [[nodiscard]] double TaskTime(double time_s) const noexcept {
    return time_s - timeline_.hold_s - timeline_.lead_in_s;
  }
  /// True once the task's duration has passed at `time_s`.
  [[nodiscard]] bool Finished(double time_s) const noexcept {
    return TaskTime(time_s) >= task_.duration();
  }

  /// Reads the arm's joint positions and velocities in model order.
  void ReadArm(const SimWorld& world, human::Vector9& q, human::Vector9& qd) const noexcept;

  [[nodiscard]] const human::Task& task() const noexcept { return task_; }
  [[nodiscard]] const human::HumanMotorModel& motor() const noexcept { return motor_; }
  [[nodiscard]] const human::HumanEffort& effort() const noexcept { return effort_; }
  /// The person's state (SimState).
  [[nodiscard]] HumanState State() const noexcept {
    return {effort_, motor_.stats(), task_.stats()};
  }
  /// Restores a State().
  void SetState(const HumanState& state) noexcept {
    effort_ = state.effort;
    motor_.SetStats(state.motor);
    task_.SetStats(state.task);
  }
  [[nodiscard]] const human::Model9& model() const noexcept { return *model_; }
  /// Bullet arm joint index of model joint i.
  [[nodiscard]] int ArmJoint(int i) const noexcept {
    return arm_joint_[static_cast<std::size_t>(i)];
  }

 private:
  std::shared_ptr<const human::Model9> model_;
  human::Task task_;
  human::HumanMotorModel motor_;
  HumanTimeline timeline_;
  human::Vector9 donning_q_ = human::Vector9::Zero();
  human::TaskSample start_;  // the task at its time 0
  int hand_frame_ = -1;      // `hand_end` in model_ (hand tasks), else -1
  // Workspace of the lead-in's hand target, on the heap (a Data<9> is large; the drivers of a
  // test live on its stack), allocated once at construction.
  std::unique_ptr<exo::model::Data<9>> data_ = std::make_unique<exo::model::Data<9>>();
  Eigen::Matrix<double, 6, 9> jacobian_ = Eigen::Matrix<double, 6, 9>::Zero();
  human::TaskSample sample_;
  human::HumanEffort effort_;
  std::array<int, 9> arm_joint_{};  // model joint i -> Bullet arm joint index
  std::array<int, 9> arm_link_{};   // model joint i -> Bullet link index
};

}  // namespace exo::sim::devices
