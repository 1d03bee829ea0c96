#pragma once
// Shared fixtures of the simulator suite: the repository's configured exoskeleton, the
// generated arms, and the independent energy reference (exo::controller's model).

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <string>

#include "exo/controller/model/dynamics.hpp"
#include "exo/controller/model/exoskeleton_config.hpp"
#include "exo/controller/model/human_arm.hpp"
#include "exo/controller/model/kinematics.hpp"
#include "exo/controller/model/urdf_loader.hpp"
#include "exo/sim/sim_world.hpp"

namespace exo::sim::test {

using Model9 = controller::Model<9>;
using Vector9 = Model9::JointVector;

inline std::string SourcePath(const std::string& relative) {
  return std::string(EXO_SOURCE_DIR) + "/" + relative;
}

inline const std::shared_ptr<urdf::ModelInterface>& ExoUrdf() {
  static const auto urdf =
      controller::LoadConfiguredExoskeleton(SourcePath("config/exoskeleton.yaml"));
  return urdf;
}

inline std::shared_ptr<urdf::ModelInterface> ArmUrdf(int subject) {
  const controller::SubjectsFile file =
      controller::LoadSubjects(SourcePath("config/subjects.yaml"));
  return controller::LoadUrdfString(
      controller::GenerateArmUrdf(controller::FindSubject(file, subject), file.settings),
      "arm " + std::to_string(subject));
}

/// World pose of URDF frame `name` of `model` at `q` (exo::controller's FK).
inline Eigen::Isometry3d Fk(const Model9& model, const Vector9& q, const std::string& name) {
  controller::Data<9> data;
  controller::ForwardKinematics(model, data, q);
  Eigen::Isometry3d pose;
  EXPECT_EQ(controller::FramePlacement(model, data, model.FrameIndex(name), pose),
            controller::ModelStatus::kOk);
  return pose;
}

/// Bullet state of `body` from a vector in `model`'s joint order.
inline std::array<double, 9> InBulletOrder(const UrdfMultiBody& body, const Model9& model,
                                           const Vector9& q) {
  std::array<double, 9> out{};
  for (int i = 0; i < 9; ++i) {
    out[static_cast<std::size_t>(body.JointIndex(model.joint_name(i)))] = q(i);
  }
  return out;
}

/// Joint positions and velocities of a Bullet body in the model's joint order.
inline void ReadState(const UrdfMultiBody& body, const Model9& model, Vector9& q, Vector9& v) {
  for (int i = 0; i < 9; ++i) {
    const int link = body.joint_link(body.JointIndex(model.joint_name(i)));
    q(i) = body.multibody().getJointPos(link);
    v(i) = body.multibody().getJointVel(link);
  }
}

/// Mechanical energy [J] of a chain from exo::controller's model (independent of Bullet):
/// kinetic v^T M(q) v / 2 (CRBA) plus potential -sum m_i g . c_i (forward kinematics of the
/// lumped bodies' centres of mass), gravity (0, 0, -9.81).
inline double MechanicalEnergy(const Model9& model, controller::Data<9>& data, const Vector9& q,
                               const Vector9& v) {
  const auto& m = controller::MassMatrix(model, data, q);
  double e = 0.5 * v.dot(m * v);
  controller::ForwardKinematics(model, data, q);
  for (int i = 0; i < 9; ++i) {
    const auto& b = model.body(i);
    const Eigen::Vector3d c = data.position_world[i] + data.rotation_world[i] * b.com;
    e += b.mass * 9.81 * c.z();
  }
  return e;
}

}  // namespace exo::sim::test
