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
  p.friction.static_nm = 0.03 * effort_nm;
  p.friction.coulomb_nm = 0.02 * effort_nm;
  p.friction.viscous_nm_s = 0.002 * effort_nm;
  p.friction.stribeck_velocity = 0.05;
  return p;
}

double DryFriction(const FrictionParams& p, double velocity_rad_s) noexcept {
  const double x = velocity_rad_s / p.stribeck_velocity;
  return p.coulomb_nm + (p.static_nm - p.coulomb_nm) * std::exp(-x * x);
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
  if (!(f.coulomb_nm >= 0.0) || !(f.static_nm >= f.coulomb_nm) || !std::isfinite(f.static_nm)) {
    fail("friction needs 0 <= coulomb_nm <= static_nm (finite)");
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
    command_nm_ = 0.0;
    return true;
  }
  const double limit = params_.torque_limit_nm;
  command_nm_ = std::clamp(torque_nm, -limit, limit);
  return command_nm_ != torque_nm;
}

void JointDriveModel::SetBrake(double max_torque_nm) noexcept {
  if (!(max_torque_nm > 0.0)) {  // also NaN
    brake_nm_ = 0.0;
    return;
  }
  brake_nm_ = std::min(max_torque_nm, params_.torque_limit_nm);
  command_nm_ = 0.0;
}

void JointDriveModel::BeforeSubStep(double dt) noexcept {
  const FrictionParams& f = params_.friction;
  const double v = body_->getJointVel(link_);
  const bool braking = brake_nm_ > 0.0;
  if (braking) command_nm_ = 0.0;
  double torque = command_nm_ - f.viscous_nm_s * v;
  last_dt_ = dt;
  last_dry_nm_ = f.static_nm > 0.0 ? DryFriction(f, v) : 0.0;
  // Braking, the constraint is used at every speed and with friction disabled alike.
  if (!braking && f.static_nm <= 0.0) {  // frictionless: no constraint, no dry torque
    motor_active_ = false;
    explicit_dry_nm_ = 0.0;
    anchor_rad_ = body_->getJointPos(link_);
    impulse_limit_ = 0.0;
    applied_impulse_ = 0.0;
    body_->addJointTorque(link_, torque);
    return;
  }
  const double speed = std::abs(v) / f.stribeck_velocity;
  if (!sliding_ && speed > kSlideEnter) sliding_ = true;
  if (braking || (sliding_ && speed < kSlideExit)) sliding_ = false;
  if (sliding_) {
    explicit_dry_nm_ = -std::copysign(last_dry_nm_, v);
    torque += explicit_dry_nm_;
    anchor_rad_ = body_->getJointPos(link_);
    impulse_limit_ = 0.0;
    applied_impulse_ = 0.0;
    motor_active_ = false;
    body_->addJointTorque(link_, torque);
    return;
  }
  body_->addJointTorque(link_, torque);
  explicit_dry_nm_ = 0.0;
  // Stick anchor: while the constraint held the joint (its impulse stayed inside the bound) the
  // anchor stays where the joint stuck and the target velocity pulls back any creep; once it
  // saturated (slipping, or a brake still slowing the joint), the anchor follows the joint.
  const double q = body_->getJointPos(link_);
  if (!motor_active_ || impulse_limit_ == 0.0 ||
      std::abs(applied_impulse_) >= 0.999 * impulse_limit_) {
    anchor_rad_ = q;
  }
  target_velocity_ = kAnchorGain * (anchor_rad_ - q) / dt;
  impulse_limit_ = (last_dry_nm_ + brake_nm_) * dt;  // brake_nm_ = 0 unless braking
  motor_active_ = true;
}

double JointDriveModel::dry_friction_nm() const noexcept {
  if (sliding_) return explicit_dry_nm_;
  if (last_dt_ <= 0.0 || !motor_active_ || impulse_limit_ == 0.0) return 0.0;
  const double total = applied_impulse_ / last_dt_;
  if (brake_nm_ > 0.0) return std::clamp(total, -last_dry_nm_, last_dry_nm_);  // friction first
  return total;
}

double JointDriveModel::motor_torque_nm() const noexcept {
  if (brake_nm_ <= 0.0) return command_nm_;
  if (last_dt_ <= 0.0 || !motor_active_) return 0.0;
  // The brake constraint's torque less the friction's share (friction first, up to F(v)).
  const double total = applied_impulse_ / last_dt_;
  return std::clamp(total - std::clamp(total, -last_dry_nm_, last_dry_nm_), -brake_nm_, brake_nm_);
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
