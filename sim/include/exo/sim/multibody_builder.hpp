#pragma once
/// @file
/// URDF -> Bullet btMultiBody (double precision): the simulator's bodies for the exoskeleton and
/// the human arm, built from the same URDF (urdfdom's description, after segment-length
/// adjustment) that exo::controller's model is built from.
///
/// What is built: a fixed-base btMultiBody whose base is the URDF root link; one Bullet link per
/// other URDF link, in depth-first order: revolute/continuous joints as revolute links, fixed
/// joints as fixed links (sensor and cuff frames stay addressable). With
/// MultiBodyOptions::merge_fixed_links a link on a fixed joint is not a Bullet link: its mass
/// and inertia are folded into the rigid body of its nearest movable ancestor (parallel-axis
/// theorem) and it stays addressable as a frame on that body (a link id past the Bullet links,
/// see LinkIndex()); the dynamics are the same, with fewer links to propagate. Each Bullet
/// link frame sits
/// at the link's centre of mass with axes along its principal axes of inertia (Bullet's
/// convention: diagonal link inertia); link_to_urdf() gives the URDF link frame in it.
/// Damping off (linear and angular damping 0), velocity clamp and impulse clamp off, gyroscopic
/// term on, no sleeping, finalizeMultiDof() called. No colliders are created: the simulator adds
/// them (see the joint-motor trap in the design brief).
///
/// Construction is configuration (throws std::runtime_error naming the source and the element);
/// the accessors and state setters are noexcept and do not allocate.

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <LinearMath/btTransform.h>
#include <urdf_model/model.h>

#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#ifndef BT_USE_DOUBLE_PRECISION
#error "exo::sim needs Bullet in double precision (pkg-config bullet-float64)"
#endif

namespace exo::sim {

/// Build options.
struct MultiBodyOptions {
  /// Pose of the URDF root link frame in the Bullet world.
  btTransform base_pose = btTransform::getIdentity();
  /// Fold links on fixed joints into their parent's rigid body (see the file comment).
  bool merge_fixed_links = false;
};

/// A btMultiBody built from a URDF, with the name maps and frame offsets the simulator needs.
/// Owns the btMultiBody; movable, not copyable (one owner of the physics object).
class UrdfMultiBody {
 public:
  /// Builds the multibody.
  /// @param[in] urdf    parsed URDF (exo::model::LoadUrdfFile() or the configured
  ///                    exoskeleton), validated
  /// @param[in] source  label for error messages
  /// @throws std::runtime_error naming `source` and the joint for joint types other than
  ///         revolute, continuous and fixed
  UrdfMultiBody(const urdf::ModelInterface& urdf, std::string_view source,
                const MultiBodyOptions& options = {});
  ~UrdfMultiBody();
  UrdfMultiBody(UrdfMultiBody&&) noexcept;
  UrdfMultiBody& operator=(UrdfMultiBody&&) noexcept;
  UrdfMultiBody(const UrdfMultiBody&) = delete;
  UrdfMultiBody& operator=(const UrdfMultiBody&) = delete;

  /// The Bullet object (add it to a btMultiBodyDynamicsWorld with addMultiBody()).
  [[nodiscard]] btMultiBody& multibody() noexcept { return *body_; }
  [[nodiscard]] const btMultiBody& multibody() const noexcept { return *body_; }

  /// Number of movable joints (revolute and continuous), in depth-first order.
  [[nodiscard]] int num_joints() const noexcept { return static_cast<int>(joint_links_.size()); }
  /// URDF name of movable joint j.
  [[nodiscard]] const std::string& joint_name(int j) const { return joint_names_[j]; }
  /// Bullet link index moved by movable joint j.
  [[nodiscard]] int joint_link(int j) const { return joint_links_[j]; }
  /// Link id of URDF link `name`: its Bullet link index, -1 for the root (the base), or for a
  /// link merged into its parent (merge_fixed_links) an id >= multibody().getNumLinks() that
  /// link_to_urdf(), UrdfLinkWorldTransform() and BodyKinematics accept; body_link() gives the
  /// Bullet link that carries it.
  /// @throws std::runtime_error when there is no such link
  [[nodiscard]] int LinkIndex(std::string_view name) const;
  /// Bullet link index (-1 = base) of the rigid body that carries link id `link`: `link`
  /// itself for a Bullet link, the carrier for a merged one.
  [[nodiscard]] int body_link(int link) const noexcept {
    return carrier_link_[static_cast<std::size_t>(link) + 1];
  }
  /// Index of movable joint `name` in [0, num_joints()).
  /// @throws std::runtime_error when there is no such movable joint
  [[nodiscard]] int JointIndex(std::string_view name) const;
  /// Pose of the URDF link frame of link id `link` in the Bullet link frame of body_link(link)
  /// (link = -1: the base).
  [[nodiscard]] const btTransform& link_to_urdf(int link) const { return link_to_urdf_[link + 1]; }

  /// Sets joint positions [rad] (dim num_joints(), order of joint_name()) and refreshes the
  /// cached link transforms (btMultiBody::forwardKinematics). Extra or missing entries: ignored.
  void SetJointPositions(std::span<const double> q) noexcept;
  /// Sets joint velocities [rad/s], dim num_joints().
  void SetJointVelocities(std::span<const double> qd) noexcept;
  /// Refreshes the cached link world transforms from the current joint positions; needed after
  /// stepSimulation(), whose cached transforms are one step stale.
  void UpdateKinematics() noexcept;
  /// World pose of URDF link `link`'s frame from the cached transforms (UpdateKinematics()).
  [[nodiscard]] btTransform UrdfLinkWorldTransform(int link) const noexcept;
  /// Adds each link's weight m g [N] at its centre of mass (what btMultiBodyDynamicsWorld does
  /// on every step), for callers that run the dynamics without a world.
  void AddGravity(const btVector3& gravity) noexcept;

 private:
  std::unique_ptr<btMultiBody> body_;
  std::vector<std::string> link_names_;    // index link + 1 (base first)
  std::vector<btTransform> link_to_urdf_;  // index link + 1
  std::vector<int> carrier_link_;          // index link + 1: Bullet link of the rigid body
  std::vector<std::string> joint_names_;
  std::vector<int> joint_links_;
  btAlignedObjectArray<btQuaternion> scratch_rotations_;
  btAlignedObjectArray<btVector3> scratch_origins_;
};

}  // namespace exo::sim
