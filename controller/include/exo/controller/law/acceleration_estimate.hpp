#pragma once
/// @file
/// The joint torque the person applies through the straps, and the wrench-balance acceleration
/// estimate built on it (issue 17; docs/control-law.md "The acceleration estimate").
///
/// Person's torque on the joints [N m], dim 9:
///   tau_h = sum over UA, FA, HA of J_i(q)^T w_i,
/// J_i the 6 x 9 Jacobian of the sensor frame ft_i in its own axes (ReferenceFrame::kLocal; the
/// columns of joints distal to the sensor are zero) and w_i the tared reading [N, N m] in the
/// same frame: what the human applies to the cuff (control_law.hpp), so tau_h pushes the joints
/// the way the person pushes.
///
/// The acceleration estimate: the exoskeleton's equation of motion solved for qdd with every
/// torque that acts on it measured or modelled, no differentiation:
///   M(q) qdd_hat = tau_net = tau_applied + tau_h - h(q, qd) - g(q) - f(qd)        [N m]
/// tau_applied = the drives' torque over the coming cycle (the command the master sent last
/// cycle, latched at this SYNC; ControlInput::tau_applied), f the smoothed Stribeck model of the
/// friction (feed_forward.hpp). qdd_hat is the acceleration just after this SYNC, with the
/// model's errors: in stiction (|qd| ~ 0, f(0) = 0) the real friction holds the joint and
/// qdd_hat overstates the acceleration by M^-1 of the holding torque.
/// The inertia feed-forward s_M M qdd_hat (eq. dynamic4) needs no M^-1: it is s_M tau_net.

#include <array>

#include "exo/controller/law/control_law.hpp"
#include "exo/model/model.hpp"

namespace exo::controller {

/// tau_h = sum_i J_i^T w_i (see the file comment). Holds the sensor frame indices (const).
class StrapJointTorque {
 public:
  /// @throws std::runtime_error when the model has no ft_ua / ft_fa / ft_ha frame
  explicit StrapJointTorque(const model::Model<kJoints>& model);

  /// `data` must hold the kinematics of the current q (ForwardKinematics or ComputeDynamics).
  /// Non-finite wrenches give a non-finite tau_h (the callers decide).
  void Compute(const model::Data<kJoints>& data, const std::array<Wrench, kCuffs>& wrench,
               JointVector& tau_h) const noexcept;

 private:
  const model::Model<kJoints>* model_;
  std::array<int, kCuffs> frame_{};
};

/// tau_net = tau_applied + tau_h - h - g - f [N m] from the unscaled model terms (`coriolis` =
/// h(q, qd), `gravity` = g(q), `friction` = f(qd)).
inline JointVector NetJointTorque(const JointVector& tau_applied, const JointVector& tau_h,
                                  const JointVector& coriolis, const JointVector& gravity,
                                  const JointVector& friction) noexcept {
  return tau_applied + tau_h - coriolis - gravity - friction;
}

/// qdd_hat = M(q)^-1 tau_net [rad/s^2]: runs ComputeDynamics(q, qd) into `data` (kinematics,
/// M, h, g) and the Cholesky solve; `friction` = f(qd) [N m]. noexcept, no allocation.
const JointVector& EstimateAcceleration(const model::Model<kJoints>& model,
                                        model::Data<kJoints>& data, const JointVector& q,
                                        const JointVector& qd, const JointVector& tau_applied,
                                        const JointVector& tau_h,
                                        const JointVector& friction) noexcept;

}  // namespace exo::controller
