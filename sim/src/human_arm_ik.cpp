#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>

#include "exo/model/kinematics.hpp"
#include "exo/sim/human/arm_ik.hpp"

namespace exo::sim::human {

ArmIk::ArmIk(std::shared_ptr<const Model9> model, int frame, const IkSettings& settings)
    : model_(std::move(model)), frame_(frame), settings_(settings) {
  if (!model_) throw std::runtime_error("ArmIk: no model");
  if (frame_ < 0 || frame_ >= model_->num_frames()) {
    throw std::runtime_error(model_->source() + ": IK frame index " + std::to_string(frame_) +
                             " out of range");
  }
  if ((settings_.weights.array() <= 0.0).any() || settings_.damping < 0.0 ||
      settings_.max_iterations < 1 || settings_.max_step <= 0.0) {
    throw std::runtime_error("ArmIk: weights and max_step must be > 0, damping >= 0");
  }
}

void ArmIk::HandKinematics(const Vector9& q, Eigen::Vector3d& p,
                           Eigen::Matrix<double, 3, 9>& jacobian) noexcept {
  exo::model::ForwardKinematics(*model_, data_, q);
  Eigen::Isometry3d pose;
  exo::model::FramePlacement(*model_, data_, frame_, pose);
  p = pose.translation();
  exo::model::FrameJacobian(*model_, data_, frame_, exo::model::JointRange{0, 9},
                            exo::model::ReferenceFrame::kWorldAligned, jacobian6_);
  jacobian = jacobian6_.topRows<3>();
}

IkResult ArmIk::Solve(const Eigen::Vector3d& target, const Vector9& posture, const Vector9& seed,
                      Vector9& q) noexcept {
  const Vector9 w_inv = settings_.weights.cwiseInverse();
  const double lambda2 = settings_.damping * settings_.damping;
  IkResult result;
  q = seed;
  Eigen::Vector3d p;
  Eigen::Matrix<double, 3, 9> j;
  for (int it = 0; it < settings_.max_iterations; ++it) {
    HandKinematics(q, p, j);
    const Eigen::Vector3d e = target - p;
    const Eigen::Matrix<double, 9, 3> wjt = w_inv.asDiagonal() * j.transpose();
    const Eigen::Matrix3d a = j * wjt;
    const Eigen::Matrix3d damped_inv = (a + lambda2 * Eigen::Matrix3d::Identity()).inverse();
    // Exact projector (A is well conditioned away from the elbow-straight singularity; the
    // tiny regulariser only keeps the inverse finite there).
    const Eigen::Matrix3d a_inv = (a + 1e-12 * Eigen::Matrix3d::Identity()).inverse();
    const Eigen::Matrix<double, 9, 9> null =
        Eigen::Matrix<double, 9, 9>::Identity() - wjt * a_inv * j;
    const Vector9 posture_step = null * (posture - q);
    Vector9 dq = wjt * (damped_inv * e) + posture_step;
    result.iterations = it + 1;
    result.residual = e.norm();
    if (result.residual < settings_.tolerance &&
        posture_step.cwiseAbs().maxCoeff() < settings_.posture_tolerance) {
      result.converged = true;
      return result;
    }
    const double largest = dq.cwiseAbs().maxCoeff();
    if (largest > settings_.max_step) dq *= settings_.max_step / largest;
    q += dq;
  }
  HandKinematics(q, p, j);
  result.residual = (target - p).norm();
  return result;
}

}  // namespace exo::sim::human
