#pragma once
/// @file
/// Rigid-body dynamics of a Model: M(q) qdd + h(q, qd) + g(q) = tau, with M the joint-space
/// mass matrix, h the Coriolis and centrifugal torques and g the gravity torques (the torques
/// that hold the tree still against gravity). Recursive Newton-Euler (RNEA) and the composite
/// rigid body algorithm (CRBA), in body coordinates (Featherstone, Rigid Body Dynamics
/// Algorithms, 2008, ch. 5 and 6; Luh, Walker and Paul 1980).
///
/// Real-time safe: noexcept, no allocation. Every function runs ForwardKinematics() itself, so
/// data's kinematics afterwards belong to the q passed in.

#include <Eigen/Core>

#include "exo/model/kinematics.hpp"
#include "exo/model/model.hpp"

namespace exo::model {
namespace detail {

/// RNEA on the kinematics already in `data`: out = M a + h(v) + (with_gravity ? g : 0).
template <int N>
void RneaPass(const Model<N>& model, Data<N>& data, const typename Model<N>::JointVector& v,
              const typename Model<N>::JointVector& a, bool with_gravity,
              typename Model<N>::JointVector& out) noexcept {
  // Gravity as an upward acceleration of the root (Featherstone sec. 5.3).
  const Eigen::Vector3d root_accel =
      with_gravity ? Eigen::Vector3d(-model.gravity()) : Eigen::Vector3d::Zero();
  for (int i = 0; i < N; ++i) {
    const BodyParameters& b = model.body(i);
    const Eigen::Matrix3d& r = data.rotation_parent[i];  // parent <- body
    const Eigen::Vector3d joint_rate = b.axis * v(i);
    if (b.parent < 0) {
      data.omega[i] = joint_rate;
      data.omega_dot[i] = b.axis * a(i);
      data.accel[i].noalias() = r.transpose() * root_accel;
    } else {
      const int p = b.parent;
      const Eigen::Vector3d w_parent = r.transpose() * data.omega[p];
      data.omega[i] = w_parent + joint_rate;
      data.omega_dot[i].noalias() = r.transpose() * data.omega_dot[p];
      data.omega_dot[i] += b.axis * a(i) + w_parent.cross(joint_rate);
      const Eigen::Vector3d& d = b.tree_translation;
      const Eigen::Vector3d acc_parent_at_origin =
          data.accel[p] + data.omega_dot[p].cross(d) + data.omega[p].cross(data.omega[p].cross(d));
      data.accel[i].noalias() = r.transpose() * acc_parent_at_origin;
    }
    const Eigen::Vector3d& w = data.omega[i];
    const Eigen::Vector3d& wd = data.omega_dot[i];
    const Eigen::Vector3d acc_com = data.accel[i] + wd.cross(b.com) + w.cross(w.cross(b.com));
    data.force[i] = b.mass * acc_com;
    data.moment[i].noalias() = b.inertia_com * wd;
    data.moment[i] += w.cross(b.inertia_com * w) + b.com.cross(data.force[i]);
  }
  for (int i = N - 1; i >= 0; --i) {
    const BodyParameters& b = model.body(i);
    out(i) = b.axis.dot(data.moment[i]);
    if (b.parent >= 0) {
      const Eigen::Matrix3d& r = data.rotation_parent[i];
      const Eigen::Vector3d f = r * data.force[i];
      data.force[b.parent] += f;
      data.moment[b.parent] += r * data.moment[i] + b.tree_translation.cross(f);
    }
  }
}

/// CRBA on the kinematics already in `data`: fills data.mass_matrix.
template <int N>
void CrbaPass(const Model<N>& model, Data<N>& data) noexcept {
  for (int i = 0; i < N; ++i) {
    const BodyParameters& b = model.body(i);
    data.composite_mass[i] = b.mass;
    data.composite_first[i] = b.first_moment;
    data.composite_inertia[i] = b.inertia_origin;
  }
  // Accumulate each subtree into its parent, expressed about the parent origin:
  // I_p += R I R^T - [h']x[d]x - [d]x[h']x - m [d]x[d]x with h' = R h (parallel axis).
  for (int i = N - 1; i >= 0; --i) {
    const BodyParameters& b = model.body(i);
    if (b.parent < 0) continue;
    const Eigen::Matrix3d& r = data.rotation_parent[i];
    const double m = data.composite_mass[i];
    const Eigen::Vector3d h = r * data.composite_first[i];
    const Eigen::Matrix3d dx = Cross(b.tree_translation);
    const Eigen::Matrix3d hx = Cross(h);
    data.composite_mass[b.parent] += m;
    data.composite_first[b.parent] += h + m * b.tree_translation;
    data.composite_inertia[b.parent] +=
        r * data.composite_inertia[i] * r.transpose() - hx * dx - dx * hx - m * dx * dx;
  }
  for (int j = 0; j < N; ++j) {
    const BodyParameters& bj = model.body(j);
    // Spatial force needed for a unit acceleration of joint j, about body j's origin.
    Eigen::Vector3d f = bj.axis.cross(data.composite_first[j]);
    Eigen::Vector3d n = data.composite_inertia[j] * bj.axis;
    data.mass_matrix(j, j) = bj.axis.dot(n);
    int i = j;
    while (model.body(i).parent >= 0) {
      const BodyParameters& bi = model.body(i);
      const Eigen::Matrix3d& r = data.rotation_parent[i];
      f = r * f;
      n = r * n + bi.tree_translation.cross(f);
      i = bi.parent;
      data.mass_matrix(i, j) = model.body(i).axis.dot(n);
      data.mass_matrix(j, i) = data.mass_matrix(i, j);
    }
    // Joints that are not ancestors of j do not couple with it.
    for (int k = 0; k < N; ++k) {
      const std::uint32_t bit_k = 1U << static_cast<unsigned>(k);
      const std::uint32_t bit_j = 1U << static_cast<unsigned>(j);
      if ((bj.ancestors & bit_k) == 0U && (model.body(k).ancestors & bit_j) == 0U) {
        data.mass_matrix(k, j) = 0.0;
        data.mass_matrix(j, k) = 0.0;
      }
    }
  }
}

}  // namespace detail

/// Inverse dynamics: the joint torques [N m] that produce accelerations `a` [rad/s^2] at
/// positions `q` [rad] and velocities `v` [rad/s], gravity included:
/// tau = M(q) a + h(q, v) + g(q). All dim N. Result in data.tau.
template <int N>
const typename Model<N>::JointVector& Rnea(const Model<N>& model, Data<N>& data,
                                           const typename Model<N>::JointVector& q,
                                           const typename Model<N>::JointVector& v,
                                           const typename Model<N>::JointVector& a) noexcept {
  ForwardKinematics(model, data, q);
  detail::RneaPass(model, data, v, a, true, data.tau);
  return data.tau;
}

/// Joint-space mass matrix M(q) [kg m^2], N x N, symmetric positive definite. In
/// data.mass_matrix.
template <int N>
const typename Model<N>::JointMatrix& MassMatrix(const Model<N>& model, Data<N>& data,
                                                 const typename Model<N>::JointVector& q) noexcept {
  ForwardKinematics(model, data, q);
  detail::CrbaPass(model, data);
  return data.mass_matrix;
}

/// Gravity torques g(q) [N m], dim N. In data.gravity.
template <int N>
const typename Model<N>::JointVector& Gravity(const Model<N>& model, Data<N>& data,
                                              const typename Model<N>::JointVector& q) noexcept {
  ForwardKinematics(model, data, q);
  const typename Model<N>::JointVector zero = Model<N>::JointVector::Zero();
  detail::RneaPass(model, data, zero, zero, true, data.gravity);
  return data.gravity;
}

/// Coriolis and centrifugal torques h(q, v) = C(q, v) v [N m], dim N. In data.coriolis.
template <int N>
const typename Model<N>::JointVector& Coriolis(const Model<N>& model, Data<N>& data,
                                               const typename Model<N>::JointVector& q,
                                               const typename Model<N>::JointVector& v) noexcept {
  ForwardKinematics(model, data, q);
  const typename Model<N>::JointVector zero = Model<N>::JointVector::Zero();
  detail::RneaPass(model, data, v, zero, false, data.coriolis);
  return data.coriolis;
}

/// The controller's per-cycle evaluation: kinematics, M(q), h(q, v) and g(q) in one call, into
/// data.mass_matrix, data.coriolis and data.gravity. Afterwards FramePlacement() and
/// FrameJacobian() can be called for the same q without another ForwardKinematics().
template <int N>
void ComputeDynamics(const Model<N>& model, Data<N>& data, const typename Model<N>::JointVector& q,
                     const typename Model<N>::JointVector& v) noexcept {
  ForwardKinematics(model, data, q);
  const typename Model<N>::JointVector zero = Model<N>::JointVector::Zero();
  detail::RneaPass(model, data, zero, zero, true, data.gravity);
  detail::RneaPass(model, data, v, zero, false, data.coriolis);
  detail::CrbaPass(model, data);
}

/// Forward dynamics: qdd = M(q)^-1 (tau - h(q, v) - g(q)) [rad/s^2], dim N, by Cholesky
/// factorisation of M. In data.qdd; also leaves M, h and g in data.
template <int N>
const typename Model<N>::JointVector& ForwardDynamics(
    const Model<N>& model, Data<N>& data, const typename Model<N>::JointVector& q,
    const typename Model<N>::JointVector& v, const typename Model<N>::JointVector& tau) noexcept {
  ComputeDynamics(model, data, q, v);
  data.llt.compute(data.mass_matrix);
  data.qdd = tau - data.coriolis - data.gravity;
  data.llt.solveInPlace(data.qdd);
  return data.qdd;
}

}  // namespace exo::model
