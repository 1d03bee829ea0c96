#pragma once
/// @file
/// Forward kinematics and frame Jacobians. Real-time safe: noexcept, no allocation, no throw;
/// index errors are reported by ModelStatus.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>

#include "exo/model/model.hpp"

namespace exo::model {

/// Places every body for joint positions `q` [rad], dim N: fills data.q, rotation_parent,
/// rotation_world, position_world and axis_world. Call before FramePlacement()/FrameJacobian().
template <int N>
void ForwardKinematics(const Model<N>& model, Data<N>& data,
                       const typename Model<N>::JointVector& q) noexcept {
  data.q = q;
  for (int i = 0; i < N; ++i) {
    const BodyParameters& b = model.body(i);
    const double s = std::sin(q(i));
    const double c = std::cos(q(i));
    // Rodrigues: R(axis, q) = 1 + sin q [a]x + (1 - cos q) [a]x^2.
    const Eigen::Matrix3d joint =
        Eigen::Matrix3d::Identity() + s * b.axis_cross + (1.0 - c) * b.axis_cross2;
    data.rotation_parent[i].noalias() = b.tree_rotation * joint;
    if (b.parent < 0) {
      data.rotation_world[i] = data.rotation_parent[i];
      data.position_world[i] = b.tree_translation;
    } else {
      data.rotation_world[i].noalias() = data.rotation_world[b.parent] * data.rotation_parent[i];
      data.position_world[i].noalias() =
          data.position_world[b.parent] + data.rotation_world[b.parent] * b.tree_translation;
    }
    data.axis_world[i].noalias() = data.rotation_world[i] * b.axis;
  }
}

/// World placement of frame `frame` at the positions of the last ForwardKinematics().
/// @param[out] pose  frame-to-world transform (rotation + origin [m])
/// @returns kOk, or kBadFrame (pose set to identity)
template <int N>
ModelStatus FramePlacement(const Model<N>& model, const Data<N>& data, int frame,
                           Eigen::Isometry3d& pose) noexcept {
  if (frame < 0 || frame >= model.num_frames()) {
    pose.setIdentity();
    return ModelStatus::kBadFrame;
  }
  const FrameParameters& f = model.frame(frame);
  pose.setIdentity();
  if (f.body < 0) {
    pose.linear() = f.rotation;
    pose.translation() = f.translation;
  } else {
    pose.linear().noalias() = data.rotation_world[f.body] * f.rotation;
    pose.translation().noalias() =
        data.position_world[f.body] + data.rotation_world[f.body] * f.translation;
  }
  return ModelStatus::kOk;
}

/// Geometric Jacobian of frame `frame` over the joints of `range`, at the positions of the last
/// ForwardKinematics(): twist [v; w] = J qdot(range), where v is the velocity of the frame origin
/// [m/s] and w the angular velocity [rad/s], in world axes (kWorldAligned) or the frame's axes
/// (kLocal). A joint of the range that does not move the frame gives a zero column.
/// @param[out] jacobian  6 x range.count (e.g. a fixed-size Eigen::Matrix<double, 6, 3>)
/// @returns kOk; kBadFrame or kBadJointRange (jacobian zeroed); kBadSize (untouched)
template <int N>
ModelStatus FrameJacobian(const Model<N>& model, const Data<N>& data, int frame, JointRange range,
                          ReferenceFrame reference,
                          Eigen::Ref<Eigen::Matrix<double, 6, Eigen::Dynamic>> jacobian) noexcept {
  if (jacobian.cols() != range.count) return ModelStatus::kBadSize;
  if (range.count <= 0 || range.first < 0 || range.first + range.count > N) {
    jacobian.setZero();
    return ModelStatus::kBadJointRange;
  }
  if (frame < 0 || frame >= model.num_frames()) {
    jacobian.setZero();
    return ModelStatus::kBadFrame;
  }
  const FrameParameters& f = model.frame(frame);
  Eigen::Matrix3d rotation = f.rotation;
  Eigen::Vector3d origin = f.translation;
  std::uint32_t moved_by = 0;
  if (f.body >= 0) {
    rotation = data.rotation_world[f.body] * f.rotation;
    origin = data.position_world[f.body] + data.rotation_world[f.body] * f.translation;
    moved_by = model.body(f.body).ancestors;
  }
  for (int c = 0; c < range.count; ++c) {
    const int j = range.first + c;
    if ((moved_by & (1U << static_cast<unsigned>(j))) == 0U) {
      jacobian.col(c).setZero();
      continue;
    }
    const Eigen::Vector3d& z = data.axis_world[j];
    const Eigen::Vector3d linear = z.cross(origin - data.position_world[j]);
    if (reference == ReferenceFrame::kWorldAligned) {
      jacobian.col(c).template head<3>() = linear;
      jacobian.col(c).template tail<3>() = z;
    } else {
      jacobian.col(c).template head<3>().noalias() = rotation.transpose() * linear;
      jacobian.col(c).template tail<3>().noalias() = rotation.transpose() * z;
    }
  }
  return ModelStatus::kOk;
}

}  // namespace exo::model
