#pragma once
/// @file
/// A box-constrained linear complementarity problem in joint space, pure numerics (Eigen types,
/// no Bullet): JointConstraintSolver (joint_constraint_solver.hpp) builds its rows from the
/// drives' friction and the joints' hard stops and hands them here; this unit knows neither.
///
/// Problem. A body of n joints (n <= kMaxSolverDofs) with joint-space mass matrix M [kg m^2]
/// (symmetric positive definite, n x n) and k rows (k <= BoxConstrainedSolver::kMaxRows), row r
/// acting on joint dof_r (S, k x n, selects the rows' joints: S(r, dof_r) = 1). Given per row the
/// joint velocity without impulses v0_r [rad/s], a target velocity t_r [rad/s] and impulse bounds
/// lo_r <= hi_r [N m s] (either may be infinite), find impulses p (dim k) with lo <= p <= hi such
/// that the end velocities u = v0 + A p, A = S M^-1 S^T (the Delassus matrix, k x k [1/(kg m^2)]),
/// satisfy per row
///   lo_r < p_r < hi_r  =>  u_r = t_r;   p_r = lo_r  =>  u_r >= t_r;   p_r = hi_r  =>  u_r <= t_r
/// (the box-constrained LCP, or mixed LCP: a bilateral row is lo = -F, hi = F; a unilateral one
/// lo = 0, hi = inf or lo = -inf, hi = 0). Impulses change the joints' velocities by
/// M^-1 S^T p (Velocity()).
///
/// Two rows may act on one joint (JointConstraintSolver: a drive's friction and that joint's
/// stop); their columns of A are equal, so they cannot both be free. Of such a pair the earlier
/// row yields: with both free, it goes to the bound that pushes the joint towards its own target
/// (hi when its target is at or above the later row's, else lo). At most two rows per joint.
///
/// Solution, on the exact inverse mass matrix (the Cholesky factor of M, the columns of M^-1 of
/// the rows' joints, A):
///   1. principal pivoting: guess which rows sit at a bound from the rows' initial impulses
///      (the caller's warm start, e.g. the previous sub-step's), solve the free rows' equations
///      exactly (Cholesky of their block of A), move a free row that leaves its bounds onto the
///      bound and free a bound row whose velocity is on the wrong side of its target, repeat:
///      all such rows at once for 4 rounds, then one per round, the lowest index (Murty's rule;
///      block swaps alone can cycle), at most 12 + 8 k rounds. A unilateral row (a bound at 0)
///      whose initial impulse is 0 starts free when v0 violates its target. Exact when it
///      settles;
///   2. otherwise (or with pivoting off) projected Gauss-Seidel from the last pivoting iterate
///      (or the initial impulses) until no impulse changes by more than 1e-12 of the problem's
///      impulse scale (the largest finite bound or impulse) in a sweep, at most max_sweeps
///      sweeps.
/// Rows may be added after a Solve() (AddRow() again, then Solve() again): the solve starts
/// from the impulses of the previous one (JointConstraintSolver adds a stop that other rows'
/// impulses carry a joint across).
///
/// Construction is configuration (throws std::invalid_argument); every other call is noexcept
/// and allocates nothing (fixed-capacity storage).

#include <Eigen/Core>
#include <array>
#include <cstddef>

namespace exo::sim {

/// Most degrees of freedom of a body BoxConstrainedSolver (and JointConstraintSolver,
/// MultiBodyMassMatrix) handle.
inline constexpr int kMaxSolverDofs = 16;
/// Joint-space matrix of at most kMaxSolverDofs rows and columns, no heap.
using DofMatrix =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxSolverDofs, kMaxSolverDofs>;
/// Joint-space vector of at most kMaxSolverDofs entries, no heap.
using DofVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxSolverDofs, 1>;

/// Constant parameters of a BoxConstrainedSolver.
struct BoxSolverParams {
  int max_sweeps = 100;  ///< Gauss-Seidel sweeps at most per Solve(), >= 1
  /// Try the exact pivoting solution first (false: Gauss-Seidel only; for tests).
  bool pivoting = true;
};

/// See the file comment. Use: Factor(M), AddRow() per row, Solve(), impulse() / Velocity();
/// Factor() starts the next problem.
class BoxConstrainedSolver {
 public:
  /// Most rows of one problem (two per joint).
  static constexpr int kMaxRows = 2 * kMaxSolverDofs;

  /// @throws std::invalid_argument when max_sweeps < 1
  explicit BoxConstrainedSolver(const BoxSolverParams& params = {});

