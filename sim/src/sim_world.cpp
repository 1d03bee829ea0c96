#include "exo/sim/sim_world.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace exo::sim {

CollisionFreeMultiBodyWorld::CollisionFreeMultiBodyWorld(btDispatcher* dispatcher,
                                                         btBroadphaseInterface* broadphase,
                                                         btMultiBodyConstraintSolver* solver,
                                                         btCollisionConfiguration* configuration)
    : btMultiBodyDynamicsWorld(dispatcher, broadphase, solver, configuration), solver_(solver) {}

void CollisionFreeMultiBodyWorld::predictUnconstraintMotion(btScalar time_step) {
  // Rigid bodies only (there are none); the multibodies' predicted transforms serve colliders.
  // NOLINTNEXTLINE(bugprone-parent-virtual-call): skips btMultiBodyDynamicsWorld's on purpose.
  btDiscreteDynamicsWorld::predictUnconstraintMotion(time_step);
}

void CollisionFreeMultiBodyWorld::solveConstraints(btContactSolverInfo& info) {
  // btMultiBodyDynamicsWorld::solveExternalForces without its forward kinematics and island
  // bookkeeping: the articulated-body pass of every body. Gravity was added by applyGravity()
  // and the applied forces are cleared by clearForces() after the step (Bullet's
  // BT_USE_VIRTUAL_CLEARFORCES_AND_GRAVITY, set in btMultiBodyDynamicsWorld.h).
  clearMultiBodyConstraintForces();
  for (int b = 0; b < m_multiBodies.size(); ++b) {
    btMultiBody* body = m_multiBodies[b];
    m_scratch_r.resize(body->getNumLinks() + 1);
    m_scratch_v.resize(body->getNumLinks() + 1);
    m_scratch_m.resize(body->getNumLinks() + 1);
    body->computeAccelerationsArticulatedBodyAlgorithmMultiDof(
        info.m_timeStep, m_scratch_r, m_scratch_v, m_scratch_m, /*isConstraintPass=*/false,
        info.m_jointFeedbackInWorldSpace, info.m_jointFeedbackInJointFrame);
    body->setCompanionId(-1);  // the solver's index of the body's velocities, set per solve
  }
  if (hook_ != nullptr) hook_(hook_context_, info.m_timeStep);
  // btMultiBodyDynamicsWorld::solveInternalConstraints with one group for all constraints (the
  // stock world passes each island's, found through the colliders); nothing to do without any.
  const int n = m_multiBodyConstraints.size();
  if (n > 0) {
    solver_->solveMultiBodyGroup(nullptr, 0, nullptr, 0, nullptr, 0, &m_multiBodyConstraints[0], n,
                                 info, m_debugDrawer, m_dispatcher1);
    m_constraintSolver->allSolved(info, m_debugDrawer);
  }
  for (int b = 0; b < m_multiBodies.size(); ++b) {
    btMultiBody* body = m_multiBodies[b];
    if (body->internalNeedsJointFeedback()) {
      body->computeAccelerationsArticulatedBodyAlgorithmMultiDof(
          info.m_timeStep, m_scratch_r, m_scratch_v, m_scratch_m, /*isConstraintPass=*/true,
          info.m_jointFeedbackInWorldSpace, info.m_jointFeedbackInJointFrame);
    }
    body->processDeltaVeeMultiDof2();
  }
}

void CollisionFreeMultiBodyWorld::integrateTransforms(btScalar time_step) {
  // Rigid bodies only; btMultiBodyDynamicsWorld's would also move the colliders (skipped).
  // NOLINTNEXTLINE(bugprone-parent-virtual-call): skips btMultiBodyDynamicsWorld's on purpose.
  btDiscreteDynamicsWorld::integrateTransforms(time_step);
  // btMultiBodyDynamicsWorld::integrateMultiBodyTransforms without the collider transforms.
  for (int b = 0; b < m_multiBodies.size(); ++b) {
    btMultiBody* body = m_multiBodies[b];
    body->addSplitV();
    body->stepPositionsMultiDof(time_step);
    body->substractSplitV();
  }
}

