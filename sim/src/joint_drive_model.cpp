#include "exo/sim/joint_drive_model.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <utility>

namespace exo::sim {
namespace {

std::int32_t ToCounts(double value) noexcept {
  if (!std::isfinite(value)) return 0;
  const double r = std::round(value);
  constexpr double kMax = std::numeric_limits<std::int32_t>::max();
  constexpr double kMin = std::numeric_limits<std::int32_t>::min();
  return static_cast<std::int32_t>(std::clamp(r, kMin, kMax));
}

}  // namespace

JointDriveParams DefaultJointDriveParams(double effort_nm) {
  JointDriveParams p;
  p.torque_limit_nm = effort_nm;
  p.friction.stiction_nm = 0.03 * effort_nm;
  p.friction.coulomb_nm = 0.02 * effort_nm;
  p.friction.viscous_nm_s = 0.002 * effort_nm;
  p.friction.stribeck_velocity = 0.05;
  return p;
}

double DryFriction(const FrictionParams& p, double velocity_rad_s) noexcept {
  const double x = velocity_rad_s / p.stribeck_velocity;
  return p.coulomb_nm + (p.stiction_nm - p.coulomb_nm) * std::exp(-x * x);
}

JointDriveModel::JointDriveModel(btMultiBody& body, int link, const std::string& name,
                                 const JointDriveParams& params)
    : body_(&body), link_(link), params_(params) {
  const auto fail = [&](const std::string& what) {
    throw std::runtime_error("drive '" + name + "': " + what);
  };
  if (link < 0 || link >= body.getNumLinks() ||
      body.getLink(link).m_jointType != btMultibodyLink::eRevolute) {
    fail("link " + std::to_string(link) + " is not a revolute joint");
  }
  const FrictionParams& f = params.friction;
  if (!(params.torque_limit_nm > 0.0) || !std::isfinite(params.torque_limit_nm)) {
    fail("torque_limit_nm must be > 0");
  }
  if (!(f.coulomb_nm >= 0.0) || !(f.stiction_nm >= f.coulomb_nm) || !std::isfinite(f.stiction_nm)) {
    fail("friction needs 0 <= coulomb_nm <= stiction_nm (finite)");
  }
  if (!(f.viscous_nm_s >= 0.0) || !std::isfinite(f.viscous_nm_s)) fail("viscous_nm_s must be >= 0");
  if (!(f.stribeck_velocity > 0.0) || !std::isfinite(f.stribeck_velocity)) {
    fail("stribeck_velocity must be > 0");
  }
  if (params.counts_per_rev <= 0 || !(params.gear_ratio > 0.0) ||
      !std::isfinite(params.gear_ratio)) {
    fail("counts_per_rev and gear_ratio must be > 0");
  }
  rad_per_count_ =
      2.0 * std::numbers::pi / (static_cast<double>(params.counts_per_rev) * params.gear_ratio);
}

bool JointDriveModel::SetTorqueCommand(double torque_nm) noexcept {
  if (std::isnan(torque_nm)) {
    state_.command_nm = 0.0;
    return true;
  }
  const double limit = params_.torque_limit_nm;
  state_.command_nm = std::clamp(torque_nm, -limit, limit);
  return state_.command_nm != torque_nm;
}

void JointDriveModel::SetBrake(double max_torque_nm) noexcept {
  if (!(max_torque_nm > 0.0)) {  // also NaN
    state_.brake_nm = 0.0;
    return;
  }
  state_.brake_nm = std::min(max_torque_nm, params_.torque_limit_nm);
  state_.command_nm = 0.0;
}

void JointDriveModel::SetHoldingBrake(double holding_nm) noexcept {
  state_.holding_brake_nm = holding_nm > 0.0 && std::isfinite(holding_nm) ? holding_nm : 0.0;
}

void JointDriveModel::BeforeSubStep(double dt) noexcept {
  const FrictionParams& f = params_.friction;
  const double v = body_->getJointVel(link_);
  if (state_.brake_nm > 0.0) state_.command_nm = 0.0;
  const bool braking = state_.brake_nm > 0.0 || state_.holding_brake_nm > 0.0;
  double torque = state_.command_nm - f.viscous_nm_s * v;
  state_.last_dt_s = dt;
  state_.last_dry_nm = f.stiction_nm > 0.0 ? DryFriction(f, v) : 0.0;
  // Braking, the constraint is used at every speed and with friction disabled alike.
  if (!braking && f.stiction_nm <= 0.0) {  // frictionless: no constraint, no dry torque
    state_.motor_active = false;
    state_.explicit_dry_nm = 0.0;
    state_.anchor_rad = body_->getJointPos(link_);
    state_.impulse_limit = 0.0;
    state_.applied_impulse = 0.0;
    body_->addJointTorque(link_, torque);
    return;
  }
  const double speed = std::abs(v) / f.stribeck_velocity;
  if (!state_.sliding && speed > kSlideEnter) state_.sliding = true;
  if (braking || (state_.sliding && speed < kSlideExit)) state_.sliding = false;
  if (state_.sliding) {
    state_.explicit_dry_nm = -std::copysign(state_.last_dry_nm, v);
    torque += state_.explicit_dry_nm;
    state_.anchor_rad = body_->getJointPos(link_);
    state_.impulse_limit = 0.0;
    state_.applied_impulse = 0.0;
    state_.motor_active = false;
    body_->addJointTorque(link_, torque);
    return;
  }
  body_->addJointTorque(link_, torque);
  state_.explicit_dry_nm = 0.0;
  // Stick anchor: while the constraint held the joint (its impulse stayed inside the bound) the
  // anchor stays where the joint stuck and the target velocity pulls back any creep; once it
  // saturated (slipping, or a brake still slowing the joint), the anchor follows the joint.
  const double q = body_->getJointPos(link_);
  if (!state_.motor_active || state_.impulse_limit == 0.0 ||
      std::abs(state_.applied_impulse) >= 0.999 * state_.impulse_limit) {
    state_.anchor_rad = q;
  }
  state_.target_velocity = kAnchorGain * (state_.anchor_rad - q) / dt;
  state_.impulse_limit = (state_.last_dry_nm + state_.brake_nm + state_.holding_brake_nm) *
                         dt;  // both brakes 0 unless braking
  state_.motor_active = true;
}

double JointDriveModel::dry_friction_nm() const noexcept {
  if (state_.sliding) return state_.explicit_dry_nm;
  if (state_.last_dt_s <= 0.0 || !state_.motor_active || state_.impulse_limit == 0.0) return 0.0;
  const double total = state_.applied_impulse / state_.last_dt_s;
  if (state_.brake_nm > 0.0 || state_.holding_brake_nm > 0.0)
    return std::clamp(total, -state_.last_dry_nm, state_.last_dry_nm);  // friction first
  return total;
}

double JointDriveModel::motor_torque_nm() const noexcept {
  if (state_.brake_nm <= 0.0) return state_.command_nm;
  if (state_.last_dt_s <= 0.0 || !state_.motor_active) return 0.0;
  // The brake constraint's torque less the friction's share (friction first, up to F(v)).
  const double total = state_.applied_impulse / state_.last_dt_s;
  return std::clamp(total - std::clamp(total, -state_.last_dry_nm, state_.last_dry_nm),
                    -state_.brake_nm, state_.brake_nm);
}

double JointDriveModel::position_rad() const noexcept { return body_->getJointPos(link_); }
double JointDriveModel::velocity_rad_s() const noexcept { return body_->getJointVel(link_); }

std::int32_t JointDriveModel::EncoderCounts() const noexcept {
  return ToCounts(position_rad() / rad_per_count_);
}

std::int32_t JointDriveModel::EncoderVelocityCounts() const noexcept {
  return ToCounts(velocity_rad_s() / rad_per_count_);
}

}  // namespace exo::sim
