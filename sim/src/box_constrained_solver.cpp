#include "exo/sim/box_constrained_solver.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace exo::sim {

BoxConstrainedSolver::BoxConstrainedSolver(const BoxSolverParams& params) : params_(params) {
  if (params_.max_sweeps < 1) {
    throw std::invalid_argument("box-constrained solver: max_sweeps must be >= 1");
  }
}

bool BoxConstrainedSolver::Factor(const DofMatrix& m) noexcept {
  n_ = 0;
  num_rows_ = 0;
  sweeps_ = 0;
  const int n = static_cast<int>(m.rows());
  if (n < 1 || n > kMaxSolverDofs || m.cols() != n) return false;
  for (int j = 0; j < n; ++j) {
    double* lj = &chol_[At(j, kMaxSolverDofs, 0)];
    double d = m(j, j);
    for (int p = 0; p < j; ++p) d -= lj[p] * lj[p];
    if (!(d > 0.0)) return false;  // not positive definite (or NaN)
    const double l = std::sqrt(d);
    lj[j] = l;
    const double inv = 1.0 / l;
    inv_diag_[static_cast<std::size_t>(j)] = inv;
    for (int i = j + 1; i < n; ++i) {
      double* li = &chol_[At(i, kMaxSolverDofs, 0)];
      double s = m(i, j);
      for (int p = 0; p < j; ++p) s -= li[p] * lj[p];
      li[j] = s * inv;
    }
  }
  n_ = n;
  return true;
}

int BoxConstrainedSolver::AddRow(int dof, double lo, double hi, double target, double v0,
                                 double impulse) noexcept {
  if (n_ == 0 || num_rows_ >= kMaxRows || dof < 0 || dof >= n_) return -1;
  const int k = num_rows_;
  int twin = -1;
  for (int f = 0; f < k; ++f) {  // a row already on this joint
    if (rows_[static_cast<std::size_t>(f)].dof != dof) continue;
    if (twin >= 0) return -1;  // two already
    twin = f;
  }
  Row& r = rows_[static_cast<std::size_t>(k)];
  r.dof = dof;
  r.lo = lo;
  r.hi = hi;
  r.target = target;
  r.impulse = std::clamp(impulse, lo, hi);
  r.twin = twin;
  if (twin >= 0) rows_[static_cast<std::size_t>(twin)].twin = k;
  // Its column of M^-1, its coupling A = S M^-1 S^T with the rows so far, its velocity without
  // impulses.
  InverseColumn(dof, k);
  for (int c = 0; c <= k; ++c) {
    const int dof_c = rows_[static_cast<std::size_t>(c)].dof;
    coupling_[At(k, kMaxRows, c)] = columns_[At(c, kMaxSolverDofs, dof)];
    coupling_[At(c, kMaxRows, k)] = columns_[At(k, kMaxSolverDofs, dof_c)];
  }
  v0_[static_cast<std::size_t>(k)] = v0;
  num_rows_ = k + 1;
  return k;
}

bool BoxConstrainedSolver::Solve() noexcept {
  return (params_.pivoting && SolveActiveSet()) || SolveIterative();
}

double BoxConstrainedSolver::Velocity(int dof, double v0) const noexcept {
  double v = v0;
  for (int r = 0; r < num_rows_; ++r) {
    v += columns_[At(r, kMaxSolverDofs, dof)] * rows_[static_cast<std::size_t>(r)].impulse;
  }
  return v;
}

void BoxConstrainedSolver::InverseColumn(int dof, int c) noexcept {
  const int n = n_;
  // L y = e_dof (y_i = 0 above dof), then L^T x = y. chol_ row i holds L(i, 0..i).
  std::array<double, kMaxSolverDofs> y{};
  for (int i = dof; i < n; ++i) {
    const double* li = &chol_[At(i, kMaxSolverDofs, 0)];
    double s = i == dof ? 1.0 : 0.0;
    for (int p = dof; p < i; ++p) s -= li[p] * y[static_cast<std::size_t>(p)];
    y[static_cast<std::size_t>(i)] = s * inv_diag_[static_cast<std::size_t>(i)];
  }
  double* x = &columns_[At(c, kMaxSolverDofs, 0)];
  for (int i = n - 1; i >= 0; --i) {
    double s = y[static_cast<std::size_t>(i)];
    for (int p = i + 1; p < n; ++p) s -= chol_[At(p, kMaxSolverDofs, i)] * x[p];
    x[i] = s * inv_diag_[static_cast<std::size_t>(i)];
  }
}

