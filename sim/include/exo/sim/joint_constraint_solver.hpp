#pragma once
/// @file
/// The joint-space velocity constraints of one fixed-base btMultiBody, solved together in every
/// sub-step between Bullet's articulated-body pass and its position update:
///   - the dry friction of each exoskeleton drive near rest (JointDriveModel: a bilateral row,
///     |p| <= F(v) dt, aiming at the stick target velocity);
///   - the hard stops at the joints' limits (a unilateral row per stop that is hit or about to
///     be hit in this sub-step, below).
/// Both are rows of one box-constrained linear complementarity problem in joint space, with
/// the exact inverse mass matrix: find impulses p (one per row, within its bounds) such that the
/// end-of-step joint velocities v' = v + M^-1 S^T p meet each row's target wherever its impulse
/// is strictly inside its bounds, and lie on the permitted side of it where the impulse is at a
/// bound. v are the velocities after the applied forces (Bullet's articulated-body pass), M(q)
/// the joint-space mass matrix (MultiBodyMassMatrix), S selects the rows' joints.
///
/// Hard stop of a joint with limits [lower, upper], position q at the start of the sub-step,
/// velocity v after the applied forces, sub-step dt (semi-implicit Euler: q_next = q + v' dt):
///   - inside the range and q + v dt < lower (the joint would cross its lower limit in this
///     sub-step): a row v' >= (lower - q) / dt with p >= 0, so it lands on the limit at most
///     (speculative, no overshoot);
///   - at or past the limit (q <= lower): a row v' >= erp (lower - q) / dt with p >= 0: a
///     fraction erp (0.2, Bullet's default m_erp) of the penetration is removed per sub-step;
///   - the upper limit mirrored (v' <= ..., p <= 0).
/// The impact is inelastic (the joint's approach velocity is removed, nothing returned), as
/// Bullet's btMultiBodyJointLimitConstraint's; unlike it, the stop does not let the joint pass
/// the limit by a step's travel first. No row exists while the joint stays clear of its limits,
/// so a free joint costs two comparisons per sub-step.
///
/// Layers: this class is the Bullet-facing adapter. It builds the rows from the drives
/// (JointDriveModel) and the stops, takes M from MultiBodyMassMatrix() (multibody_mass_matrix.hpp:
/// the project's one composite-rigid-body implementation, exo/model/composite_rigid_body.hpp, fed
/// from Bullet's links; that header says why not exo::model's Model), hands both to
/// BoxConstrainedSolver (box_constrained_solver.hpp: pure numerics, exact principal pivoting on
/// the rows' coupling A = S M^-1 S^T, projected Gauss-Seidel when pivoting does not settle, at
/// most max_sweeps sweeps; unconverged_solves() counts the times it stopped there) and applies
/// the velocity change M^-1 S^T p to the body. Pivoting is warm-started from the previous
/// sub-step's impulses of the same rows; it settles in every sub-step of the benchmark scene and
/// in every solve of JointConstraintSolverTest (last_sweeps() = 0). With its stop row free, a
/// joint's friction row sits at the bound that pushes towards its own target (the two rows'
/// columns are equal). A joint that the impulses of other rows carry across a limit it was not
/// predicted to reach gets its stop row and the problem is solved again (at most once per stop).
/// A sub-step whose M is not positive definite or whose velocities or impulses are not finite
/// applies no impulse (skipped_solves() counts them); Solve() never throws.
///
/// The same formulation as Bullet's joint motors (impulse limit) and joint limits (unilateral),
/// which its btMultiBodyConstraintSolver iterates for a fixed number of sweeps after setting each
/// row up with one O(links) pass; here the O(n^3) set-up is shared by all rows and n <= 16.
///
/// Construction is configuration (throws std::runtime_error naming what is wrong); Solve() is
/// noexcept and allocates nothing.

#include <BulletDynamics/Featherstone/btMultiBody.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "exo/sim/box_constrained_solver.hpp"
#include "exo/sim/multibody_mass_matrix.hpp"

namespace exo::sim {

class JointDriveModel;

/// A joint's hard stops.
struct JointStop {
  int link = -1;                                                ///< Bullet link of a revolute joint
  double lower_rad = -std::numeric_limits<double>::infinity();  ///< lower limit [rad]
  double upper_rad = std::numeric_limits<double>::infinity();   ///< upper limit [rad]
};

/// Constant parameters of a JointConstraintSolver.
struct JointSolverParams {
  int max_sweeps = 100;   ///< Gauss-Seidel sweeps at most per sub-step, >= 1
  double stop_erp = 0.2;  ///< fraction of a stop's penetration removed per sub-step, (0, 1]
  /// Try the exact pivoting solution first (false: Gauss-Seidel only; for tests).
  bool pivoting = true;
};

/// See the file comment. Not copyable (it holds pointers to the body and the drives).
class JointConstraintSolver {
 public:
  /// @param body    the body (at most kMaxSolverDofs dofs; must outlive the solver)
  /// @param drives  its drives whose dry friction is solved here (must outlive the solver)
  /// @param stops   its joints' hard stops (lower < upper)
  /// @throws std::runtime_error when the body has too many dofs, a drive or stop is not on one
  ///         of its revolute joints, or a parameter is out of range
  JointConstraintSolver(btMultiBody& body, std::vector<JointDriveModel*> drives,
                        std::vector<JointStop> stops, const JointSolverParams& params = {});
  JointConstraintSolver(const JointConstraintSolver&) = delete;
  JointConstraintSolver& operator=(const JointConstraintSolver&) = delete;

