#pragma once
// Shared fixtures of the simulator suite: the repository's configured exoskeleton, the
// generated arms, and the independent energy reference (exo::controller's model).

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <string>

#include "exo/model/dynamics.hpp"
#include "exo/model/exoskeleton_config.hpp"
#include "exo/model/human_arm.hpp"
#include "exo/model/kinematics.hpp"
#include "exo/model/urdf_loader.hpp"
#include "exo/sim/sim_world.hpp"

namespace exo::sim::test {

using Model9 = model::Model<9>;
using Vector9 = Model9::JointVector;

inline std::string SourcePath(const std::string& relative) {
  return std::string(EXO_SOURCE_DIR) + "/" + relative;
}

inline const std::shared_ptr<urdf::ModelInterface>& ExoUrdf() {
  static const auto urdf = model::LoadConfiguredExoskeleton(SourcePath("config/exoskeleton.yaml"));
  return urdf;
}

inline std::shared_ptr<urdf::ModelInterface> ArmUrdf(int subject) {
  const model::SubjectsFile file = model::LoadSubjects(SourcePath("config/subjects.yaml"));
  return model::LoadUrdfString(
      model::GenerateArmUrdf(model::FindSubject(file, subject), file.settings),
      "arm " + std::to_string(subject));
}

/// World pose of URDF frame `name` of `model` at `q` (exo::controller's FK).
inline Eigen::Isometry3d Fk(const Model9& model, const Vector9& q, const std::string& name) {
  model::Data<9> data;
  model::ForwardKinematics(model, data, q);
  Eigen::Isometry3d pose;
  EXPECT_EQ(model::FramePlacement(model, data, model.FrameIndex(name), pose),
            model::ModelStatus::kOk);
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

inline Eigen::Vector3d ToEigen(const btVector3& v) { return {v.x(), v.y(), v.z()}; }

/// The wrench of a strap in a static pose, from its parameters and exo::controller's kinematics
/// (independent of StrapModel): the cuff's frame at q_exo against the arm-side anchor (the cuff's
/// zero-pose frame carried by the human link from its zero pose to q_arm, then the donning
/// offset); spring only (no velocity), world frame.
struct StaticStrapWrench {
  Eigen::Isometry3d cuff;  ///< cuff frame in the world at q_exo
  Eigen::Vector3d force;   ///< on the cuff [N], world frame
  Eigen::Vector3d torque;  ///< on the cuff about its origin [N m], world frame
};

inline StaticStrapWrench AnalyticStaticStrapWrench(const StrapParams& s, const Model9& exo_model,
                                                   const Model9& arm_model, const Vector9& q_exo,
                                                   const Vector9& q_arm) {
  const Eigen::Isometry3d offset =
      Eigen::Translation3d(ToEigen(s.offset_position)) *
      Eigen::AngleAxisd(ToEigen(s.offset_rotation).norm(), ToEigen(s.offset_rotation).normalized());
  const Eigen::Isometry3d a = Fk(arm_model, q_arm, s.human_link) *
                              Fk(arm_model, Vector9::Zero(), s.human_link).inverse() *
                              Fk(exo_model, Vector9::Zero(), s.cuff_link) * offset;
  StaticStrapWrench w;
  w.cuff = Fk(exo_model, q_exo, s.cuff_link);
  const Eigen::Vector3d d = a.rotation().transpose() * (w.cuff.translation() - a.translation());
  const Eigen::AngleAxisd log(a.rotation().transpose() * w.cuff.rotation());
  const Eigen::Vector3d r = log.angle() * log.axis();
  w.force = -a.rotation() * ToEigen(s.stiffness_linear).cwiseProduct(d);
  w.torque = -a.rotation() * ToEigen(s.stiffness_angular).cwiseProduct(r);
  return w;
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
inline double MechanicalEnergy(const Model9& model, model::Data<9>& data, const Vector9& q,
                               const Vector9& v) {
  const auto& m = model::MassMatrix(model, data, q);
  double e = 0.5 * v.dot(m * v);
  model::ForwardKinematics(model, data, q);
  for (int i = 0; i < 9; ++i) {
    const auto& b = model.body(i);
    const Eigen::Vector3d c = data.position_world[i] + data.rotation_world[i] * b.com;
    e += b.mass * 9.81 * c.z();
  }
  return e;
}

}  // namespace exo::sim::test