bool BoxConstrainedSolver::SolveActiveSet() noexcept {
  const int k = num_rows_;
  // Principal pivoting on the rows' k x k problem A p = target - v0 (A = S M^-1 S^T, v0 the
  // velocities without impulses): guess which rows sit at a bound (from the warm start), solve
  // the free rows exactly, move a free row that leaves its bounds onto it and free a bound row
  // whose velocity is on the wrong side of its target; repeat. The first kBlockRounds rounds
  // swap every infeasible row at once (fast from a good guess, but it can cycle: friction rows
  // stepping lo -> free -> hi -> ... were seen in a review's 19 200 random solves); after that
  // only the infeasible row of lowest index per round (Murty's least-index rule, which ends for
  // the positive definite A of independent rows). Exact when it settles (p_ holds the result);
  // returns false when it does not within its rounds or the free rows are dependent (two rows
  // on one joint, both free), and the caller iterates from the last iterate instead.
  constexpr int kBlockRounds = 4;
  const int rounds = kBlockRounds + 8 + 8 * k;
  std::array<signed char, kMaxRows> state{};  // -1 at lo, 0 free, +1 at hi
  for (int r = 0; r < k; ++r) {
    const Row& row = rows_[static_cast<std::size_t>(r)];
    const double v = v0_[static_cast<std::size_t>(r)];
    signed char st = 0;
    if (row.impulse <= row.lo) {
      // A unilateral row with no impulse yet (at its bound 0) starts free when v0 violates it.
      st = (row.lo == 0.0 && v < row.target) ? 0 : -1;
    } else if (row.impulse >= row.hi) {
      st = (row.hi == 0.0 && v > row.target) ? 0 : 1;
    }
    state[static_cast<std::size_t>(r)] = st;
  }
  std::array<double, kMaxRows>& p = pivot_impulse_;
  for (int r = 0; r < k; ++r)
    p[static_cast<std::size_t>(r)] = rows_[static_cast<std::size_t>(r)].impulse;
  std::array<int, kMaxRows> free_rows{};
  std::array<double, kMaxRows> rhs{};
  std::array<double, kRows* kRows>& f = free_factor_;  // Cholesky of A_FF, row-major
  for (int round = 0; round < rounds; ++round) {
    const bool block = round < kBlockRounds;
    // Two rows on one joint cannot both be free (their columns are equal): with the later one
    // free, the joint moves at its target and the earlier one sits at the bound that pushes
    // towards its own target (a drive's friction against the joint's stop).
    for (int r = 0; r < k; ++r) {
      const Row& row = rows_[static_cast<std::size_t>(r)];
      if (row.twin < r) continue;  // no twin, or the later row of the pair
      if (state[static_cast<std::size_t>(r)] == 0 &&
          state[static_cast<std::size_t>(row.twin)] == 0) {
        state[static_cast<std::size_t>(r)] =
            row.target >= rows_[static_cast<std::size_t>(row.twin)].target ? 1 : -1;
      }
    }
    int nf = 0;
    for (int r = 0; r < k; ++r) {
      const Row& row = rows_[static_cast<std::size_t>(r)];
      const signed char st = state[static_cast<std::size_t>(r)];
      if (st == 0) {
        free_rows[static_cast<std::size_t>(nf++)] = r;
      } else {
        p[static_cast<std::size_t>(r)] = st < 0 ? row.lo : row.hi;
      }
    }
    // rhs_F = target_F - v0_F - A_FC p_C; factor A_FF.
    for (int a = 0; a < nf; ++a) {
      const int r = free_rows[static_cast<std::size_t>(a)];
      const double* ar = &coupling_[At(r, kMaxRows, 0)];
      double b = rows_[static_cast<std::size_t>(r)].target - v0_[static_cast<std::size_t>(r)];
      for (int c = 0; c < k; ++c) {
        if (state[static_cast<std::size_t>(c)] != 0) b -= ar[c] * p[static_cast<std::size_t>(c)];
      }
      rhs[static_cast<std::size_t>(a)] = b;
    }
    const int stride = kMaxRows;
    for (int j = 0; j < nf; ++j) {
      const int rj = free_rows[static_cast<std::size_t>(j)];
      double* lj = &f[At(j, stride, 0)];
      const double ajj = coupling_[At(rj, stride, rj)];
      double d = ajj;
      for (int q = 0; q < j; ++q) d -= lj[q] * lj[q];
      if (!(d > 1e-9 * ajj)) return false;  // dependent free rows
      const double l = std::sqrt(d);
      lj[j] = l;
      for (int i = j + 1; i < nf; ++i) {
        const int ri = free_rows[static_cast<std::size_t>(i)];
        double* li = &f[At(i, stride, 0)];
        double s = coupling_[At(ri, stride, rj)];
        for (int q = 0; q < j; ++q) s -= li[q] * lj[q];
        li[j] = s / l;
      }
    }
    for (int i = 0; i < nf; ++i) {  // forward
      const double* li = &f[At(i, stride, 0)];
      double s = rhs[static_cast<std::size_t>(i)];
      for (int q = 0; q < i; ++q) s -= li[q] * rhs[static_cast<std::size_t>(q)];
      rhs[static_cast<std::size_t>(i)] = s / li[i];
    }
    for (int i = nf - 1; i >= 0; --i) {  // backward
      double s = rhs[static_cast<std::size_t>(i)];
      for (int q = i + 1; q < nf; ++q) {
        s -= f[At(q, stride, i)] * rhs[static_cast<std::size_t>(q)];
      }
      rhs[static_cast<std::size_t>(i)] = s / f[At(i, stride, i)];
    }
    for (int a = 0; a < nf; ++a) {
      p[static_cast<std::size_t>(free_rows[static_cast<std::size_t>(a)])] =
          rhs[static_cast<std::size_t>(a)];
    }
    // Check: free rows inside their bounds, bound rows on the permitted side (at lo the
    // impulse cannot decrease, so the velocity may not be below its target; at hi not above).
    bool settled = true;
    for (int r = 0; r < k; ++r) {
      const Row& row = rows_[static_cast<std::size_t>(r)];
      signed char& st = state[static_cast<std::size_t>(r)];
      const double pr = p[static_cast<std::size_t>(r)];
      signed char next = st;
      if (st == 0) {
        if (pr < row.lo) next = -1;
        if (pr > row.hi) next = 1;
      } else {
        const double* ar = &coupling_[At(r, stride, 0)];
        double v = v0_[static_cast<std::size_t>(r)];
        double magnitude = std::abs(v) + std::abs(row.target);  // round-off scale of v
        for (int c = 0; c < k; ++c) {
          const double term = ar[c] * p[static_cast<std::size_t>(c)];
          v += term;
          magnitude += std::abs(term);
        }
        const double tol = 1e-12 * (magnitude + 1e-9);
        if ((st < 0 && v < row.target - tol) || (st > 0 && v > row.target + tol)) next = 0;
      }
      if (next != st) {
        st = next;
        settled = false;
        if (!block) break;  // least index: one swap per round
      }
    }
    if (settled) {
      for (int r = 0; r < k; ++r) {
        rows_[static_cast<std::size_t>(r)].impulse = p[static_cast<std::size_t>(r)];
      }
      return true;
    }
  }
  // Not settled: the iteration starts from the last iterate, clamped to the bounds.
  for (int r = 0; r < k; ++r) {
    Row& row = rows_[static_cast<std::size_t>(r)];
    row.impulse = std::clamp(p[static_cast<std::size_t>(r)], row.lo, row.hi);
  }
  return false;
}

