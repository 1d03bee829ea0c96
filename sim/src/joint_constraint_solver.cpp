#include "exo/sim/joint_constraint_solver.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "exo/sim/joint_drive_model.hpp"

namespace exo::sim {

JointConstraintSolver::JointConstraintSolver(btMultiBody& body,
                                             std::vector<JointDriveModel*> drives,
                                             std::vector<JointStop> stops,
                                             const JointSolverParams& params)
    : body_(&body),
      drives_(std::move(drives)),
      stops_(std::move(stops)),
      params_(params),
      solver_([&] {
        if (params.max_sweeps < 1)
          throw std::runtime_error("joint solver: max_sweeps must be >= 1");
        return BoxSolverParams{params.max_sweeps, params.pivoting};
      }()) {
  const int n = body.getNumDofs();
  if (n > kMaxSolverDofs || body.getNumLinks() > kMaxMassMatrixLinks) {
    throw std::runtime_error("joint solver: the body has " + std::to_string(n) + " dofs and " +
                             std::to_string(body.getNumLinks()) + " links (at most " +
                             std::to_string(kMaxSolverDofs) + " and " +
                             std::to_string(kMaxMassMatrixLinks) + ")");
  }
  if (!(params_.stop_erp > 0.0 && params_.stop_erp <= 1.0)) {
    throw std::runtime_error("joint solver: stop_erp must be in (0, 1]");
  }
  if (static_cast<int>(drives_.size()) > n || static_cast<int>(stops_.size()) > n) {
    throw std::runtime_error("joint solver: more drives or stops than dofs");
  }
  const auto revolute_dof = [&](int link, const char* what) {
    if (link < 0 || link >= body.getNumLinks() ||
        body.getLink(link).m_jointType != btMultibodyLink::eRevolute) {
      throw std::runtime_error(std::string("joint solver: a ") + what + "'s link " +
                               std::to_string(link) + " is not a revolute joint of the body");
    }
    return body.getLink(link).m_dofOffset;
  };
  for (const JointDriveModel* d : drives_) drive_dof_.push_back(revolute_dof(d->link(), "drive"));
  for (std::size_t i = 0; i < drives_.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (drive_dof_[i] == drive_dof_[j]) {
        throw std::runtime_error("joint solver: two drives on link " +
                                 std::to_string(drives_[i]->link()));
      }
    }
  }
  for (const JointStop& s : stops_) {
    const int dof = revolute_dof(s.link, "stop");
    for (const int other : stop_dof_) {
      if (other == dof) {
        throw std::runtime_error("joint solver: two stops on link " + std::to_string(s.link) +
                                 " (one JointStop holds both limits)");
      }
    }
    stop_dof_.push_back(dof);
    if (!(s.lower_rad < s.upper_rad)) {
      throw std::runtime_error("joint solver: the stops of link " + std::to_string(s.link) +
                               " need lower < upper");
    }
  }
  mass_.setZero(n, n);
  drive_warm_.assign(drives_.size(), 0.0);
  stop_impulse_.assign(stops_.size(), 0.0);
  stop_row_.assign(stops_.size(), -1);
  delta_vee_.assign(static_cast<std::size_t>(n) + 6, 0.0);
}

int JointConstraintSolver::BuildRows(double dt) noexcept {
  int k = 0;
  num_stop_rows_ = 0;
  for (std::size_t i = 0; i < drives_.size(); ++i) {
    const JointDriveModel& d = *drives_[i];
    const double limit = d.motor_active() ? d.stick_impulse_limit() : 0.0;
    if (limit <= 0.0) {
      drive_warm_[i] = 0.0;
      continue;
    }
    specs_[static_cast<std::size_t>(k)] = {drive_dof_[i], -limit, limit, d.stick_target_velocity(),
                                           drive_warm_[i]};
    sources_[static_cast<std::size_t>(k)] = {static_cast<int>(i), -1};
    ++k;
  }
  for (std::size_t i = 0; i < stops_.size(); ++i) {
    stop_row_[i] = -1;
    // The velocity after the applied forces predicts the crossing.
    if (StopRow(static_cast<int>(i), body_->getJointVel(stops_[i].link), dt, k)) {
      ++k;
    } else {
      stop_impulse_[i] = 0.0;
    }
  }
  return k;
}

