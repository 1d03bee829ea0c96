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
/// Solution, on the exact inverse mass matrix (the composite-rigid-body M, its Cholesky factor,
/// the columns of M^-1 of the rows' joints, the rows' coupling A = S M^-1 S^T):
///   1. principal pivoting: guess which rows sit at a bound from the previous sub-step's
///      impulses of the same rows, solve the free rows' equations exactly (Cholesky of their
///      block of A), move a free row that leaves its bounds onto the bound and free a bound
///      row whose velocity is on the wrong side of its target, repeat: all such rows at once
///      for 4 rounds, then one per round, the lowest index (Murty's rule; block swaps alone can
///      cycle), at most 12 + 8 k rounds. A joint's friction and stop rows are never both free
///      (equal columns): with its stop free, the friction sits at the bound that pushes
///      towards its own target. Exact when it settles, which is every sub-step of the
///      benchmark scene and all 1182 solves of JointConstraintSolverTest (last_sweeps() = 0);
///   2. otherwise projected Gauss-Seidel from the last pivoting iterate until no impulse
///      changes by more than 1e-12 of the problem's impulse scale in a sweep (at most
///      max_sweeps sweeps; unconverged_solves() counts the times it stopped there).
/// A sub-step whose M is not positive definite or whose velocities or impulses are not finite
/// applies no impulse (skipped_solves() counts them); Solve() never throws.
/// Then the velocity change M^-1 S^T p is applied to the body. The same formulation as
/// Bullet's joint motors (impulse limit) and joint limits (unilateral), which its
/// btMultiBodyConstraintSolver iterates for a fixed number of sweeps after setting each row up
/// with one O(links) pass; here the O(n^3) set-up is shared by all rows and n <= 16.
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

namespace exo::sim {

class JointDriveModel;

/// Most degrees of freedom of a body JointConstraintSolver and MultiBodyMassMatrix handle.
inline constexpr int kMaxSolverDofs = 16;
/// Joint-space matrix of at most kMaxSolverDofs rows and columns, no heap.
using DofMatrix =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxSolverDofs, kMaxSolverDofs>;
using DofVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxSolverDofs, 1>;

/// Joint-space mass matrix M(q) [kg m^2] of a fixed-base btMultiBody with revolute and fixed
/// links, from Bullet's own link parameters (masses, principal inertias, joint axes) and its
/// cached joint transforms (btMultibodyLink::m_cachedRotParentToThis, m_cachedRVector: current
/// after setJointPos or a step's position update): the composite-rigid-body algorithm
/// (Featherstone 2008, ch. 6) in Bullet's link frames (centre of mass, principal axes), with
/// spatial inertias kept as (mass, first moment, 3x3 rotational inertia) and transformed by
/// the parallel-axis theorem; rows and columns in Bullet's dof order (m_dofOffset). `m` is
/// resized to getNumDofs() (at most kMaxSolverDofs; larger bodies give an empty matrix).
/// Noexcept, no allocation.
void MultiBodyMassMatrix(const btMultiBody& body, DofMatrix& m) noexcept;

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
  struct Row {
    int dof = 0;      // Bullet dof index
    double lo = 0.0;  // impulse bounds [N m s]
    double hi = 0.0;
    double target = 0.0;  // end-of-step joint velocity aimed at [rad/s]
    double impulse = 0.0;
    int drive = -1;  // index into drives_, or -1
    int stop = -1;   // index into stops_, or -1
    int twin = -1;   // the other row on the same joint (friction and stop), or -1
  };
  /// Adds the rows of the coming sub-step; returns their number.
  int BuildRows(double dt) noexcept;
  /// Adds row k for stop `stop` (and increments k) when its joint is at or past a limit or
  /// would cross one at `velocity` [rad/s] within `dt`; false when it needs none.
  bool AddStopRow(int stop, double velocity, double dt, int& k) noexcept;
  /// Column of M^-1, coupling with rows 0..r and velocity without impulses of row r.
  void PrepareRow(int n, int r) noexcept;
  /// Projected Gauss-Seidel from the rows' current impulses (see the file comment); false when
  /// it stopped at max_sweeps before its tolerance.
  bool SolveIterative(int k) noexcept;
  /// Gives up this sub-step's rows (no impulse applied, warm starts cleared) and counts it.
  void Skip(int k) noexcept;
  /// Cholesky factor of mass_ into chol_ (lower); false when M is not positive definite.
  bool Factor(int n) noexcept;
  /// Column `dof` of M^-1 into column `c` of columns_.
  void InverseColumn(int n, int dof, int c) noexcept;
  /// Exact solution by principal pivoting from the warm start's active set; false when it does
  /// not settle (then Solve() iterates).
  bool SolveActiveSet(int k) noexcept;

  btMultiBody* body_;
  std::vector<JointDriveModel*> drives_;
  std::vector<int> drive_dof_;
  std::vector<JointStop> stops_;
  std::vector<int> stop_dof_;
  JointSolverParams params_;
  static constexpr int kMaxRows = 2 * kMaxSolverDofs;
  static constexpr std::size_t kDofs = kMaxSolverDofs;
  static constexpr std::size_t kRows = kMaxRows;
  DofMatrix mass_;
  std::array<double, kDofs * kDofs> chol_{};         // L, row-major, lower
  std::array<double, kMaxSolverDofs> inv_diag_{};    // 1 / L(i, i)
  std::array<double, kRows * kDofs> columns_{};      // per row: its column of M^-1
  std::array<double, kRows * kRows> coupling_{};     // A = S M^-1 S^T, row-major
  std::array<double, kRows * kRows> free_factor_{};  // Cholesky of the free rows' A
  std::array<double, kMaxRows> pivot_impulse_{};     // the pivoting's iterate
  std::array<Row, kMaxRows> rows_{};
  std::array<double, kMaxRows> v0_{};        // rows' joint velocities without impulses
  std::array<double, kMaxRows> velocity_{};  // rows' joint velocities during the iteration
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
