#include "exo/controller/law/feed_forward.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "exo/model/dynamics.hpp"
#include "exo/model/kinematics.hpp"

namespace exo::controller {

double SmoothedStribeckFriction(const FrictionParameters& p, double velocity) noexcept {
  // s(v) = (2/pi) arctan(v / a): the smooth sign used for both the Coulomb term (as printed)
  // and the Stribeck term (printed with sgn(v), which would jump at v = 0).
  const double s = 2.0 / std::numbers::pi * std::atan(velocity / p.smoothing_velocity);
  const double stribeck =
      (p.stiction - p.coulomb) * std::exp(-std::fabs(velocity / p.stribeck_velocity));
  return s * (p.coulomb + stribeck) + p.viscous * velocity;
}

double BreakawayAssistance(const FrictionParameters& p, double velocity,
                           double human_torque) noexcept {
  if (!std::isfinite(velocity) || !std::isfinite(human_torque)) return 0.0;
  const double push = std::clamp(human_torque / p.breakaway_torque, -1.0, 1.0);
  const double still = std::exp(-std::fabs(velocity / p.stribeck_velocity));
  const double missing =
      std::max(0.0, p.stiction - std::fabs(SmoothedStribeckFriction(p, velocity)));
  return p.breakaway_fraction * push * still * missing;
}

void DynamicsFeedForward::Compute(const ControlInput& input, model::Data<kJoints>& data,
                                  FeedForwardTerms& out, JointVector& tau_h) const noexcept {
  Compute(input, data, out, tau_h, JointVector::Constant(config_.inertia_scale));
}

void DynamicsFeedForward::Compute(const ControlInput& input, model::Data<kJoints>& data,
                                  FeedForwardTerms& out, JointVector& tau_h,
                                  const JointVector& inertia_scale) const noexcept {
  // M(q) is not needed: s_M M qdd_hat = s_M tau_net (acceleration_estimate.hpp). Kinematics and
  // the two RNEA passes of ComputeDynamics() only (the CRBA is about a third of its cost).
  ForwardKinematics(*model_, data, input.q);
  const JointVector zero = JointVector::Zero();
  model::detail::RneaPass(*model_, data, zero, zero, true, data.gravity);
  model::detail::RneaPass(*model_, data, input.qd, zero, false, data.coriolis);
  strap_torque_.Compute(data, input.wrench, tau_h);
  JointVector friction;
  for (int i = 0; i < kJoints; ++i) {
    const FrictionParameters& p = config_.friction[static_cast<std::size_t>(i)];
    friction(i) = SmoothedStribeckFriction(p, input.qd(i));
    out.breakaway(i) = config_.friction_scale * BreakawayAssistance(p, input.qd(i), tau_h(i));
  }
  out.net = NetJointTorque(input.tau_applied, tau_h, data.coriolis, data.gravity, friction);
  // A non-finite tau_net (a NaN wrench or torque) must not reach the command through s_M:
  // the inertia part is then zero (the supervisor reports the bad input).
  if (out.net.allFinite()) {
    out.inertia = inertia_scale.cwiseProduct(out.net);
  } else {
    out.inertia.setZero();
  }
  out.coriolis = config_.coriolis_scale * data.coriolis;
  out.gravity = config_.gravity_scale * data.gravity;
  out.friction = config_.friction_scale * friction + out.breakaway;
  out.total = out.inertia + out.coriolis + out.gravity + out.friction;
}

}  // namespace exo::controller