bool JointConstraintSolver::StopRow(int stop, double velocity, double dt, int k) noexcept {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const JointStop& s = stops_[static_cast<std::size_t>(stop)];
  const double q = body_->getJointPos(s.link);
  const double next = q + velocity * dt;
  double target = 0.0, lo = 0.0, hi = 0.0;
  if (q <= s.lower_rad) {
    target = params_.stop_erp * (s.lower_rad - q) / dt;
    hi = kInf;
  } else if (next < s.lower_rad) {
    target = (s.lower_rad - q) / dt;
    hi = kInf;
  } else if (q >= s.upper_rad) {
    target = params_.stop_erp * (s.upper_rad - q) / dt;
    lo = -kInf;
  } else if (next > s.upper_rad) {
    target = (s.upper_rad - q) / dt;
    lo = -kInf;
  } else {
    return false;
  }
  // A stop that changed sides starts at 0 (its last impulse clamped to the new bounds).
  specs_[static_cast<std::size_t>(k)] = {stop_dof_[static_cast<std::size_t>(stop)], lo, hi, target,
                                         stop_impulse_[static_cast<std::size_t>(stop)]};
  sources_[static_cast<std::size_t>(k)] = {-1, stop};
  stop_row_[static_cast<std::size_t>(stop)] = k;
  ++num_stop_rows_;
  return true;
}

void JointConstraintSolver::AddRow(int r) noexcept {
  const RowSpec& s = specs_[static_cast<std::size_t>(r)];
  // At most one drive and one stop per joint (checked at construction), so the solver takes it.
  solver_.AddRow(s.dof, s.lo, s.hi, s.target, body_->getVelocityVector()[6 + s.dof], s.warm);
}

void JointConstraintSolver::Skip(int k) noexcept {
  ++skipped_solves_;
  for (int r = 0; r < k; ++r) {
    const RowSource& row = sources_[static_cast<std::size_t>(r)];
    if (row.drive >= 0) {
      drive_warm_[static_cast<std::size_t>(row.drive)] = 0.0;
      drives_[static_cast<std::size_t>(row.drive)]->SetStickImpulse(0.0);
    } else {
      stop_impulse_[static_cast<std::size_t>(row.stop)] = 0.0;
    }
  }
  num_rows_ = num_stop_rows_ = 0;
}

void JointConstraintSolver::Solve(double dt) noexcept {
  last_sweeps_ = 0;
  int k = BuildRows(dt);
  num_rows_ = k;
  if (k == 0) return;
  const int n = body_->getNumDofs();
  MultiBodyMassMatrix(*body_, mass_);
  if (!solver_.Factor(
          mass_)) {  // not positive definite (degenerate inertia): leave the joints free
    Skip(k);
    return;
  }
  // Per row: its column of M^-1 and coupling with the other rows (in the solver), its joint's
  // velocity without impulses (after the applied forces).
  for (int r = 0; r < k; ++r) AddRow(r);
  for (int r = 0; r < k; ++r) {
    const int dof = specs_[static_cast<std::size_t>(r)].dof;
    if (!std::isfinite(body_->getVelocityVector()[6 + dof])) {  // a diverged state: no impulses
      Skip(k);
      return;
    }
  }
  // Solve; a joint that the impulses of other rows carry across a limit it was not predicted to
  // reach gets its stop row and the problem is solved again (at most once per stop).
  bool converged = true;
  for (std::size_t round = 0; round <= stops_.size(); ++round) {
    converged = solver_.Solve();
    const int before = k;
    for (std::size_t i = 0; i < stops_.size() && k < kMaxRows; ++i) {
      if (stop_row_[i] >= 0) continue;
      const int dof = stop_dof_[i];
      const double v = solver_.Velocity(dof, body_->getVelocityVector()[6 + dof]);
      if (StopRow(static_cast<int>(i), v, dt, k)) {  // warm start 0 (it had no row: BuildRows)
        AddRow(k);
        ++k;
      }
    }
    if (k == before) break;
  }
  last_sweeps_ = solver_.sweeps();
  num_rows_ = k;
  if (!converged) ++unconverged_solves_;
  for (int r = 0; r < k; ++r) {
    if (!std::isfinite(solver_.impulse(r))) {
      Skip(k);
      return;
    }
  }
  for (int i = 0; i < n; ++i) {
    delta_vee_[static_cast<std::size_t>(i) + 6] = solver_.Velocity(i, 0.0);
  }
  body_->applyDeltaVeeMultiDof(delta_vee_.data(), 1.0);
  for (int r = 0; r < k; ++r) {
    const RowSource& row = sources_[static_cast<std::size_t>(r)];
    const double p = solver_.impulse(r);
    if (row.drive >= 0) {
      drive_warm_[static_cast<std::size_t>(row.drive)] = p;
      drives_[static_cast<std::size_t>(row.drive)]->SetStickImpulse(p);
    } else {
      stop_impulse_[static_cast<std::size_t>(row.stop)] = p;
    }
  }
}

}  // namespace exo::sim
