#include "exo/sim/joint_constraint_solver.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "exo/sim/joint_drive_model.hpp"

namespace exo::sim {
namespace {

constexpr int kMaxLinks = 2 * kMaxSolverDofs;

/// Index of (row, col) in a row-major array of `stride` columns.
[[gnu::always_inline]] inline std::size_t At(int row, int stride, int col) {
  return static_cast<std::size_t>(row) * static_cast<std::size_t>(stride) +
         static_cast<std::size_t>(col);
}

/// 3-vector and row-major 3x3 matrix of plain doubles: the composite-rigid-body pass below runs
/// on these small fixed sizes with hand-written loops (at -O2 Eigen's 3x3 types cost about
/// three times the instructions here).
using Vec3 = std::array<double, 3>;
using Mat3 = std::array<double, 9>;

[[gnu::always_inline]] inline Vec3 ToVec3(const btVector3& v) { return {v.x(), v.y(), v.z()}; }
[[gnu::always_inline]] inline double Dot(const Vec3& a, const Vec3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
[[gnu::always_inline]] inline Vec3 Cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
/// I v for a symmetric I stored as (xx, yy, zz, xy, xz, yz).
using Sym3 = std::array<double, 6>;
[[gnu::always_inline]] inline Vec3 MulSym(const Sym3& i, const Vec3& v) {
  return {i[0] * v[0] + i[3] * v[1] + i[4] * v[2], i[3] * v[0] + i[1] * v[1] + i[5] * v[2],
          i[4] * v[0] + i[5] * v[1] + i[2] * v[2]};
}

/// Spatial inertia of a rigid body (or a subtree) about the frame origin O, in that frame's
/// axes: mass m [kg], first moment h = m c [kg m] (c the centre of mass), rotational inertia
/// about O [kg m^2]. As a 6x6 matrix on motion vectors [w; v_O]: [I, [h]x; [h]x^T, m 1].
/// (No member initialisers: MultiBodyMassMatrix writes every entry it reads.)
struct SpatialInertia {
  double mass;
  Vec3 h;
  Sym3 rot;
};

}  // namespace

void MultiBodyMassMatrix(const btMultiBody& body, DofMatrix& m) noexcept {
  const int n = body.getNumDofs();
  const int links = body.getNumLinks();
  if (n > kMaxSolverDofs || links > kMaxLinks) {
    m.resize(0, 0);
    return;
  }
  m.setZero(n, n);
  // Everything in one frame fixed to the base (M does not depend on where the base is):
  // R_i rotates link i's axes into it, p_i is link i's origin (its centre of mass) in it.
  // m_cachedRotParentToThis rotates parent axes into the link's (E_i), m_cachedRVector is the
  // parent-origin-to-link-origin vector in the link's axes (t_i): R_i = R_parent E_i^T,
  // p_i = p_parent + R_i t_i. Link i's inertia about the origin: I = R_i diag(J) R_i^T +
  // m ((p.p) 1 - p p^T), h = m p; composites are then plain sums over subtrees, and with the
  // motion subspaces in the same frame, S_i = [R_i a; R_i b + p_i x R_i a], the
  // composite-rigid-body entries are M_ij = S_j . (I^c_i S_i) for j = i and its ancestors.
  struct Frame {
    Mat3 r;  // row-major
    Vec3 p;
  };
  // Entries 0..links-1 are written before they are read; no zero fill (a third of the cost).
  // NOLINTBEGIN(cppcoreguidelines-pro-type-member-init)
  std::array<Frame, kMaxLinks> frame;
  std::array<SpatialInertia, kMaxLinks> composite;
  std::array<std::array<Vec3, 2>, kMaxLinks> axis;  // S_i = [w; v]
  // NOLINTEND(cppcoreguidelines-pro-type-member-init)
  for (int i = 0; i < links; ++i) {
    const btMultibodyLink& l = body.getLink(i);
    const btMatrix3x3 e(l.m_cachedRotParentToThis);
    Frame& f = frame[static_cast<std::size_t>(i)];
    if (l.m_parent < 0) {
      for (int a = 0; a < 3; ++a) {
        for (int c = 0; c < 3; ++c) f.r[At(a, 3, c)] = e[c][a];
      }
      f.p = {0.0, 0.0, 0.0};
    } else {
      const Frame& pf = frame[static_cast<std::size_t>(l.m_parent)];
      for (int a = 0; a < 3; ++a) {  // R = R_parent E^T: R(a, c) = sum_k Rp(a, k) E(c, k)
        for (int c = 0; c < 3; ++c) {
          f.r[At(a, 3, c)] = pf.r[At(a, 3, 0)] * e[c][0] + pf.r[At(a, 3, 1)] * e[c][1] +
                             pf.r[At(a, 3, 2)] * e[c][2];
        }
      }
      f.p = pf.p;
    }
    const Vec3 t = ToVec3(l.m_cachedRVector);
    const Mat3& r = f.r;
    for (std::size_t a = 0; a < 3; ++a) {
      f.p[a] += r[3 * a] * t[0] + r[3 * a + 1] * t[1] + r[3 * a + 2] * t[2];
    }
    const Vec3 j = ToVec3(l.m_inertiaLocal);
    const auto rot = [&](std::size_t a, std::size_t b) {  // (R diag(J) R^T)(a, b)
      return r[3 * a] * j[0] * r[3 * b] + r[3 * a + 1] * j[1] * r[3 * b + 1] +
             r[3 * a + 2] * j[2] * r[3 * b + 2];
    };
    const double mass = l.m_mass;
    const Vec3& p = f.p;
    const double pp = Dot(p, p);
    SpatialInertia& c = composite[static_cast<std::size_t>(i)];
    c.mass = mass;
    c.h = {mass * p[0], mass * p[1], mass * p[2]};
    c.rot = {rot(0, 0) + mass * (pp - p[0] * p[0]), rot(1, 1) + mass * (pp - p[1] * p[1]),
             rot(2, 2) + mass * (pp - p[2] * p[2]), rot(0, 1) - mass * p[0] * p[1],
             rot(0, 2) - mass * p[0] * p[2],        rot(1, 2) - mass * p[1] * p[2]};
    const Vec3 a = ToVec3(l.m_axes[0].m_topVec);
    const Vec3 b = ToVec3(l.m_axes[0].m_bottomVec);
    Vec3 w{}, v{};
    for (std::size_t k = 0; k < 3; ++k) {
      w[k] = r[3 * k] * a[0] + r[3 * k + 1] * a[1] + r[3 * k + 2] * a[2];
      v[k] = r[3 * k] * b[0] + r[3 * k + 1] * b[1] + r[3 * k + 2] * b[2];
    }
    const Vec3 pw = Cross(p, w);
    axis[static_cast<std::size_t>(i)] = {w, Vec3{v[0] + pw[0], v[1] + pw[1], v[2] + pw[2]}};
  }
  // Composite inertias, leaves first (Bullet numbers parents before children).
  for (int i = links - 1; i >= 0; --i) {
    const int parent = body.getLink(i).m_parent;
    if (parent < 0) continue;
    const SpatialInertia& c = composite[static_cast<std::size_t>(i)];
    SpatialInertia& pc = composite[static_cast<std::size_t>(parent)];
    pc.mass += c.mass;
    for (std::size_t k = 0; k < 3; ++k) pc.h[k] += c.h[k];
    for (std::size_t k = 0; k < 6; ++k) pc.rot[k] += c.rot[k];
  }
  for (int i = 0; i < links; ++i) {
    const btMultibodyLink& li = body.getLink(i);
    if (li.m_dofCount != 1) continue;
    const int di = li.m_dofOffset;
    const SpatialInertia& c = composite[static_cast<std::size_t>(i)];
    const Vec3& w = axis[static_cast<std::size_t>(i)][0];
    const Vec3& v = axis[static_cast<std::size_t>(i)][1];
    // F = I^c S = [I w + h x v; m v - h x w]
    Vec3 torque = MulSym(c.rot, w);
    const Vec3 hv = Cross(c.h, v);
    const Vec3 hw = Cross(c.h, w);
    Vec3 force{};
    for (std::size_t k = 0; k < 3; ++k) {
      torque[k] += hv[k];
      force[k] = c.mass * v[k] - hw[k];
    }
    for (int j = i; j >= 0; j = body.getLink(j).m_parent) {
      const btMultibodyLink& lj = body.getLink(j);
      if (lj.m_dofCount != 1) continue;
      const double mij = Dot(axis[static_cast<std::size_t>(j)][0], torque) +
                         Dot(axis[static_cast<std::size_t>(j)][1], force);
      m(di, lj.m_dofOffset) = mij;
      m(lj.m_dofOffset, di) = mij;
    }
  }
}

JointConstraintSolver::JointConstraintSolver(btMultiBody& body,
                                             std::vector<JointDriveModel*> drives,
                                             std::vector<JointStop> stops,
                                             const JointSolverParams& params)
    : body_(&body), drives_(std::move(drives)), stops_(std::move(stops)), params_(params) {
  const int n = body.getNumDofs();
  if (n > kMaxSolverDofs || body.getNumLinks() > kMaxLinks) {
    throw std::runtime_error("joint solver: the body has " + std::to_string(n) + " dofs and " +
                             std::to_string(body.getNumLinks()) + " links (at most " +
                             std::to_string(kMaxSolverDofs) + " and " + std::to_string(kMaxLinks) +
                             ")");
  }
  if (params_.max_sweeps < 1) throw std::runtime_error("joint solver: max_sweeps must be >= 1");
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
    Row& r = rows_[static_cast<std::size_t>(k++)];
    r.dof = drive_dof_[i];
    r.lo = -limit;
    r.hi = limit;
    r.target = d.stick_target_velocity();
    r.impulse = std::clamp(drive_warm_[i], -limit, limit);
    r.drive = static_cast<int>(i);
    r.stop = -1;
    r.twin = -1;
  }
  for (std::size_t i = 0; i < stops_.size(); ++i) {
    stop_row_[i] = -1;
    // The velocity after the applied forces predicts the crossing.
    if (!AddStopRow(static_cast<int>(i), body_->getJointVel(stops_[i].link), dt, k)) {
      stop_impulse_[i] = 0.0;
    }
  }
  return k;
}

bool JointConstraintSolver::AddStopRow(int stop, double velocity, double dt, int& k) noexcept {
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
  Row& r = rows_[static_cast<std::size_t>(k)];
  r.dof = stop_dof_[static_cast<std::size_t>(stop)];
  r.lo = lo;
  r.hi = hi;
  r.target = target;
  // A stop that changed sides starts at 0.
  r.impulse = std::clamp(stop_impulse_[static_cast<std::size_t>(stop)], lo, hi);
  r.drive = -1;
  r.stop = stop;
  r.twin = -1;
  for (int f = 0; f < k; ++f) {  // the drive's friction row on the same joint, if any
    Row& other = rows_[static_cast<std::size_t>(f)];
    if (other.drive >= 0 && other.dof == r.dof) {
      r.twin = f;
      other.twin = k;
    }
  }
  stop_row_[static_cast<std::size_t>(stop)] = k;
  ++k;
  ++num_stop_rows_;
  return true;
}

void JointConstraintSolver::PrepareRow(int n, int r) noexcept {
  const int dof = rows_[static_cast<std::size_t>(r)].dof;
  InverseColumn(n, dof, r);
  for (int c = 0; c <= r; ++c) {
    const int dof_c = rows_[static_cast<std::size_t>(c)].dof;
    coupling_[At(r, kMaxRows, c)] = columns_[At(c, kMaxSolverDofs, dof)];
    coupling_[At(c, kMaxRows, r)] = columns_[At(r, kMaxSolverDofs, dof_c)];
  }
  v0_[static_cast<std::size_t>(r)] = body_->getVelocityVector()[6 + dof];
}

bool JointConstraintSolver::Factor(int n) noexcept {
  for (int j = 0; j < n; ++j) {
    double* lj = &chol_[At(j, kMaxSolverDofs, 0)];
    double d = mass_(j, j);
    for (int p = 0; p < j; ++p) d -= lj[p] * lj[p];
    if (!(d > 0.0)) return false;
    const double l = std::sqrt(d);
    lj[j] = l;
    const double inv = 1.0 / l;
    inv_diag_[static_cast<std::size_t>(j)] = inv;
    for (int i = j + 1; i < n; ++i) {
      double* li = &chol_[At(i, kMaxSolverDofs, 0)];
      double s = mass_(i, j);
      for (int p = 0; p < j; ++p) s -= li[p] * lj[p];
      li[j] = s * inv;
    }
  }
  return true;
}

void JointConstraintSolver::InverseColumn(int n, int dof, int c) noexcept {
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

bool JointConstraintSolver::SolveActiveSet(int k) noexcept {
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
      // A stop with no impulse yet (at its bound 0) starts free when the joint violates it.
      st = (row.drive < 0 && row.lo == 0.0 && v < row.target) ? 0 : -1;
    } else if (row.impulse >= row.hi) {
      st = (row.drive < 0 && row.hi == 0.0 && v > row.target) ? 0 : 1;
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
    // A joint's friction and stop rows cannot both be free (their columns are equal): with the
    // stop free, the joint moves at the stop's target and the friction sits at the bound that
    // pushes towards its own target.
    for (int r = 0; r < k; ++r) {
      const Row& row = rows_[static_cast<std::size_t>(r)];
      if (row.drive < 0 || row.twin < 0) continue;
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

bool JointConstraintSolver::SolveIterative(int k) noexcept {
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
    last_sweeps_ += 1;
    if (largest <= 1e-12 * scale) return true;
  }
  return false;
}

void JointConstraintSolver::Skip(int k) noexcept {
  ++skipped_solves_;
  for (int r = 0; r < k; ++r) {
    const Row& row = rows_[static_cast<std::size_t>(r)];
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
  if (!Factor(n)) {  // not positive definite (degenerate inertia): leave the joints free
    Skip(k);
    return;
  }
  // Per row: its column of M^-1, its coupling A = S M^-1 S^T with the other rows, its joint's
  // velocity without impulses (after the applied forces).
  for (int r = 0; r < k; ++r) PrepareRow(n, r);
  for (int r = 0; r < k; ++r) {
    if (!std::isfinite(v0_[static_cast<std::size_t>(r)])) {  // a diverged state: no impulses
      Skip(k);
      return;
    }
  }
  // Solve; a joint that the impulses of other rows carry across a limit it was not predicted to
  // reach gets its stop row and the problem is solved again (at most once per stop).
  bool converged = true;
  for (std::size_t round = 0; round <= stops_.size(); ++round) {
    converged = (params_.pivoting && SolveActiveSet(k)) || SolveIterative(k);
    const int before = k;
    for (std::size_t i = 0; i < stops_.size() && k < kMaxRows; ++i) {
      if (stop_row_[i] >= 0) continue;
      const int dof = stop_dof_[i];
      double v = body_->getVelocityVector()[6 + dof];
      for (int r = 0; r < k; ++r) {
        v += columns_[At(r, kMaxSolverDofs, dof)] * rows_[static_cast<std::size_t>(r)].impulse;
      }
      if (AddStopRow(static_cast<int>(i), v, dt, k)) PrepareRow(n, k - 1);
    }
    if (k == before) break;
  }
  num_rows_ = k;
  if (!converged) ++unconverged_solves_;
  for (int r = 0; r < k; ++r) {
    if (!std::isfinite(rows_[static_cast<std::size_t>(r)].impulse)) {
      Skip(k);
      return;
    }
  }
  for (int i = 0; i < n; ++i) {
    double dv = 0.0;
    for (int r = 0; r < k; ++r) {
      dv += columns_[At(r, kMaxSolverDofs, i)] * rows_[static_cast<std::size_t>(r)].impulse;
    }
    delta_vee_[static_cast<std::size_t>(i) + 6] = dv;
  }
  body_->applyDeltaVeeMultiDof(delta_vee_.data(), 1.0);
  for (int r = 0; r < k; ++r) {
    const Row& row = rows_[static_cast<std::size_t>(r)];
    if (row.drive >= 0) {
      drive_warm_[static_cast<std::size_t>(row.drive)] = row.impulse;
      drives_[static_cast<std::size_t>(row.drive)]->SetStickImpulse(row.impulse);
    } else {
      stop_impulse_[static_cast<std::size_t>(row.stop)] = row.impulse;
    }
  }
}

}  // namespace exo::sim