  /// Starts a problem on the joint-space mass matrix `m` [kg m^2] (n x n, symmetric, only its
  /// lower triangle is read, 1 <= n <= kMaxSolverDofs): Cholesky factor, no rows, no sweeps.
  /// @returns false when `m` is not positive definite or has a bad size (no problem then)
  bool Factor(const DofMatrix& m) noexcept;

  /// Adds row k = rows() on joint `dof` [0, n) (see the file comment): impulse bounds `lo` <=
  /// `hi` [N m s], target end velocity `target` [rad/s], the joint's velocity without impulses
  /// `v0` [rad/s], and the initial impulse (warm start) `impulse` [N m s], clamped to the bounds.
  /// @returns k, or -1 when there are kMaxRows rows already, `dof` is out of range, two rows
  ///          act on `dof` already, or no problem is factored
  int AddRow(int dof, double lo, double hi, double target, double v0, double impulse) noexcept;

  /// Solves the rows so far (pivoting, then Gauss-Seidel if needed), starting from their current
  /// impulses. @returns false when Gauss-Seidel stopped at max_sweeps before its tolerance (the
  /// impulses are then its last iterate, within the bounds).
  bool Solve() noexcept;

  /// Rows of the current problem.
  [[nodiscard]] int rows() const noexcept { return num_rows_; }
  /// Joints of the current problem (n).
  [[nodiscard]] int dofs() const noexcept { return n_; }
  /// Impulse [N m s] of row `r` [0, rows()) after Solve() (before it: the initial impulse).
  [[nodiscard]] double impulse(int r) const noexcept { return row(r).impulse; }
  /// Gauss-Seidel sweeps since Factor() (0 when pivoting settled every Solve()).
  [[nodiscard]] int sweeps() const noexcept { return sweeps_; }
  /// v0 + (M^-1 S^T p)(dof) [rad/s]: the velocity of joint `dof` [0, n) with the rows' current
  /// impulses applied, starting from `v0` [rad/s] (0 gives the velocity change alone); the
  /// rows' terms are added in row order.
  [[nodiscard]] double Velocity(int dof, double v0) const noexcept;
  /// A(r, c) = (S M^-1 S^T)(r, c) [1/(kg m^2)], rows r, c in [0, rows()).
  [[nodiscard]] double Coupling(int r, int c) const noexcept {
    return coupling_[At(r, kMaxRows, c)];
  }

 private:
  struct Row {
    int dof = 0;
    double lo = 0.0;  // impulse bounds [N m s]
    double hi = 0.0;
    double target = 0.0;  // end velocity aimed at [rad/s]
    double impulse = 0.0;
    int twin = -1;  // the other row on the same joint, or -1
  };
  static constexpr std::size_t kDofs = kMaxSolverDofs;
  static constexpr std::size_t kRows = kMaxRows;

  /// Index of (row, col) in a row-major array of `stride` columns.
  static constexpr std::size_t At(int row, int stride, int col) noexcept {
    return static_cast<std::size_t>(row) * static_cast<std::size_t>(stride) +
           static_cast<std::size_t>(col);
  }
  [[nodiscard]] const Row& row(int r) const noexcept { return rows_[static_cast<std::size_t>(r)]; }
  /// Column `dof` of M^-1 into column `c` of columns_.
  void InverseColumn(int dof, int c) noexcept;
  /// Exact solution by principal pivoting from the current impulses' active set; false when it
  /// does not settle (then the impulses are its last iterate, clamped to the bounds).
  bool SolveActiveSet() noexcept;
  /// Projected Gauss-Seidel from the current impulses; false when it stopped at max_sweeps.
  bool SolveIterative() noexcept;

  BoxSolverParams params_;
  int n_ = 0;  // joints of the current problem; 0: none factored
  int num_rows_ = 0;
  int sweeps_ = 0;
  std::array<double, kDofs * kDofs> chol_{};         // L, row-major, lower
  std::array<double, kDofs> inv_diag_{};             // 1 / L(i, i)
  std::array<double, kRows * kDofs> columns_{};      // per row: its column of M^-1
  std::array<double, kRows * kRows> coupling_{};     // A = S M^-1 S^T, row-major
  std::array<double, kRows * kRows> free_factor_{};  // Cholesky of the free rows' A
  std::array<double, kRows> pivot_impulse_{};        // the pivoting's iterate
  std::array<Row, kRows> rows_{};
  std::array<double, kRows> v0_{};        // rows' joint velocities without impulses [rad/s]
  std::array<double, kRows> velocity_{};  // rows' joint velocities during the iteration
};

}  // namespace exo::sim
