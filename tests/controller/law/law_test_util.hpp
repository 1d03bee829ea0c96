#pragma once
// Shared fixtures of the control-law tests: the configured exoskeleton model, the repository's
// config/controller_law.yaml, a sample pose, and an independent Jacobian by finite differences
// of FramePlacement().

#include <Eigen/Geometry>
#include <string>

#include "exo/controller/law/control_law.hpp"
#include "exo/controller/law/law_config.hpp"
#include "exo/model/exoskeleton_config.hpp"
#include "exo/model/kinematics.hpp"
#include "exo/model/model.hpp"

namespace exo::controller::test {

inline const model::Model<kJoints>& Exoskeleton() {
  static const model::Model<kJoints> model = model::Model<kJoints>::FromUrdf(
      *model::LoadConfiguredExoskeleton(std::string(EXO_SOURCE_DIR) + "/config/exoskeleton.yaml"),
      "urdf/exoskeleton.urdf");
  return model;
}

inline std::string LawConfigPath() {
  return std::string(EXO_SOURCE_DIR) + "/config/controller_law.yaml";
}

inline const ControlLawConfig& DefaultConfig() {
  static const ControlLawConfig config = LoadControlLawConfig(LawConfigPath());
  return config;
}

/// A pose away from the zero pose, inside every joint's limits [rad].
inline JointVector SamplePose() {
  JointVector q;
  q << 0.2, -0.15, 0.6, 0.4, -0.5, 1.1, 0.3, -0.25, 0.15;
  return q;
}

/// d(sensor twist, frame axes)/d(qd_j) by central differences of FramePlacement(): column j is
/// [R^T dp/dq_j; vee(R^T dR/dq_j)], for the joints of `range` (others excluded). Independent of
/// FrameJacobian() (only forward kinematics is used). Truncation error O(h^2) ~ 1e-10 at
/// h = 1e-5 for these link lengths.
inline Eigen::Matrix<double, 6, Eigen::Dynamic> FiniteDifferenceJacobian(
    const model::Model<kJoints>& model, const JointVector& q, int frame, model::JointRange range) {
  constexpr double h = 1e-5;
  model::Data<kJoints> data;
  ForwardKinematics(model, data, q);
  Eigen::Isometry3d pose;
  FramePlacement(model, data, frame, pose);
  const Eigen::Matrix3d rt = pose.linear().transpose();
  Eigen::Matrix<double, 6, Eigen::Dynamic> j(6, range.count);
  for (int c = 0; c < range.count; ++c) {
    JointVector qp = q;
    JointVector qm = q;
    qp(range.first + c) += h;
    qm(range.first + c) -= h;
    Eigen::Isometry3d pp;
    Eigen::Isometry3d pm;
    ForwardKinematics(model, data, qp);
    FramePlacement(model, data, frame, pp);
    ForwardKinematics(model, data, qm);
    FramePlacement(model, data, frame, pm);
    j.col(c).head<3>() = rt * (pp.translation() - pm.translation()) / (2.0 * h);
    const Eigen::Matrix3d w = rt * (pp.linear() - pm.linear()) / (2.0 * h);  // skew: [w]x
    j.col(c).tail<3>() =
        Eigen::Vector3d(w(2, 1) - w(1, 2), w(0, 2) - w(2, 0), w(1, 0) - w(0, 1)) / 2.0;
  }
  return j;
}

/// A wrench with distinct, non-zero values on every axis [N, N m].
inline Wrench DistinctWrench(double scale) {
  Wrench w;
  w << 1.0, -2.0, 3.0, -0.4, 0.5, -0.6;
  return scale * w;
}

}  // namespace exo::controller::test
