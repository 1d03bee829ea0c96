// BoxConstrainedSolver on its own (no Bullet, no body: this binary links Eigen and the solver's
// source only): random small problems against independent references, namely a brute-force
// enumeration of every active set (which row sits at which bound) solved with Eigen, and the
// complementarity conditions themselves on the Delassus matrix Eigen computes.

#include "exo/sim/box_constrained_solver.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <random>
#include <stdexcept>
#include <vector>

#include "allocation_counter.hpp"

namespace exo::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct TestRow {
  int dof = 0;
  double lo = 0.0;      // [N m s]
  double hi = 0.0;      // [N m s]
  double target = 0.0;  // [rad/s]
  double v0 = 0.0;      // [rad/s]
  double warm = 0.0;    // [N m s]
};

struct Problem {
  DofMatrix m;  // [kg m^2]
  std::vector<TestRow> rows;
};

/// A = S M^-1 S^T by Eigen's own factorisation (independent of the solver's).
Eigen::MatrixXd Delassus(const Problem& p) {
  const Eigen::MatrixXd m = p.m;
  const Eigen::MatrixXd minv = m.llt().solve(Eigen::MatrixXd::Identity(m.rows(), m.cols()));
  const auto k = static_cast<Eigen::Index>(p.rows.size());
  Eigen::MatrixXd a(k, k);
  for (Eigen::Index r = 0; r < k; ++r) {
    for (Eigen::Index c = 0; c < k; ++c) {
      a(r, c) =
          minv(p.rows[static_cast<std::size_t>(r)].dof, p.rows[static_cast<std::size_t>(c)].dof);
    }
  }
  return a;
}

/// A symmetric positive definite n x n mass matrix, entries of order 0.01 .. 1 kg m^2, condition
/// number up to about 1e3.
DofMatrix RandomMassMatrix(int n, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd b(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) b(i, j) = u(rng);
  }
  Eigen::MatrixXd m = 0.3 * b * b.transpose();
  for (int i = 0; i < n; ++i) m(i, i) += 0.01 + 0.05 * (u(rng) + 1.0);
  return m;
}

/// One row of a random kind: bilateral box |p| <= F, unilateral from below (p >= 0) or from
/// above (p <= 0); target and v0 of order 1 rad/s; a warm start that is 0, at a bound or inside.
TestRow RandomRow(int dof, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  TestRow r;
  r.dof = dof;
  const double kind = u(rng);
  if (kind < 0.5) {
    const double f = 0.02 + 0.5 * u(rng);
    r.lo = -f;
    r.hi = f;
  } else if (kind < 0.75) {
    r.lo = 0.0;
    r.hi = kInf;
  } else {
    r.lo = -kInf;
    r.hi = 0.0;
  }
  r.target = 2.0 * u(rng) - 1.0;
  r.v0 = 2.0 * u(rng) - 1.0;
  const double warm = u(rng);
  if (warm < 0.4) {
    r.warm = 0.0;
  } else if (warm < 0.7) {
    r.warm = std::isfinite(r.lo) ? r.lo : r.hi;
  } else {
    r.warm = 0.3 * (2.0 * u(rng) - 1.0);  // clamped to the bounds by AddRow()
  }
  return r;
}

/// k rows on k distinct random joints of n.
Problem RandomProblem(int n, int k, std::mt19937& rng) {
  Problem p;
  p.m = RandomMassMatrix(n, rng);
  std::vector<int> dofs(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) dofs[static_cast<std::size_t>(i)] = i;
  std::shuffle(dofs.begin(), dofs.end(), rng);
  for (int r = 0; r < k; ++r) p.rows.push_back(RandomRow(dofs[static_cast<std::size_t>(r)], rng));
  return p;
}