SimWorld::SimWorld(const urdf::ModelInterface& exo_urdf, const urdf::ModelInterface* arm_urdf,
                   const SceneParams& params)
    : params_(params) {
  const WorldParams& w = params_.world;
  if (!(w.sub_step_s > 0.0 && w.sub_step_s <= 0.01)) {
    throw std::runtime_error("world.sub_step_s = " + std::to_string(w.sub_step_s) +
                             " (expected a step in (0, 0.01] s)");
  }
  if (w.solver_iterations < 1) {
    throw std::runtime_error("world.solver_iterations must be >= 1");
  }
  params_.engagement.Validate();
  straps_seated_ = params_.engagement.attach_s == 0.0 && params_.engagement.engage_s == 0.0;
  configuration_ = std::make_unique<btDefaultCollisionConfiguration>();
  dispatcher_ = std::make_unique<btCollisionDispatcher>(configuration_.get());
  broadphase_ = std::make_unique<btDbvtBroadphase>();
  solver_ = std::make_unique<btMultiBodyConstraintSolver>();
  world_ = std::make_unique<CollisionFreeMultiBodyWorld>(dispatcher_.get(), broadphase_.get(),
                                                         solver_.get(), configuration_.get());
  world_->setGravity(w.gravity);
  world_->getSolverInfo().m_numIterations = w.solver_iterations;

  MultiBodyOptions options;
  options.merge_fixed_links = true;
  exo_ = std::make_unique<UrdfMultiBody>(exo_urdf, exo_urdf.getName(), options);
  world_->addMultiBody(&exo_->multibody());
  if (arm_urdf != nullptr) {
    arm_ = std::make_unique<UrdfMultiBody>(*arm_urdf, arm_urdf->getName(), options);
    world_->addMultiBody(&arm_->multibody());
    arm_tau_.assign(static_cast<std::size_t>(arm_->num_joints()), 0.0);
    arm_extra_tau_.assign(static_cast<std::size_t>(arm_->num_joints()), 0.0);
  }
  exo_extra_tau_.assign(static_cast<std::size_t>(exo_->num_joints()), 0.0);
  // Drives.
  const int n = exo_->num_joints();
  if (!params_.drives.empty() && static_cast<int>(params_.drives.size()) != n) {
    throw std::runtime_error("drives: " + std::to_string(params_.drives.size()) +
                             " entries (expected one per exoskeleton joint, " + std::to_string(n) +
                             ")");
  }
  for (int j = 0; j < n; ++j) {
    const std::string& name = exo_->joint_name(j);
    JointDriveParams p;
    if (params_.drives.empty()) {
      const urdf::JointConstSharedPtr joint = exo_urdf.getJoint(name);
      p = DefaultJointDriveParams(joint && joint->limits ? joint->limits->effort : 1.0);
    } else {
      p = params_.drives[static_cast<std::size_t>(j)];
    }
    if (!w.friction) p.friction = FrictionParams{0.0, 0.0, 0.0, p.friction.stribeck_velocity};
    drives_.push_back(
        std::make_unique<JointDriveModel>(exo_->multibody(), exo_->joint_link(j), name, p));
  }
  std::vector<JointDriveModel*> drives;
  for (auto& d : drives_) drives.push_back(d.get());
  JointSolverParams solver;
  solver.max_sweeps = w.solver_iterations;
  solver.pivoting = w.joint_solver_pivoting;
  if (w.joint_limits) exo_stops_ = Stops(*exo_, exo_urdf);
  exo_solver_ = std::make_unique<JointConstraintSolver>(exo_->multibody(), std::move(drives),
                                                        exo_stops_, solver);
  if (arm_) {
    if (w.joint_limits) arm_stops_ = Stops(*arm_, *arm_urdf);
    arm_solver_ = std::make_unique<JointConstraintSolver>(
        arm_->multibody(), std::vector<JointDriveModel*>{}, arm_stops_, solver);
  }
  world_->SetVelocityHook(
      [](void* context, double dt) noexcept {
        auto* self = static_cast<SimWorld*>(context);
        self->exo_solver_->Solve(dt);
        if (self->arm_solver_) self->arm_solver_->Solve(dt);
      },
      this);

  exo_kin_ = std::make_unique<BodyKinematics>(*exo_);
  if (arm_) {
    arm_kin_ = std::make_unique<BodyKinematics>(*arm_);
    straps_.reserve(params_.straps.size());
    for (const StrapParams& s : params_.straps) {
      if (StrapIndex(s.name) >= 0) {
        throw std::runtime_error("straps: duplicate strap '" + s.name + "'");
      }
      straps_.emplace_back(s, *arm_kin_, *exo_kin_);
    }
  }
  Refresh();
}

SimWorld::~SimWorld() {
  if (arm_) world_->removeMultiBody(&arm_->multibody());
  world_->removeMultiBody(&exo_->multibody());
}

