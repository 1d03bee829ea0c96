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

void JointDriveModel::BeforeSubStep(double dt) noexcept {
  const FrictionParams& f = params_.friction;
  const double v = body_->getJointVel(link_);
  double torque = command_nm_ - f.viscous_nm_s * v;
  last_dt_ = dt;
  if (f.static_nm <= 0.0) {  // frictionless: no constraint, no dry torque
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
  if (sliding_ && speed < kSlideExit) sliding_ = false;
  if (sliding_) {
    explicit_dry_nm_ = -std::copysign(DryFriction(f, v), v);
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
  // saturated (slipping), the anchor follows the joint.
  const double q = body_->getJointPos(link_);
  if (!motor_active_ || impulse_limit_ == 0.0 ||
      std::abs(applied_impulse_) >= 0.999 * impulse_limit_) {
    anchor_rad_ = q;
  }
  target_velocity_ = kAnchorGain * (anchor_rad_ - q) / dt;
  impulse_limit_ = DryFriction(f, v) * dt;
  motor_active_ = true;
}

double JointDriveModel::dry_friction_nm() const noexcept {
  if (sliding_) return explicit_dry_nm_;
  if (last_dt_ <= 0.0 || !motor_active_ || impulse_limit_ == 0.0) return 0.0;
  return applied_impulse_ / last_dt_;
}

namespace {

using Matrix6 = Eigen::Matrix<double, 6, 6>;
using Vector6 = Eigen::Matrix<double, 6, 1>;

/// Motion transform from the parent's link frame to link i's (both at the centre of mass):
/// [w; v]_i = X [w; v]_parent, with w_i = R w_p and v_i = R v_p - r x (R w_p), R the cached
/// parent-to-this rotation and r the parent-COM-to-this-COM vector in link i's axes.
void ParentToLink(const btMultibodyLink& link, Matrix6& x) {
  const btMatrix3x3 r(link.m_cachedRotParentToThis);
  const btVector3& t = link.m_cachedRVector;
  x.setZero();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      x(i, j) = r[i][j];
      x(i + 3, j + 3) = r[i][j];
      // -(t x r_j), column j of -[t]x R
      const btVector3 c(r[0][j], r[1][j], r[2][j]);
      x(i + 3, j) = -t.cross(c)[i];
    }
  }
}

/// Motion subspace [axis; axis x d] of a one-dof link, link frame.
Vector6 MotionAxis(const btMultibodyLink& link) {
  Vector6 s;
  const btVector3& top = link.m_axes[0].m_topVec;
  const btVector3& bottom = link.m_axes[0].m_bottomVec;
  s << top.x(), top.y(), top.z(), bottom.x(), bottom.y(), bottom.z();
  return s;
}

constexpr int kMaxLinks = 32;

}  // namespace

void MultiBodyMassMatrix(const btMultiBody& body, DofMatrix& m) noexcept {
  const int n = body.getNumDofs();
  const int links = body.getNumLinks();
  if (n > kMaxSolverDofs || links > kMaxLinks) {
    m.resize(0, 0);
    return;
  }
  m.setZero(n, n);
  // Composite spatial inertia of each link's subtree, in its link frame about its COM; the
  // parent-to-link motion transforms.
  std::array<Matrix6, kMaxLinks> composite;
  std::array<Matrix6, kMaxLinks> transform;
  for (int i = 0; i < links; ++i) {
    ParentToLink(body.getLink(i), transform[static_cast<std::size_t>(i)]);
    const btMultibodyLink& l = body.getLink(i);
    Matrix6& c = composite[static_cast<std::size_t>(i)];
    c.setZero();
    c(0, 0) = l.m_inertiaLocal.x();
    c(1, 1) = l.m_inertiaLocal.y();
    c(2, 2) = l.m_inertiaLocal.z();
    c(3, 3) = c(4, 4) = c(5, 5) = l.m_mass;
  }
  for (int i = links - 1; i >= 0; --i) {
    const int parent = body.getParent(i);
    if (parent < 0) continue;
    const Matrix6& x = transform[static_cast<std::size_t>(i)];
    const Matrix6 ix = composite[static_cast<std::size_t>(i)] * x;
    composite[static_cast<std::size_t>(parent)].noalias() += x.transpose() * ix;
  }
  for (int i = 0; i < links; ++i) {
    const btMultibodyLink& li = body.getLink(i);
    if (li.m_dofCount != 1) continue;
    const int di = li.m_dofOffset;
    Vector6 force = composite[static_cast<std::size_t>(i)] * MotionAxis(li);
    m(di, di) = MotionAxis(li).dot(force);
    int j = i;
    while (body.getParent(j) >= 0) {
      force = transform[static_cast<std::size_t>(j)].transpose() * force;  // to the parent
      j = body.getParent(j);
      const btMultibodyLink& lj = body.getLink(j);
      if (lj.m_dofCount != 1) continue;
      const double mij = MotionAxis(lj).dot(force);
      m(di, lj.m_dofOffset) = mij;
      m(lj.m_dofOffset, di) = mij;
    }
  }
}

