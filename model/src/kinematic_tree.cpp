#include "exo/model/kinematic_tree.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <stdexcept>
#include <string>

namespace exo::model {
namespace {

struct Placement {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
};

Placement FromUrdfPose(const urdf::Pose& pose) {
  Placement p;
  // urdfdom stores the rpy of the file as a unit quaternion (x, y, z, w).
  const Eigen::Quaterniond q(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z);
  p.rotation = q.normalized().toRotationMatrix();
  p.translation << pose.position.x, pose.position.y, pose.position.z;
  return p;
}

Placement Compose(const Placement& a, const Placement& b) {
  Placement c;
  c.rotation = a.rotation * b.rotation;
  c.translation = a.translation + a.rotation * b.translation;
  return c;
}

/// Mass, first moment and inertia about the body origin, for lumping.
struct MassAccumulator {
  double mass = 0.0;
  Eigen::Vector3d first_moment = Eigen::Vector3d::Zero();    // sum m c [kg m]
  Eigen::Matrix3d inertia_origin = Eigen::Matrix3d::Zero();  // about the body origin [kg m^2]

  /// Adds a link's <inertial>, the link sitting at `link_in_body` in the body frame.
  void Add(const urdf::Inertial& in, const Placement& link_in_body) {
    const Placement inertial = Compose(link_in_body, FromUrdfPose(in.origin));
    Eigen::Matrix3d ic;
    ic << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    const Eigen::Matrix3d ic_body = inertial.rotation * ic * inertial.rotation.transpose();
    const Eigen::Vector3d& c = inertial.translation;
    mass += in.mass;
    first_moment += in.mass * c;
    // Parallel axis: I_o = I_c + m (c.c 1 - c c^T).
    inertia_origin +=
        ic_body + in.mass * (c.dot(c) * Eigen::Matrix3d::Identity() - c * c.transpose());
  }
};

struct Builder {
  const urdf::ModelInterface& model;
  std::string_view source;
  KinematicTree tree;
  std::vector<MassAccumulator> masses;

  /// Visits `link`, rigidly attached to `body` at `in_body`.
  void Visit(const urdf::Link& link, int body, const Placement& in_body) {
    tree.frames.push_back(TreeFrame{link.name, body, in_body.rotation, in_body.translation});
    if (body >= 0 && link.inertial)
      masses[static_cast<std::size_t>(body)].Add(*link.inertial, in_body);
    for (std::size_t i = 0; i < link.child_joints.size(); ++i) {
      const urdf::Joint& joint = *link.child_joints[i];
      const urdf::Link& child = *link.child_links[i];
      const Placement origin =
          Compose(in_body, FromUrdfPose(joint.parent_to_joint_origin_transform));
      if (joint.type == urdf::Joint::FIXED) {
        Visit(child, body, origin);
        continue;
      }
      TreeBody b;
      b.joint_name = joint.name;
      b.link_name = child.name;
      b.parent = body;
      b.parent_rotation = origin.rotation;
      b.parent_translation = origin.translation;
      b.axis << joint.axis.x, joint.axis.y, joint.axis.z;
      b.axis.normalize();
      if (joint.type == urdf::Joint::REVOLUTE && joint.limits) {
        b.lower = joint.limits->lower;
        b.upper = joint.limits->upper;
      }
      if (joint.limits) {
        if (joint.limits->velocity > 0.0) b.velocity_limit = joint.limits->velocity;
        if (joint.limits->effort > 0.0) b.effort_limit = joint.limits->effort;
      }
      tree.bodies.push_back(b);
      masses.emplace_back();
      Visit(child, static_cast<int>(tree.bodies.size()) - 1, Placement{});
    }
  }

  void Finish() {
    for (std::size_t i = 0; i < tree.bodies.size(); ++i) {
      TreeBody& b = tree.bodies[i];
      const MassAccumulator& acc = masses[i];
      const std::string where = "joint '" + b.joint_name + "' (link '" + b.link_name + "')";
      if (!(acc.mass > 0.0)) {
        throw std::runtime_error(std::string(source) + ": " + where +
                                 ": the moving body has no mass");
      }
      b.mass = acc.mass;
      b.com = acc.first_moment / acc.mass;
      b.inertia = acc.inertia_origin - acc.mass * (b.com.dot(b.com) * Eigen::Matrix3d::Identity() -
                                                   b.com * b.com.transpose());
      b.inertia = 0.5 * (b.inertia + b.inertia.transpose());
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(b.inertia);
      if (!(solver.eigenvalues()(0) > 0.0)) {
        throw std::runtime_error(std::string(source) + ": " + where +
                                 ": the lumped inertia is not positive definite");
      }
    }
  }
};

}  // namespace

KinematicTree BuildKinematicTree(const urdf::ModelInterface& model, std::string_view source) {
  const urdf::LinkConstSharedPtr root = model.getRoot();
  if (!root) throw std::runtime_error(std::string(source) + ": the URDF has no root link");
  Builder builder{model, source, {}, {}};
  builder.tree.root_link = root->name;
  builder.Visit(*root, -1, Placement{});
  builder.Finish();
  return builder.tree;
}

}  // namespace exo::model
