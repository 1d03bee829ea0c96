#pragma once
/// @file
/// Per-sub-step kinematic snapshot of one btMultiBody: every link's centre-of-mass pose and its
/// velocity twist, in the world frame. Bullet has no getLinkVel(); compTreeLinkVelocities()
/// returns link-frame velocities at index link + 1, so this class rotates them into the world
/// frame once per sub-step for every user (straps, sensors, energy checks, ground truth).
///
/// Frames: world = the SC origin frame (x anterior, y left, z up, docs/models.md). A "link
/// frame" is Bullet's: origin at the link's centre of mass, axes along its principal axes
/// (UrdfMultiBody::link_to_urdf() maps it to the URDF link frame).
///
/// Refresh() is noexcept and does not allocate (the buffers are sized at construction).

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <LinearMath/btAlignedObjectArray.h>
#include <LinearMath/btTransform.h>

#include "exo/sim/multibody_builder.hpp"

namespace exo::sim {

/// Motion of a link's centre of mass in the world frame.
struct LinkMotion {
  btTransform com_pose = btTransform::getIdentity();  ///< link frame (COM, principal axes) in world
  btVector3 linear{0, 0, 0};                          ///< velocity of the COM, world axes [m/s]
  btVector3 angular{0, 0, 0};                         ///< angular velocity, world axes [rad/s]

  /// Velocity [m/s, world axes] of the material point of this link at `point` [m, world].
  [[nodiscard]] btVector3 PointVelocity(const btVector3& point) const noexcept {
    return linear + angular.cross(point - com_pose.getOrigin());
  }
};

/// See the file comment. Refers to (does not own) a UrdfMultiBody, which must outlive it.
class BodyKinematics {
 public:
  explicit BodyKinematics(UrdfMultiBody& body);

  /// Recomputes the cached link transforms (btMultiBody::forwardKinematics) and every link's
  /// world-frame motion from the current joint positions and velocities.
  void Refresh() noexcept;

  /// Motion of the rigid body carrying link id `link` (UrdfMultiBody::LinkIndex(); a Bullet
  /// link or a merged fixed link, which moves with its carrier) as of the last Refresh(); -1 =
  /// the fixed base (its world pose, zero velocity).
  [[nodiscard]] const LinkMotion& link(int link) const noexcept {
    return motion_[body_->body_link(link) + 1];  // btAlignedObjectArray takes an int index
  }
  /// World pose of the URDF frame of link id `link` as of the last Refresh().
  [[nodiscard]] btTransform UrdfFrame(int link) const noexcept {
    return this->link(link).com_pose * body_->link_to_urdf(link);
  }
  [[nodiscard]] UrdfMultiBody& body() const noexcept { return *body_; }

 private:
  UrdfMultiBody* body_;
  btAlignedObjectArray<btVector3> omega_;  // link frame, index link + 1
  btAlignedObjectArray<btVector3> vel_;    // link frame, index link + 1
  btAlignedObjectArray<LinkMotion> motion_;
};

}  // namespace exo::sim