/// Largest violation of the box-LCP conditions by impulses `p`, in units of `tol`: within the
/// bounds; not at lo => u <= t; not at hi => u >= t, with u = v0 + A p.
double ConditionViolation(const Problem& prob, const Eigen::VectorXd& p, double tol) {
  const Eigen::MatrixXd a = Delassus(prob);
  double worst = 0.0;
  for (std::size_t r = 0; r < prob.rows.size(); ++r) {
    const TestRow& row = prob.rows[r];
    const auto ri = static_cast<Eigen::Index>(r);
    const double u = row.v0 + a.row(ri).dot(p);
    const double pr = p(ri);
    worst = std::max({worst, (row.lo - pr) / tol, (pr - row.hi) / tol});
    const bool at_lo = pr <= row.lo + tol;
    const bool at_hi = pr >= row.hi - tol;
    if (!at_lo) worst = std::max(worst, (u - row.target) / tol);
    if (!at_hi) worst = std::max(worst, (row.target - u) / tol);
  }
  return worst;
}

/// The reference: every assignment of the rows to {at lo, free, at hi} (finite bounds only),
/// the free rows' equations solved by Eigen's LU, kept when it meets the conditions.
/// Returns the solution (unique for a positive definite A), or nothing when none is found.
std::optional<Eigen::VectorXd> BruteForce(const Problem& prob) {
  const Eigen::MatrixXd a = Delassus(prob);
  const auto k = static_cast<int>(prob.rows.size());
  int combos = 1;
  for (int r = 0; r < k; ++r) combos *= 3;
  for (int code = 0; code < combos; ++code) {
    std::vector<int> state(static_cast<std::size_t>(k));  // -1 lo, 0 free, 1 hi
    int c = code;
    bool possible = true;
    for (int r = 0; r < k; ++r) {
      const int s = c % 3 - 1;
      c /= 3;
      state[static_cast<std::size_t>(r)] = s;
      const TestRow& row = prob.rows[static_cast<std::size_t>(r)];
      if ((s < 0 && !std::isfinite(row.lo)) || (s > 0 && !std::isfinite(row.hi))) possible = false;
    }
    if (!possible) continue;
    Eigen::VectorXd p = Eigen::VectorXd::Zero(k);
    std::vector<int> free;
    for (int r = 0; r < k; ++r) {
      const TestRow& row = prob.rows[static_cast<std::size_t>(r)];
      const int s = state[static_cast<std::size_t>(r)];
      if (s == 0) free.push_back(r);
      if (s < 0) p(r) = row.lo;
      if (s > 0) p(r) = row.hi;
    }
    const auto nf = static_cast<Eigen::Index>(free.size());
    if (nf > 0) {
      Eigen::MatrixXd aff(nf, nf);
      Eigen::VectorXd b(nf);
      for (Eigen::Index i = 0; i < nf; ++i) {
        const int ri = free[static_cast<std::size_t>(i)];
        const TestRow& row = prob.rows[static_cast<std::size_t>(ri)];
        b(i) = row.target - row.v0;
        for (int cc = 0; cc < k; ++cc) {
          if (state[static_cast<std::size_t>(cc)] != 0) b(i) -= a(ri, cc) * p(cc);
        }
        for (Eigen::Index j = 0; j < nf; ++j) aff(i, j) = a(ri, free[static_cast<std::size_t>(j)]);
      }
      const Eigen::VectorXd pf = aff.fullPivLu().solve(b);
      for (Eigen::Index i = 0; i < nf; ++i) p(free[static_cast<std::size_t>(i)]) = pf(i);
    }
    if (ConditionViolation(prob, p, 1e-9) <= 1.0) return p;
  }
  return std::nullopt;
}

/// Runs the solver on `prob`; returns the impulses and counts its sweeps into `sweeps`.
Eigen::VectorXd SolveProblem(BoxConstrainedSolver& solver, const Problem& prob, bool& converged,
                             int& sweeps) {
  EXPECT_TRUE(solver.Factor(prob.m));
  for (const TestRow& r : prob.rows) {
    EXPECT_GE(solver.AddRow(r.dof, r.lo, r.hi, r.target, r.v0, r.warm), 0);
  }
  converged = solver.Solve();
  sweeps = solver.sweeps();
  Eigen::VectorXd p(static_cast<Eigen::Index>(prob.rows.size()));
  for (int r = 0; r < solver.rows(); ++r) p(r) = solver.impulse(r);
  return p;
}

