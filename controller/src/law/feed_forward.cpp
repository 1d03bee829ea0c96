#include "exo/controller/law/feed_forward.hpp"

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

void DynamicsFeedForward::Compute(const ControlInput& input, model::Data<kJoints>& data,
                                  FeedForwardTerms& out) const noexcept {
  if (config_.inertia_scale != 0.0) {
    ComputeDynamics(*model_, data, input.q, input.qd);
    out.inertia.noalias() = config_.inertia_scale * (data.mass_matrix * input.qdd);
  } else {
    // Without the inertia term M(q) is not needed: kinematics and the two RNEA passes of
    // ComputeDynamics() only (the CRBA is about a third of its cost).
    ForwardKinematics(*model_, data, input.q);
    const JointVector zero = JointVector::Zero();
    model::detail::RneaPass(*model_, data, zero, zero, true, data.gravity);
    model::detail::RneaPass(*model_, data, input.qd, zero, false, data.coriolis);
    out.inertia.setZero();
  }
  out.coriolis = config_.coriolis_scale * data.coriolis;
  out.gravity = config_.gravity_scale * data.gravity;
  for (int i = 0; i < kJoints; ++i) {
    out.friction(i) =
        config_.friction_scale *
        SmoothedStribeckFriction(config_.friction[static_cast<std::size_t>(i)], input.qd(i));
  }
  out.total = out.inertia + out.coriolis + out.gravity + out.friction;
}

}  // namespace exo::controller
