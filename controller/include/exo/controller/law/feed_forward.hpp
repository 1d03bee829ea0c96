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
/// tau_com = s_M M(q) qdd + s_h h(q, qd) + s_g g(q) + s_f f(qd), with exo::controller's model
/// (ComputeDynamics: one kinematics pass, which also leaves the kinematics for the Jacobians).

#include "exo/controller/law/control_law.hpp"
#include "exo/controller/law/law_config.hpp"
#include "exo/model/model.hpp"

namespace exo::controller {

/// f(v) of one joint [N m] (see the file comment). NaN in -> NaN out.
double SmoothedStribeckFriction(const FrictionParameters& p, double velocity) noexcept;

/// The four parts of tau_com, each already scaled [N m].
struct FeedForwardTerms {
  JointVector inertia = JointVector::Zero();   ///< s_M M(q) qdd
  JointVector coriolis = JointVector::Zero();  ///< s_h h(q, qd)
  JointVector gravity = JointVector::Zero();   ///< s_g g(q)
  JointVector friction = JointVector::Zero();  ///< s_f f(qd)
  JointVector total = JointVector::Zero();     ///< the sum, tau_com
};

/// Const after construction.
class DynamicsFeedForward {
 public:
  DynamicsFeedForward(const model::Model<kJoints>& model, const FeedForwardConfig& config) noexcept
      : model_(&model), config_(config) {}

  /// Runs ComputeDynamics(q, qd) into `data` (without the mass matrix when s_M = 0), so data's
  /// kinematics are those of input.q afterwards, and fills `out`.
  void Compute(const ControlInput& input, model::Data<kJoints>& data,
               FeedForwardTerms& out) const noexcept;

  [[nodiscard]] const FeedForwardConfig& config() const noexcept { return config_; }

 private:
  const model::Model<kJoints>* model_;
  FeedForwardConfig config_;
};

}  // namespace exo::controller