DriveFrictionSolver::DriveFrictionSolver(btMultiBody& body, std::vector<JointDriveModel*> drives)
    : body_(&body), drives_(std::move(drives)) {
  const int n = body.getNumDofs();
  if (n > kMaxSolverDofs || body.getNumLinks() > kMaxLinks) {
    throw std::runtime_error("drive friction: the body has " + std::to_string(n) + " dofs and " +
                             std::to_string(body.getNumLinks()) + " links (at most " +
                             std::to_string(kMaxSolverDofs) + " and " + std::to_string(kMaxLinks) +
                             ")");
  }
  if (static_cast<int>(drives_.size()) > n) {
    throw std::runtime_error("drive friction: more drives than dofs");
  }
  for (const JointDriveModel* d : drives_) {
    const btMultibodyLink& l = body.getLink(d->link());
    if (l.m_dofCount != 1) throw std::runtime_error("drive friction: a drive's link has no dof");
    dof_.push_back(l.m_dofOffset);
  }
  mass_.setZero(n, n);
  llt_.compute(mass_ + DofMatrix::Identity(n, n));  // sizes the factor's storage
  columns_.setZero(n, n);
  unit_.setZero(n);
  velocity_.setZero(n);
  impulse_.setZero(n);
  delta_vee_.assign(static_cast<std::size_t>(n) + 6, 0.0);
}

void DriveFrictionSolver::Solve(double dt) noexcept {
  (void)dt;
  last_sweeps_ = 0;
  int k = 0;
  for (std::size_t i = 0; i < drives_.size(); ++i) {
    const JointDriveModel& d = *drives_[i];
    if (d.motor_active() && d.stick_impulse_limit() > 0.0) {
      active_[static_cast<std::size_t>(k++)] = static_cast<int>(i);
    }
  }
  if (k == 0) return;
  const int n = body_->getNumDofs();
  MultiBodyMassMatrix(*body_, mass_);
  llt_.compute(mass_);
  if (llt_.info() != Eigen::Success) return;  // not positive definite: leave the joints free
  // Columns of M^-1 for the constrained joints; velocities and impulses of those joints.
  double max_limit = 0.0;
  for (int s = 0; s < k; ++s) {
    const JointDriveModel& d = *drives_[static_cast<std::size_t>(active_[s])];
    unit_.setZero(n);
    unit_(dof_[static_cast<std::size_t>(active_[s])]) = 1.0;
    columns_.col(s) = llt_.solve(unit_);
    velocity_(s) = body_->getJointVel(d.link());
    impulse_(s) = 0.0;
    max_limit = std::max(max_limit, d.stick_impulse_limit());
  }
  constexpr int kMaxSweeps = 100;
  const double tolerance = 1e-12 * max_limit;
  for (int sweep = 0; sweep < kMaxSweeps; ++sweep) {
    double largest = 0.0;
    for (int s = 0; s < k; ++s) {
      const JointDriveModel& d = *drives_[static_cast<std::size_t>(active_[s])];
      const int ds = dof_[static_cast<std::size_t>(active_[s])];
      const double limit = d.stick_impulse_limit();
      const double p =
          std::clamp(impulse_(s) + (d.stick_target_velocity() - velocity_(s)) / columns_(ds, s),
                     -limit, limit);
      const double change = p - impulse_(s);
      if (change == 0.0) continue;
      impulse_(s) = p;
      for (int t = 0; t < k; ++t) {
        velocity_(t) += columns_(dof_[static_cast<std::size_t>(active_[t])], s) * change;
      }
      largest = std::max(largest, std::abs(change));
    }
    last_sweeps_ = sweep + 1;
    if (largest <= tolerance) break;
  }
  for (int i = 0; i < n; ++i) {
    double dv = 0.0;
    for (int s = 0; s < k; ++s) dv += columns_(i, s) * impulse_(s);
    delta_vee_[static_cast<std::size_t>(i) + 6] = dv;
  }
  body_->applyDeltaVeeMultiDof(delta_vee_.data(), 1.0);
  for (int s = 0; s < k; ++s) {
    drives_[static_cast<std::size_t>(active_[s])]->SetStickImpulse(impulse_(s));
  }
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