// Pivoting (from warm starts of every kind) against the enumeration of all 3^k active sets on
// 1 to 6 joints with 1 to 5 rows of mixed kinds: the same impulses, to round-off.
TEST(BoxConstrainedSolverTest, MatchesBruteForceEnumerationOfActiveSets) {
  std::mt19937 rng(7);
  BoxConstrainedSolver solver;
  double worst = 0.0;
  int settled = 0, problems = 0, at_bounds = 0;
  for (int s = 0; s < 600; ++s) {
    const int n = 1 + s % 6;
    const int k = 1 + (s / 6) % std::min(n, 5);
    const Problem prob = RandomProblem(n, k, rng);
    const std::optional<Eigen::VectorXd> ref = BruteForce(prob);
    ASSERT_TRUE(ref.has_value()) << "problem " << s;
    bool converged = false;
    int sweeps = 0;
    const Eigen::VectorXd p = SolveProblem(solver, prob, converged, sweeps);
    EXPECT_TRUE(converged);
    ++problems;
    if (sweeps == 0) ++settled;
    for (int r = 0; r < k; ++r) {
      const TestRow& row = prob.rows[static_cast<std::size_t>(r)];
      if ((*ref)(r) == row.lo || (*ref)(r) == row.hi) ++at_bounds;
    }
    worst = std::max(worst, (p - *ref).cwiseAbs().maxCoeff() / (1.0 + ref->cwiseAbs().maxCoeff()));
  }
  std::printf("%d problems: %d exact by pivoting, %d rows at a bound; worst |p - p_ref| %.3g\n",
              problems, settled, at_bounds, worst);
  EXPECT_GT(at_bounds, 300);  // the problems do exercise the bounds
  EXPECT_EQ(settled, problems);
  // Both exact; A's condition number up to ~1e3, round-off ~1e-16 x 1e3. Bound 1e-10.
  EXPECT_LT(worst, 1e-10);
}

// Gauss-Seidel alone (pivoting off) converges to the same solution, within its tolerance.
TEST(BoxConstrainedSolverTest, GaussSeidelAloneReachesTheSameSolution) {
  std::mt19937 rng(8);
  BoxSolverParams params;
  params.pivoting = false;
  params.max_sweeps = 100000;
  BoxConstrainedSolver solver(params);
  double worst = 0.0;
  int max_sweeps = 0;
  for (int s = 0; s < 300; ++s) {
    const int n = 1 + s % 6;
    const int k = 1 + (s / 6) % std::min(n, 5);
    const Problem prob = RandomProblem(n, k, rng);
    const std::optional<Eigen::VectorXd> ref = BruteForce(prob);
    ASSERT_TRUE(ref.has_value());
    bool converged = false;
    int sweeps = 0;
    const Eigen::VectorXd p = SolveProblem(solver, prob, converged, sweeps);
    EXPECT_TRUE(converged);
    max_sweeps = std::max(max_sweeps, sweeps);
    worst = std::max(worst, (p - *ref).cwiseAbs().maxCoeff() / (1.0 + ref->cwiseAbs().maxCoeff()));
  }
  std::printf("Gauss-Seidel: up to %d sweeps, worst |p - p_ref| %.3g\n", max_sweeps, worst);
  // It stops when no impulse changes by 1e-12 of the scale per sweep; the remaining error is
  // that step times the condition number (~1e3). Bound 1e-7.
  EXPECT_LT(worst, 1e-7);
}