  /// Builds, solves and applies the rows of the coming sub-step of `dt` [s] (see the file
  /// comment) and hands each drive its friction impulse (JointDriveModel::SetStickImpulse).
  /// With no row (no joint near rest, none at a stop) it costs a loop over drives and stops.
  void Solve(double dt) noexcept;

  /// The warm starts carried from one sub-step to the next (part of the simulator's SimState):
  /// the last solved impulse [N m s] of each drive's row and of each stop's row (constructor
  /// order; 0: no row then).
  [[nodiscard]] const std::vector<double>& drive_warm_start() const noexcept { return drive_warm_; }
  [[nodiscard]] const std::vector<double>& stop_warm_start() const noexcept {
    return stop_impulse_;
  }
  /// Restores warm starts taken from a solver over the same drives and stops (a span of
  /// another length leaves the solver's as they are). @returns false then
  bool SetWarmStart(std::span<const double> drives, std::span<const double> stops) noexcept {
    if (drives.size() != drive_warm_.size() || stops.size() != stop_impulse_.size()) return false;
    std::copy(drives.begin(), drives.end(), drive_warm_.begin());
    std::copy(stops.begin(), stops.end(), stop_impulse_.begin());
    return true;
  }

  /// Rows of the last Solve() (friction + stops).
  [[nodiscard]] int last_rows() const noexcept { return num_rows_; }
  /// Of them, hard-stop rows.
  [[nodiscard]] int last_stop_rows() const noexcept { return num_stop_rows_; }
  /// Sweeps used by the last Solve() (0 when there was nothing to solve or pivoting settled).
  [[nodiscard]] int last_sweeps() const noexcept { return last_sweeps_; }
  /// Solves so far whose Gauss-Seidel stopped at max_sweeps before its tolerance (their
  /// impulses were applied as they stood).
  [[nodiscard]] std::uint64_t unconverged_solves() const noexcept { return unconverged_solves_; }
  /// Sub-steps so far whose rows were dropped unsolved (M not positive definite, or a
  /// non-finite velocity or impulse): the joints moved free of friction and stops then.
  [[nodiscard]] std::uint64_t skipped_solves() const noexcept { return skipped_solves_; }
  /// Impulse [N m s] of stop `i` (constructor order) in the last Solve(): > 0 pushing up from
  /// the lower limit, < 0 down from the upper one, 0 when it had no row.
  [[nodiscard]] double stop_impulse(int i) const noexcept {
    return stop_impulse_[static_cast<std::size_t>(i)];
  }

 private:
  /// What a row of the numeric problem stands for (same index as the solver's row).
  struct RowSource {
    int drive = -1;  // index into drives_, or -1
    int stop = -1;   // index into stops_, or -1
  };
  /// Per row of the coming sub-step: where it comes from and its bounds, target, warm start.
  struct RowSpec {
    int dof = 0;      // Bullet dof index
    double lo = 0.0;  // impulse bounds [N m s]
    double hi = 0.0;
    double target = 0.0;  // end-of-step joint velocity aimed at [rad/s]
    double warm = 0.0;    // initial impulse [N m s]
  };
  /// Collects the rows of the coming sub-step into specs_ / sources_; returns their number.
  int BuildRows(double dt) noexcept;
  /// Writes row k's spec for stop `stop` when its joint is at or past a limit or would cross one
  /// at `velocity` [rad/s] within `dt`; false when it needs none.
  bool StopRow(int stop, double velocity, double dt, int k) noexcept;
  /// Hands row r of specs_ to the numeric solver (v0: the joint's velocity now).
  void AddRow(int r) noexcept;
  /// Gives up this sub-step's rows (no impulse applied, warm starts cleared) and counts it.
  void Skip(int k) noexcept;

  static constexpr int kMaxRows = BoxConstrainedSolver::kMaxRows;
  btMultiBody* body_;
  std::vector<JointDriveModel*> drives_;
  std::vector<int> drive_dof_;
  std::vector<JointStop> stops_;
  std::vector<int> stop_dof_;
  JointSolverParams params_;
  BoxConstrainedSolver solver_;
  DofMatrix mass_;
  std::array<RowSpec, kMaxRows> specs_{};
  std::array<RowSource, kMaxRows> sources_{};
  std::vector<double> drive_warm_;    // per drive: impulse of the last sub-step's row (0: none)
  std::vector<double> stop_impulse_;  // per stop: impulse of the last sub-step's row (0: none)
  std::vector<int> stop_row_;         // per stop: its row in this sub-step, or -1
  std::vector<btScalar> delta_vee_;   // 6 base entries + dofs
  int num_rows_ = 0;
  int num_stop_rows_ = 0;
  int last_sweeps_ = 0;
  std::uint64_t unconverged_solves_ = 0;
  std::uint64_t skipped_solves_ = 0;
};

}  // namespace exo::sim
