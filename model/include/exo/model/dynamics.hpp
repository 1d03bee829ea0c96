#pragma once
/// @file
/// Rigid-body dynamics of a Model: M(q) qdd + h(q, qd) + g(q) = tau, with M the joint-space
/// mass matrix, h the Coriolis and centrifugal torques and g the gravity torques (the torques
/// that hold the tree still against gravity). Recursive Newton-Euler (RNEA) in body coordinates
/// and the composite rigid body algorithm (CRBA) in world coordinates (Featherstone, Rigid Body
/// Dynamics Algorithms, 2008, ch. 5 and 6; Luh, Walker and Paul 1980). The CRBA is the project's
/// one implementation (composite_rigid_body.hpp), shared with the simulator's Bullet bodies.
///
/// Real-time safe: noexcept, no allocation. Every function runs ForwardKinematics() itself, so
/// data's kinematics afterwards belong to the q passed in.

#include <Eigen/Core>
#include <cstddef>
#include <span>

#include "exo/model/composite_rigid_body.hpp"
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

/// CRBA on the kinematics already in `data`: fills data.mass_matrix. The bodies' spatial
/// inertias and joint motion subspaces in the world frame (from FK's rotation_world,
/// position_world and axis_world), then the project's one composite-rigid-body implementation
/// (composite_rigid_body.hpp), which exo::sim's MultiBodyMassMatrix() feeds from Bullet.
template <int N>
void CrbaPass(const Model<N>& model, Data<N>& data) noexcept {
  for (int i = 0; i < N; ++i) {
    const BodyParameters& b = model.body(i);
    const Eigen::Matrix3d& r = data.rotation_world[i];
    const Eigen::Vector3d& o = data.position_world[i];
    const Eigen::Vector3d c = o + r * b.com;  // centre of mass in world [m]
    // About the world origin: R I_com R^T + m ((c.c) 1 - c c^T) (parallel axis).
    Eigen::Matrix3d rot = r * b.inertia_com * r.transpose();
    rot += b.mass * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose());
    const Eigen::Vector3d& w = data.axis_world[i];
    const Eigen::Vector3d v = o.cross(w);  // the joint axis passes through o
    CrbaLink& link = data.crba_links[static_cast<std::size_t>(i)];
    link.parent = b.parent;
    link.dof = i;
    link.mass = b.mass;
    link.first = {b.mass * c.x(), b.mass * c.y(), b.mass * c.z()};
    link.rot = {rot(0, 0), rot(1, 1), rot(2, 2), rot(0, 1), rot(0, 2), rot(1, 2)};
    link.angular = {w.x(), w.y(), w.z()};
    link.linear = {v.x(), v.y(), v.z()};
  }
  data.mass_matrix.setZero();
  CompositeRigidBodyMassMatrix(std::span<CrbaLink>(data.crba_links), data.mass_matrix);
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
