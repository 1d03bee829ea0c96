#pragma once
/// @file
/// The composite-rigid-body algorithm (CRBA; Featherstone, Rigid Body Dynamics Algorithms, 2008,
/// ch. 6): the joint-space mass matrix M(q) of a tree of rigid links, each on one revolute joint
/// or rigidly fixed to its parent. The one implementation of the project: exo::model's
/// MassMatrix() (dynamics.hpp, the controller's model built from the URDF) and exo::sim's
/// MultiBodyMassMatrix() (the Bullet btMultiBody the simulator integrates) both fill a table of
/// CrbaLink from their own kinematics and call CompositeRigidBodyMassMatrix().
///
/// Everything is expressed in one frame C fixed to the root (any: M does not depend on it, the
/// callers use the world or Bullet's base frame). With the links' spatial inertias about C's
/// origin and their motion subspaces at C's origin, the composite inertia of a subtree is the
/// plain sum of its links' (no transformation), and M(i, j) = S_j . (I^c_i S_i) for joint i and
/// each joint j on the path from i to the root; joints on different branches do not couple.
///
/// Plain doubles (std::array), hand-written loops: at -O2 Eigen's 3x3 types cost about three
/// times the instructions of this pass, which runs in every physics sub-step. Noexcept, no
/// allocation. Bullet-free (exo::model includes no Bullet).

#include <array>
#include <cstddef>
#include <span>

namespace exo::model {

/// 3-vector in the common frame C.
using CrbaVec3 = std::array<double, 3>;
/// Symmetric 3x3 matrix in C's axes, stored as (xx, yy, zz, xy, xz, yz).
using CrbaSym3 = std::array<double, 6>;

/// One link of the tree, in the common frame C (see the file comment). Its spatial inertia about
/// C's origin O, as a 6x6 matrix on motion vectors [w; v_O]: [rot, [h]x; [h]x^T, mass 1].
/// No member initialisers: the callers write every entry (the sim fills a stack table per
/// sub-step, and a zero fill would cost a third of the pass).
struct CrbaLink {
  int parent;      ///< index of the parent link (smaller than this link's), -1 on the root
  int dof;         ///< row and column of this link's joint in M, -1 for a link fixed to its parent
  double mass;     ///< mass m [kg]
  CrbaVec3 first;  ///< first moment h = m c [kg m], c the centre of mass in C [m]
  CrbaSym3 rot;    ///< rotational inertia about O, C's axes [kg m^2]
  CrbaVec3 angular;  ///< joint motion subspace, angular part: unit axis in C [rad/s per rad/s]
  CrbaVec3 linear;   ///< linear part: velocity of the point at O per unit rate [m/s per rad/s]
};

namespace detail {
[[gnu::always_inline]] inline double CrbaDot(const CrbaVec3& a, const CrbaVec3& b) noexcept {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
[[gnu::always_inline]] inline CrbaVec3 CrbaCross(const CrbaVec3& a, const CrbaVec3& b) noexcept {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
/// I v for a symmetric I.
[[gnu::always_inline]] inline CrbaVec3 CrbaMulSym(const CrbaSym3& i, const CrbaVec3& v) noexcept {
  return {i[0] * v[0] + i[3] * v[1] + i[4] * v[2], i[3] * v[0] + i[1] * v[1] + i[5] * v[2],
          i[4] * v[0] + i[5] * v[1] + i[2] * v[2]};
}
}  // namespace detail

/// The CRBA over `links` (parents before children). First accumulates the composite inertias in
/// place, leaves first: afterwards links[i]'s mass, first and rot are those of the subtree rooted
/// at i. Then writes M(dof_i, dof_j) and M(dof_j, dof_i) [kg m^2] for every link i with a joint
/// and every link j with a joint on the path from i to the root (i included). The other entries
/// (joints on different branches, zero) are not written: the caller zeroes `m` first.
/// @tparam Matrix  anything with `double& operator()(int, int)`, at least as large as the
///                 largest dof + 1 (an Eigen matrix)
template <class Matrix>
void CompositeRigidBodyMassMatrix(std::span<CrbaLink> links, Matrix& m) noexcept {
  using detail::CrbaCross;
  using detail::CrbaDot;
  const int count = static_cast<int>(links.size());
  const auto at = [&](int i) -> CrbaLink& { return links[static_cast<std::size_t>(i)]; };
  // Composite inertias, leaves first (parents have smaller indices than their children).
  for (int i = count - 1; i >= 0; --i) {
    const CrbaLink& c = at(i);
    if (c.parent < 0) continue;
    CrbaLink& pc = at(c.parent);
    pc.mass += c.mass;
    for (std::size_t k = 0; k < 3; ++k) pc.first[k] += c.first[k];
    for (std::size_t k = 0; k < 6; ++k) pc.rot[k] += c.rot[k];
  }
  for (int i = 0; i < count; ++i) {
    const CrbaLink& c = at(i);
    if (c.dof < 0) continue;
    const CrbaVec3& w = c.angular;
    const CrbaVec3& v = c.linear;
    // F = I^c S = [I w + h x v; m v - h x w]
    CrbaVec3 torque = detail::CrbaMulSym(c.rot, w);
    const CrbaVec3 hv = CrbaCross(c.first, v);
    const CrbaVec3 hw = CrbaCross(c.first, w);
    CrbaVec3 force{};
    for (std::size_t k = 0; k < 3; ++k) {
      torque[k] += hv[k];
      force[k] = c.mass * v[k] - hw[k];
    }
    for (int j = i; j >= 0; j = at(j).parent) {
      const CrbaLink& lj = at(j);
      if (lj.dof < 0) continue;
      const double mij = CrbaDot(lj.angular, torque) + CrbaDot(lj.linear, force);
      m(c.dof, lj.dof) = mij;
      m(lj.dof, c.dof) = mij;
    }
  }
}

}  // namespace exo::model
