#pragma once
/// @file
/// The URDF flattened into what the kinematics and dynamics algorithms work on: one body per
/// movable joint, with the inertia of every link attached to it by fixed joints lumped in, and
/// one frame per URDF link.
///
/// Frames and conventions (as URDF): a body's frame is the frame of its joint, which is the
/// URDF child link's frame; at q = 0 it sits at the joint origin given in the parent frame. The
/// joint rotates the body frame about `axis` (a unit vector in the body frame) by q [rad],
/// right-handed. Root = the URDF root link, fixed to the world; "world" below means that frame.
///
/// Building is configuration: it allocates and throws std::runtime_error naming the source and
/// the element.

#include <urdf_model/model.h>

#include <Eigen/Core>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace exo::model {

/// One movable (revolute or continuous) joint and the rigid body it moves.
struct TreeBody {
  std::string joint_name;  ///< URDF joint driving the body
  std::string link_name;   ///< URDF child link of that joint
  int parent = -1;         ///< index of the parent body, -1 for the root; always < own index
  /// Orientation of this body's frame at q = 0 in the parent body frame (URDF joint origin rpy
  /// composed with any fixed joints in between).
  Eigen::Matrix3d parent_rotation = Eigen::Matrix3d::Identity();
  /// Origin of this body's frame (the joint centre) in the parent body frame [m].
  Eigen::Vector3d parent_translation = Eigen::Vector3d::Zero();
  /// Joint axis, unit vector in this body's frame.
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  double lower = -std::numeric_limits<double>::infinity();          ///< position limit [rad]
  double upper = std::numeric_limits<double>::infinity();           ///< position limit [rad]
  double velocity_limit = std::numeric_limits<double>::infinity();  ///< [rad/s]
  double effort_limit = std::numeric_limits<double>::infinity();    ///< [N m]
  double mass = 0.0;                                                ///< lumped mass [kg]
  Eigen::Vector3d com = Eigen::Vector3d::Zero();  ///< lumped centre of mass, body frame [m]
  /// Lumped rotational inertia about the centre of mass, body-frame axes [kg m^2].
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
};

/// A URDF link frame, rigidly attached to a body (or to the root when body == -1).
struct TreeFrame {
  std::string name;  ///< URDF link name
  int body = -1;     ///< body index, -1 = root (world)
  /// Orientation of the frame in the body frame.
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();  ///< origin in the body frame [m]
};

/// The flattened tree. Bodies are in depth-first order from the root (parents first).
struct KinematicTree {
  std::string root_link;          ///< URDF root link name (the world frame)
  std::vector<TreeBody> bodies;   ///< one per movable joint
  std::vector<TreeFrame> frames;  ///< one per URDF link, root included
};

/// Flattens a parsed (and validated) URDF.
/// @throws std::runtime_error naming `source` and the element when a movable body ends up with
///         no mass or a non-positive-definite lumped inertia
KinematicTree BuildKinematicTree(const urdf::ModelInterface& model, std::string_view source);

}  // namespace exo::model
