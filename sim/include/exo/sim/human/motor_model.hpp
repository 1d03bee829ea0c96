#pragma once
/// @file
/// The human motor model: the joint torques [N m] with which the simulated person tracks a task.
///
///   tau_h = sat( s_ff (M(q) qdd_ref + h(q, qd) + g(q)) + Kp (q_ref - q) + Kd (qd_ref - qd) )
///
/// The bracket is the person's internal model of their own arm (feed-forward; s_ff < 1 makes it
/// imperfect), Kp and Kd are the finite joint stiffness and viscosity of a moving human arm, and
/// sat() clips each joint at its maximum voluntary torque. With an exoskeleton attached, any
/// resistance the internal model does not know about is taken up only by Kp and Kd, so it shows
/// up as tracking deviation (about tau_resist / Kp at low speed) and as strap force, as it does
/// for a person. Human effort (integral of tau^2 and |tau|) is the fatigue proxy.
///
/// Parameters (const) apart from state; Compute() is noexcept and does not allocate.

#include <Eigen/Core>
#include <cstdint>
#include <memory>

#include "exo/sim/human/task.hpp"

namespace exo::sim::human {

/// Constant parameters of the motor model, joint vectors in chain order.
struct MotorParameters {
  Vector9 stiffness = Vector9::Zero();   ///< Kp [N m/rad]
  Vector9 damping = Vector9::Zero();     ///< Kd [N m s/rad]
  Vector9 max_torque = Vector9::Zero();  ///< saturation |tau| <= max_torque [N m]
  double feedforward_scale = 1.0;        ///< s_ff, 1 = exact internal model [-]
};

/// Defaults: stiffness and viscosity of the moving arm (docs/scenarios.md gives the sources),
/// max torque = the arm model's URDF effort limits (config/subjects.yaml `max_torque`).
MotorParameters DefaultMotorParameters(const Model9& model);

/// Running human-effort integrals (the fatigue proxy).
struct HumanEffort {
  double squared_torque = 0.0;   ///< sum over joints of integral tau^2 dt [N^2 m^2 s]
  double absolute_torque = 0.0;  ///< sum over joints of integral |tau| dt [N m s]
  double peak_torque = 0.0;      ///< largest |tau| of any joint [N m]
  double time = 0.0;             ///< integrated time [s]
  /// Adds one step of length dt [s] with torques tau [N m] (rectangle rule).
  void Add(const Vector9& tau, double dt) noexcept;
};

/// Counters of HumanMotorModel::Compute().
struct MotorStats {
  std::uint64_t calls = 0;
  std::uint64_t saturated = 0;   ///< calls in which at least one joint was clipped
  std::uint64_t bad_inputs = 0;  ///< calls with a non-finite state (torque set to zero)
};

/// The motor model of one subject's arm.
class HumanMotorModel {
 public:
  /// @throws std::runtime_error when a gain or limit is negative or not finite
  HumanMotorModel(std::shared_ptr<const Model9> model, const MotorParameters& parameters);

  /// Joint torques [N m] for measured q [rad], qd [rad/s] and the task's reference `ref`.
  /// A non-finite q or qd gives zero torque and counts in stats().bad_inputs.
  const Vector9& Compute(const Vector9& q, const Vector9& qd, const TaskSample& ref) noexcept;

  /// Samples `task` at t [s] and computes the torques for it (the sample stays in reference()).
  const Vector9& Compute(const Vector9& q, const Vector9& qd, Task& task, double t) noexcept;

  [[nodiscard]] const MotorParameters& parameters() const noexcept { return parameters_; }
  [[nodiscard]] const Vector9& torque() const noexcept { return tau_; }  ///< last output
  [[nodiscard]] const TaskSample& reference() const noexcept { return sample_; }
  [[nodiscard]] const MotorStats& stats() const noexcept { return stats_; }
  /// Restores the counters (a saved simulator state).
  void SetStats(const MotorStats& stats) noexcept { stats_ = stats; }

 private:
  std::shared_ptr<const Model9> model_;
  MotorParameters parameters_;
  exo::model::Data<9> data_;
  TaskSample sample_;
  Vector9 tau_ = Vector9::Zero();
  MotorStats stats_;
};

}  // namespace exo::sim::human