std::vector<JointStop> SimWorld::Stops(const UrdfMultiBody& body,
                                       const urdf::ModelInterface& urdf) {
  std::vector<JointStop> stops;
  for (int j = 0; j < body.num_joints(); ++j) {
    const urdf::JointConstSharedPtr joint = urdf.getJoint(body.joint_name(j));
    if (!joint || joint->type != urdf::Joint::REVOLUTE || !joint->limits) continue;
    if (!(joint->limits->lower < joint->limits->upper)) {
      throw std::runtime_error("joint '" + joint->name + "': limit lower " +
                               std::to_string(joint->limits->lower) + " >= upper " +
                               std::to_string(joint->limits->upper) + " (expected lower < upper)");
    }
    stops.push_back({body.joint_link(j), joint->limits->lower, joint->limits->upper});
  }
  return stops;
}

int SimWorld::StrapIndex(std::string_view name) const noexcept {
  for (std::size_t i = 0; i < straps_.size(); ++i) {
    if (straps_[i].params().name == name) return static_cast<int>(i);
  }
  return -1;
}

void SimWorld::Refresh() noexcept {
  exo_kin_->Refresh();
  if (arm_) {
    arm_kin_->Refresh();
    const double engagement = params_.engagement.Factor(time_s_);
    if (engagement > 0.0 && !straps_seated_) {
      for (StrapModel& s : straps_) s.Seat(*arm_kin_, *exo_kin_);  // the cuffs close here
      straps_seated_ = true;
    }
    for (StrapModel& s : straps_) s.Compute(*arm_kin_, *exo_kin_, engagement);
  }
}

bool SimWorld::StateFits(const UrdfMultiBody& body, const std::vector<JointStop>& stops,
                         std::span<const double> q, std::span<const double> qd) noexcept {
  for (const double v : qd) {
    if (!std::isfinite(v)) return false;
  }
  const std::size_t n = std::min(q.size(), static_cast<std::size_t>(body.num_joints()));
  for (std::size_t j = 0; j < n; ++j) {
    if (!std::isfinite(q[j])) return false;
    const int link = body.joint_link(static_cast<int>(j));
    for (const JointStop& s : stops) {
      if (s.link == link && (q[j] < s.lower_rad - kStateLimitTolerance ||
                             q[j] > s.upper_rad + kStateLimitTolerance)) {
        return false;
      }
    }
  }
  return true;
}

bool SimWorld::SetExoState(std::span<const double> q, std::span<const double> qd) noexcept {
  if (!StateFits(*exo_, exo_stops_, q, qd)) return false;
  exo_->SetJointPositions(q);
  exo_->SetJointVelocities(qd);
  Refresh();
  return true;
}

void SimWorld::PrescribeExoJoint(int j, double q, double qd) noexcept {
  if (j < 0 || j >= exo_->num_joints() || !std::isfinite(q) || !std::isfinite(qd)) return;
  btMultiBody& mb = exo_->multibody();
  mb.setJointPos(exo_->joint_link(j), q);
  mb.setJointVel(exo_->joint_link(j), qd);
}

bool SimWorld::SetArmState(std::span<const double> q, std::span<const double> qd) noexcept {
  if (!arm_) return true;
  if (!StateFits(*arm_, arm_stops_, q, qd)) return false;
  arm_->SetJointPositions(q);
  arm_->SetJointVelocities(qd);
  Refresh();
  return true;
}

namespace {

void ReadJoints(const UrdfMultiBody& body, std::vector<double>& q, std::vector<double>& qd) {
  const btMultiBody& mb = body.multibody();
  q.resize(static_cast<std::size_t>(body.num_joints()));
  qd.resize(q.size());
  for (int j = 0; j < body.num_joints(); ++j) {
    q[static_cast<std::size_t>(j)] = mb.getJointPos(body.joint_link(j));
    qd[static_cast<std::size_t>(j)] = mb.getJointVel(body.joint_link(j));
  }
}

void CheckSize(std::string_view key, std::size_t size, std::size_t expected) {
  if (size != expected) {
    throw std::runtime_error("world state: " + std::string(key) + ": " + std::to_string(size) +
                             " entries (expected " + std::to_string(expected) + " for this world)");
  }
}

}  // namespace

WorldState SimWorld::State() const {
  WorldState s;
  s.time_s = time_s_;
  s.sub_steps = sub_steps_;
  ReadJoints(*exo_, s.exo_q, s.exo_qd);
  if (arm_) ReadJoints(*arm_, s.arm_q, s.arm_qd);
  for (const auto& d : drives_) s.drives.push_back(d->state());
  s.exo_drive_warm_start = exo_solver_->drive_warm_start();
  s.exo_stop_warm_start = exo_solver_->stop_warm_start();
  if (arm_solver_) s.arm_stop_warm_start = arm_solver_->stop_warm_start();
  if (straps_seated_ && !straps_.empty()) {
    for (const StrapModel& m : straps_) {
      const btTransform& a = m.segment_to_attachment();  // exact: origin, then the basis rows
      for (int i = 0; i < 3; ++i) s.strap_seats.push_back(a.getOrigin()[i]);
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) s.strap_seats.push_back(a.getBasis()[i][j]);
      }
    }
  }
  return s;
}