// Two rows on one joint (a friction box and a stop, as JointConstraintSolver poses them), among
// others: A is singular, the impulses split is not unique, the conditions still hold row by row
// and the earlier (box) row sits at a bound whenever the stop pushes.
TEST(BoxConstrainedSolverTest, TwoRowsOnOneJointMeetTheConditions) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  BoxConstrainedSolver solver;
  double worst = 0.0;
  int pushing = 0, settled = 0;
  for (int s = 0; s < 400; ++s) {
    const int n = 2 + s % 5;
    Problem prob = RandomProblem(n, 1 + s % (n - 1), rng);
    // A friction box on the joint of row 0 first, then a stop on it after the others.
    TestRow box = prob.rows[0];
    box.lo = -(0.02 + 0.5 * u(rng));
    box.hi = -box.lo;
    box.warm = u(rng) < 0.5 ? 0.0 : box.hi;
    prob.rows[0].lo = u(rng) < 0.5 ? 0.0 : -kInf;
    prob.rows[0].hi = prob.rows[0].lo == 0.0 ? kInf : 0.0;
    prob.rows[0].warm = 0.0;
    TestRow stop = prob.rows[0];
    stop.target = 2.0 * u(rng) - 1.0;
    prob.rows.erase(prob.rows.begin());
    prob.rows.insert(prob.rows.begin(), box);
    prob.rows.push_back(stop);
    bool converged = false;
    int sweeps = 0;
    const Eigen::VectorXd p = SolveProblem(solver, prob, converged, sweeps);
    EXPECT_TRUE(converged);
    if (sweeps == 0) ++settled;
    worst = std::max(worst, ConditionViolation(prob, p, 1e-9 * (1.0 + p.cwiseAbs().maxCoeff())));
    const double stop_p = p(p.size() - 1);
    if (stop_p != 0.0) {
      ++pushing;
      EXPECT_TRUE(p(0) == box.lo || p(0) == box.hi) << "problem " << s << ": " << p(0);
    }
  }
  std::printf(
      "400 problems with two rows on a joint: the stop pushes in %d, %d exact by "
      "pivoting; worst violation %.3g (round-off units)\n",
      pushing, settled, worst);
  EXPECT_GT(pushing, 50);
  EXPECT_LE(worst, 1.0);
}

// The warm start only chooses the first active set: from any warm start the answer is the same.
TEST(BoxConstrainedSolverTest, WarmStartDoesNotChangeTheSolution) {
  std::mt19937 rng(10);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  BoxConstrainedSolver solver;
  double worst = 0.0;
  for (int s = 0; s < 200; ++s) {
    Problem prob = RandomProblem(6, 1 + s % 6, rng);
    bool converged = false;
    int sweeps = 0;
    const Eigen::VectorXd first = SolveProblem(solver, prob, converged, sweeps);
    for (TestRow& r : prob.rows) r.warm = u(rng);
    const Eigen::VectorXd second = SolveProblem(solver, prob, converged, sweeps);
    worst = std::max(worst,
                     (first - second).cwiseAbs().maxCoeff() / (1.0 + first.cwiseAbs().maxCoeff()));
  }
  EXPECT_LT(worst, 1e-12);
}

// A row added after a Solve() (as JointConstraintSolver adds a stop that other rows carry a
// joint to) is solved with the rest: the same answer as all rows at once; and Velocity() is
// v0 + M^-1 S^T p.
TEST(BoxConstrainedSolverTest, RowAddedAfterASolveIsSolvedWithTheRest) {
  std::mt19937 rng(11);
  BoxConstrainedSolver solver;
  double worst = 0.0, worst_velocity = 0.0;
  for (int s = 0; s < 200; ++s) {
    const int n = 2 + s % 5;
    const Problem prob = RandomProblem(n, 2 + s % (n - 1), rng);
    const std::optional<Eigen::VectorXd> ref = BruteForce(prob);
    ASSERT_TRUE(ref.has_value());
    ASSERT_TRUE(solver.Factor(prob.m));
    const auto k = static_cast<int>(prob.rows.size());
    for (int r = 0; r + 1 < k; ++r) {
      const TestRow& row = prob.rows[static_cast<std::size_t>(r)];
      solver.AddRow(row.dof, row.lo, row.hi, row.target, row.v0, row.warm);
    }
    EXPECT_TRUE(solver.Solve());
    const TestRow& last = prob.rows.back();
    EXPECT_EQ(solver.AddRow(last.dof, last.lo, last.hi, last.target, last.v0, 0.0), k - 1);
    EXPECT_TRUE(solver.Solve());
    Eigen::VectorXd p(k);
    for (int r = 0; r < k; ++r) p(r) = solver.impulse(r);
    worst = std::max(worst, (p - *ref).cwiseAbs().maxCoeff() / (1.0 + ref->cwiseAbs().maxCoeff()));
    // Velocity() against Eigen: M^-1 S^T p.
    Eigen::VectorXd generalised = Eigen::VectorXd::Zero(n);
    for (int r = 0; r < k; ++r) generalised(prob.rows[static_cast<std::size_t>(r)].dof) += p(r);
    const Eigen::VectorXd dv = Eigen::MatrixXd(prob.m).llt().solve(generalised);
    for (int i = 0; i < n; ++i) {
      worst_velocity =
          std::max(worst_velocity, std::abs(solver.Velocity(i, 0.25) - (0.25 + dv(i))));
    }
  }
  EXPECT_LT(worst, 1e-10);
  EXPECT_LT(worst_velocity, 1e-10);
}

