#pragma once
/// @file
/// Dynamics feed-forward (the paper's tau_com) with the smoothed Stribeck friction model.
///
/// Friction of one joint at speed v [rad/s] (the paper's equation, with its sgn(v) smoothed):
///   f(v) = (2 f_c / pi) arctan(v / a) + (f_s - f_c) exp(-|v / v_s|) s(v) + b v,
///   s(v) = (2 / pi) arctan(v / a).
/// As printed the Stribeck term carries sgn(v), which still jumps by 2 (f_s - f_c) at v = 0,
/// although the paper introduces the function precisely "to transition these sudden changes":
/// the same arctan smoothing as the Coulomb term replaces it, so f is smooth (C-infinity) and
/// f(0) = 0; for |v| >> a it equals the printed formula (s(v) -> sgn(v)). The viscous term
/// b v is added (the paper's model names viscous friction in the text but prints no term).
///
/// Breakaway assistance (issue 17; docs/control-law.md "Stiction"): f is zero at v = 0, where
/// the drives' static friction (up to f_s) holds the joint, so a person must overcome all of
/// f_s alone to start a motion. In the direction the person pushes, the missing part of the
/// static friction is added while the joint is (nearly) still:
///   b(v, tau_h) = beta sat(tau_h / tau_on) exp(-|v / v_s|) max(0, f_s - |f(v)|),
/// sat(x) = clamp(x, -1, 1), tau_h the person's torque on the joint (StrapJointTorque). It is
/// zero when the person pushes nothing, at most beta f_s, gone once the joint moves beyond a few
/// v_s, and f + b stays below f_s near v = 0 for beta <= 1 (never more than static friction).
///
/// tau_com = s_M tau_net + s_h h(q, qd) + s_g g(q) + s_f (f(qd) + b(qd, tau_h)), eq. dynamic4
/// with M qdd_hat = tau_net, the wrench-balance estimate (acceleration_estimate.hpp), and
/// exo::controller's model (one kinematics pass, which also leaves the kinematics for the
/// Jacobians).

#include "exo/controller/law/acceleration_estimate.hpp"
#include "exo/controller/law/control_law.hpp"
#include "exo/controller/law/law_config.hpp"
#include "exo/model/model.hpp"

namespace exo::controller {

/// f(v) of one joint [N m] (see the file comment). NaN in -> NaN out.
double SmoothedStribeckFriction(const FrictionParameters& p, double velocity) noexcept;

/// b(v, tau_h) of one joint [N m] (see the file comment). Non-finite input gives 0.
double BreakawayAssistance(const FrictionParameters& p, double velocity,
                           double human_torque) noexcept;

/// The parts of tau_com, each already scaled [N m].
struct FeedForwardTerms {
  JointVector inertia = JointVector::Zero();    ///< s_M M(q) qdd_hat = s_M tau_net
  JointVector coriolis = JointVector::Zero();   ///< s_h h(q, qd)
  JointVector gravity = JointVector::Zero();    ///< s_g g(q)
  JointVector friction = JointVector::Zero();   ///< s_f (f(qd) + b), the breakaway included
  JointVector breakaway = JointVector::Zero();  ///< s_f b(qd, tau_h), the breakaway part
  /// tau_net = tau_applied + tau_h - h - g - f (unscaled; M qdd_hat) [N m]
  JointVector net = JointVector::Zero();
  JointVector total = JointVector::Zero();  ///< tau_com = inertia + coriolis + gravity + friction
};

/// Const after construction.
class DynamicsFeedForward {
 public:
  /// @throws std::runtime_error when the model has no ft_ua / ft_fa / ft_ha frame
  DynamicsFeedForward(const model::Model<kJoints>& model, const FeedForwardConfig& config)
      : model_(&model), config_(config), strap_torque_(model) {}

  /// Runs the kinematics and the two RNEA passes (h, g; no mass matrix: s_M M qdd_hat =
  /// s_M tau_net) into `data`, so data's kinematics are those of input.q afterwards, then the
  /// person's torque tau_h (StrapJointTorque, from input.wrench) and fills `out`.
  /// `inertia_scale` replaces the configuration's s_M (VMC passes its own per-joint rho).
  void Compute(const ControlInput& input, model::Data<kJoints>& data, FeedForwardTerms& out,
               JointVector& tau_h) const noexcept;
  void Compute(const ControlInput& input, model::Data<kJoints>& data, FeedForwardTerms& out,
               JointVector& tau_h, const JointVector& inertia_scale) const noexcept;

  [[nodiscard]] const FeedForwardConfig& config() const noexcept { return config_; }

 private:
  const model::Model<kJoints>* model_;
  FeedForwardConfig config_;
  StrapJointTorque strap_torque_;
};

}  // namespace exo::controller