void SimWorld::SetState(const WorldState& s) {
  // Check everything first, so that a state that does not fit leaves the world as it was.
  const auto n_exo = static_cast<std::size_t>(exo_->num_joints());
  const std::size_t n_arm = arm_ ? static_cast<std::size_t>(arm_->num_joints()) : 0;
  CheckSize("exo_q", s.exo_q.size(), n_exo);
  CheckSize("exo_qd", s.exo_qd.size(), n_exo);
  CheckSize("arm_q", s.arm_q.size(), n_arm);
  CheckSize("arm_qd", s.arm_qd.size(), n_arm);
  CheckSize("drives", s.drives.size(), drives_.size());
  CheckSize("exo_drive_warm_start", s.exo_drive_warm_start.size(),
            exo_solver_->drive_warm_start().size());
  CheckSize("exo_stop_warm_start", s.exo_stop_warm_start.size(),
            exo_solver_->stop_warm_start().size());
  CheckSize("arm_stop_warm_start", s.arm_stop_warm_start.size(),
            arm_solver_ ? arm_solver_->stop_warm_start().size() : 0);
  if (!(std::isfinite(s.time_s) && s.time_s >= 0.0)) {
    throw std::runtime_error("world state: time_s: expected a finite time >= 0 s");
  }
  time_s_ = s.time_s;
  sub_steps_ = s.sub_steps;
  // Straps closed before the saved time: where the saved state says they were closed.
  if (s.strap_seats.size() == 12 * straps_.size() && !straps_.empty()) {
    for (std::size_t i = 0; i < straps_.size(); ++i) {
      const double* v = &s.strap_seats[12 * i];
      straps_[i].SetSeat(
          btTransform(btMatrix3x3(v[3], v[4], v[5], v[6], v[7], v[8], v[9], v[10], v[11]),
                      btVector3(v[0], v[1], v[2])));
    }
    straps_seated_ = true;
  } else {
    straps_seated_ = params_.engagement.attach_s == 0.0 && params_.engagement.engage_s == 0.0;
  }
  exo_->SetJointPositions(s.exo_q);
  exo_->SetJointVelocities(s.exo_qd);
  if (arm_) {
    arm_->SetJointPositions(s.arm_q);
    arm_->SetJointVelocities(s.arm_qd);
    (void)arm_solver_->SetWarmStart({}, s.arm_stop_warm_start);
  }
  for (std::size_t j = 0; j < drives_.size(); ++j) drives_[j]->SetState(s.drives[j]);
  (void)exo_solver_->SetWarmStart(s.exo_drive_warm_start, s.exo_stop_warm_start);
  Refresh();
}

void SimWorld::SetExtraTorque(bool arm, int joint, double torque_nm) noexcept {
  std::vector<double>& tau = arm ? arm_extra_tau_ : exo_extra_tau_;
  if (joint >= 0 && static_cast<std::size_t>(joint) < tau.size()) {
    tau[static_cast<std::size_t>(joint)] = torque_nm;
  }
}

void SimWorld::Step(int sub_steps) noexcept {
  const double dt = params_.world.sub_step_s;
  for (int k = 0; k < sub_steps; ++k) {
    if (arm_) {
      std::fill(arm_tau_.begin(), arm_tau_.end(), 0.0);
      if (arm_source_ != nullptr) arm_source_->ComputeArmTorques(*this, time_s_, dt, arm_tau_);
      for (std::size_t j = 0; j < arm_tau_.size(); ++j) arm_tau_[j] += arm_extra_tau_[j];
      btMultiBody& mb = arm_->multibody();
      for (int j = 0; j < arm_->num_joints(); ++j) {
        const double tau = arm_tau_[static_cast<std::size_t>(j)];
        if (tau != 0.0) mb.addJointTorque(arm_->joint_link(j), tau);
      }
      for (const StrapModel& s : straps_) s.Apply(*arm_kin_, *exo_kin_);
    }
    for (auto& d : drives_) d->BeforeSubStep(dt);
    for (int j = 0; j < exo_->num_joints(); ++j) {
      const double tau = exo_extra_tau_[static_cast<std::size_t>(j)];
      if (tau != 0.0) exo_->multibody().addJointTorque(exo_->joint_link(j), tau);
    }
    world_->stepSimulation(dt, 0, dt);
    ++sub_steps_;
    time_s_ = static_cast<double>(sub_steps_) * dt;
    Refresh();
  }
}

}  // namespace exo::sim