TEST(BoxConstrainedSolverTest, RefusesBadMatricesAndRows) {
  BoxConstrainedSolver solver;
  EXPECT_EQ(solver.AddRow(0, -1.0, 1.0, 0.0, 0.0, 0.0), -1);  // nothing factored
  DofMatrix indefinite(2, 2);
  indefinite << 1.0, 2.0, 2.0, 1.0;
  EXPECT_FALSE(solver.Factor(indefinite));
  DofMatrix nan = DofMatrix::Identity(2, 2);
  nan(1, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(solver.Factor(nan));
  EXPECT_FALSE(solver.Factor(DofMatrix(2, 3)));
  EXPECT_FALSE(solver.Factor(DofMatrix(0, 0)));
  EXPECT_EQ(solver.AddRow(0, -1.0, 1.0, 0.0, 0.0, 0.0), -1);
  ASSERT_TRUE(solver.Factor(DofMatrix::Identity(2, 2)));
  EXPECT_EQ(solver.AddRow(2, -1.0, 1.0, 0.0, 0.0, 0.0), -1);  // no joint 2
  EXPECT_EQ(solver.AddRow(1, -1.0, 1.0, 0.0, 0.0, 0.0), 0);
  EXPECT_EQ(solver.AddRow(1, 0.0, kInf, 0.0, 0.0, 0.0), 1);
  EXPECT_EQ(solver.AddRow(1, 0.0, kInf, 0.0, 0.0, 0.0), -1);  // a third row on joint 1
  EXPECT_EQ(solver.rows(), 2);
  BoxSolverParams bad;
  bad.max_sweeps = 0;
  EXPECT_THROW(BoxConstrainedSolver{bad}, std::invalid_argument);
}

// Factor(), AddRow(), Solve() and Velocity() allocate nothing (the fixed-capacity storage is
// the solver's own), for pivoting and for Gauss-Seidel.
TEST(BoxConstrainedSolverTest, SolvesWithoutAllocating) {
  std::mt19937 rng(12);
  std::vector<Problem> problems;
  for (int s = 0; s < 20; ++s) problems.push_back(RandomProblem(kMaxSolverDofs, 1 + s % 16, rng));
  BoxConstrainedSolver pivoting;
  BoxSolverParams gs_params;
  gs_params.pivoting = false;
  BoxConstrainedSolver gauss_seidel(gs_params);
  double sink = 0.0;
  const long before = exo::test::AllocationCount();
  for (BoxConstrainedSolver* solver : {&pivoting, &gauss_seidel}) {
    for (const Problem& prob : problems) {
      if (!solver->Factor(prob.m)) continue;
      for (const TestRow& r : prob.rows) solver->AddRow(r.dof, r.lo, r.hi, r.target, r.v0, r.warm);
      sink += solver->Solve() ? 1.0 : 0.0;
      sink += solver->Velocity(0, 0.0) + solver->impulse(0);
    }
  }
  EXPECT_EQ(exo::test::AllocationCount() - before, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace exo::sim