bool BoxConstrainedSolver::SolveIterative() noexcept {
  const int k = num_rows_;
  // Projected Gauss-Seidel from the current impulses until no impulse changes by more than
  // 1e-12 of the impulse scale in a sweep.
  const int stride = kMaxRows;
  double scale = 0.0;
  for (int r = 0; r < k; ++r) {
    const Row& row = rows_[static_cast<std::size_t>(r)];
    if (std::isfinite(row.hi)) scale = std::max(scale, row.hi);
    if (std::isfinite(row.lo)) scale = std::max(scale, -row.lo);
    const double* ar = &coupling_[At(r, stride, 0)];
    double v = v0_[static_cast<std::size_t>(r)];
    for (int c = 0; c < k; ++c) v += ar[c] * rows_[static_cast<std::size_t>(c)].impulse;
    velocity_[static_cast<std::size_t>(r)] = v;
  }
  for (int sweep = 0; sweep < params_.max_sweeps; ++sweep) {
    double largest = 0.0;
    for (int r = 0; r < k; ++r) {
      Row& row = rows_[static_cast<std::size_t>(r)];
      const double* ar = &coupling_[At(r, stride, 0)];
      const double p =
          std::clamp(row.impulse + (row.target - velocity_[static_cast<std::size_t>(r)]) / ar[r],
                     row.lo, row.hi);
      const double change = p - row.impulse;
      if (change == 0.0) continue;
      row.impulse = p;
      // A is symmetric: column r of A is row r.
      for (int c = 0; c < k; ++c) velocity_[static_cast<std::size_t>(c)] += ar[c] * change;
      largest = std::max(largest, std::abs(change));
      scale = std::max(scale, std::abs(p));
    }
    sweeps_ += 1;
    if (largest <= 1e-12 * scale) return true;
  }
  return false;
}

}  // namespace exo::sim
