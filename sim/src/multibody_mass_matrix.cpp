#include "exo/sim/multibody_mass_matrix.hpp"

#include <array>
#include <cstddef>
#include <span>

#include "exo/model/composite_rigid_body.hpp"

namespace exo::sim {
namespace {

/// Index of (row, col) in a row-major array of `stride` columns.
[[gnu::always_inline]] inline std::size_t At(int row, int stride, int col) {
  return static_cast<std::size_t>(row) * static_cast<std::size_t>(stride) +
         static_cast<std::size_t>(col);
}

/// 3-vector and row-major 3x3 matrix of plain doubles: the links' frames and spatial inertias
/// below, as the composite-rigid-body pass itself, run on these small fixed sizes with
/// hand-written loops (at -O2 Eigen's 3x3 types cost about three times the instructions here).
using Vec3 = std::array<double, 3>;
using Mat3 = std::array<double, 9>;

[[gnu::always_inline]] inline Vec3 ToVec3(const btVector3& v) { return {v.x(), v.y(), v.z()}; }
[[gnu::always_inline]] inline double Dot(const Vec3& a, const Vec3& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
[[gnu::always_inline]] inline Vec3 Cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
}  // namespace

void MultiBodyMassMatrix(const btMultiBody& body, DofMatrix& m) noexcept {
  const int n = body.getNumDofs();
  const int links = body.getNumLinks();
  if (n > kMaxSolverDofs || links > kMaxMassMatrixLinks) {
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
  // composite-rigid-body entries are M_ij = S_j . (I^c_i S_i) for j = i and its ancestors
  // (model::CompositeRigidBodyMassMatrix(), on the table filled here).
  struct Frame {
    Mat3 r;  // row-major
    Vec3 p;
  };
  // Entries 0..links-1 are written before they are read; no zero fill (a third of the cost).
  // NOLINTBEGIN(cppcoreguidelines-pro-type-member-init)
  std::array<Frame, kMaxMassMatrixLinks> frame;
  std::array<model::CrbaLink, kMaxMassMatrixLinks> table;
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
    model::CrbaLink& c = table[static_cast<std::size_t>(i)];
    c.parent = l.m_parent;
    c.dof = l.m_dofCount == 1 ? l.m_dofOffset : -1;
    c.mass = mass;
    c.first = {mass * p[0], mass * p[1], mass * p[2]};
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
    c.angular = w;
    c.linear = {v[0] + pw[0], v[1] + pw[1], v[2] + pw[2]};
  }
  model::CompositeRigidBodyMassMatrix(
      std::span<model::CrbaLink>(table.data(), static_cast<std::size_t>(links)), m);
}

}  // namespace exo::sim
