#pragma once
/// @file
/// A strap: the explicit 6-DoF spring-damper that binds a human arm segment (upper arm,
/// forearm, hand) to an exoskeleton cuff (cuff_ua, cuff_fa, cuff_ha). Bullet's spring
/// constraints do not work between multibodies, so the wrench is computed here from the two
/// bodies' states and applied with addLinkForce/addLinkTorque on both, every sub-step.
///
/// Frames (all right-handed, SI):
/// - cuff frame C: the exoskeleton URDF frame `cuff_*` (the sensor's axes on the limb axis:
///   x along the segment towards distal, y anterior, z lateral in the zero pose).
/// - attachment frame A: a frame fixed to the human segment's URDF link frame; it is where the
///   cuff frame would sit if the strap were unloaded. Nominal A = C at the donning pose (the
///   state of both bodies when the strap is built, normally the common zero pose); the donning
///   offset moves A on the segment: A = A_nominal * offset, offset given in A_nominal's axes.
/// - Displacement d = R_A^T (p_C - p_A) [m], rotation error r = log(R_A^T R_C) [rad] (rotation
///   vector, |r| <= pi), relative velocities of the cuff against the human material point at p_C,
///   all in A's axes. Wrench on the cuff, in A's axes, about p_C:
///     F = -K_t d - D_t v_rel,   T = -K_r r - D_r w_rel   (per-axis diagonal gains).
///   The human segment gets exactly the opposite wrench about the same point p_C, so the pair
///   conserves linear and angular momentum. addLinkForce acts at a link's centre of mass, so
///   each side also gets the moment (p_C - com) x F.
/// Example: with both bodies held at the donning pose and a pure translational offset o, d = -o
/// and F = K_t o: the strap pulls the cuff towards where it is worn.

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <LinearMath/btTransform.h>

#include <string>

#include "exo/sim/body_kinematics.hpp"

namespace exo::sim {

/// Constant parameters of one strap (scenario parameters; loadable from YAML).
struct StrapParams {
  std::string name;        ///< label, e.g. "UA"
  std::string human_link;  ///< URDF link of the arm segment, e.g. "upper_arm"
  std::string cuff_link;   ///< URDF link of the exoskeleton cuff, e.g. "cuff_ua"
  /// Donning offset, translation of A against A_nominal, in A_nominal's axes [m].
  btVector3 offset_position{0, 0, 0};
  /// Donning offset, rotation of A against A_nominal as a rotation vector (axis x angle) in
  /// A_nominal's axes [rad].
  btVector3 offset_rotation{0, 0, 0};
  /// Translational stiffness along A's x (long axis), y, z [N/m], >= 0.
  btVector3 stiffness_linear{2000, 4500, 4500};
  /// Translational damping along A's x, y, z [N s/m], >= 0.
  btVector3 damping_linear{20, 20, 20};
  /// Rotational stiffness about A's x (long axis), y, z [N m/rad], >= 0.
  btVector3 stiffness_angular{2, 12, 12};
  /// Rotational damping about A's x, y, z [N m s/rad], >= 0.
  btVector3 damping_angular{0.01, 0.05, 0.05};
};

/// The default straps UA, FA, HA (arm links upper_arm/forearm/hand, cuffs cuff_ua/fa/ha), no
/// donning offset. Stiffness from the measured upper-arm interface data in the design brief:
/// 2 N/mm along the limb (the skin shears most easily), 4.5 N/mm across it (soft tissue under
/// the cuff), 2 N m/rad about the long axis, 12 N m/rad about the others. Damping: about 0.3 of
/// critical against the segment (UA: m 1.8 kg, I 0.004 / 0.014 kg m^2 long / across; FA: 1.05 kg,
/// 0.001 / 0.005; HA: 0.4 kg, 0.0003 / 0.0008), with the explicit-damper bound D dt / m < 0.5 at
/// dt = 1 ms kept for the lightest side (the exoskeleton's wrist links, about 3e-4 kg m^2).
StrapParams DefaultStrapParams(const std::string& name);

/// The donning phase of all straps: when they engage (scenario timing; config/sim.yaml
/// `straps:`, docs/simulator.md "Donning"). Before attach_s the arm rests in the open cuffs and
/// the straps carry no load (wrench exactly zero), which is when the controller tares its F/T
/// sensors; from attach_s the strap wrench is scaled by a smoothstep 3 x^2 - 2 x^3,
/// x = (t - attach_s) / engage_s, so it grows from zero with zero slope and is whole at
/// attach_s + engage_s (no jump in force or in its rate). Equivalent to ramping stiffness and
/// damping together. At attach_s every strap is closed where the cuff is (StrapModel::Seat: the
/// attachment frame re-taken from both bodies' state then, plus the donning offset), as a cuff
/// is closed around the arm wherever the arm rests in it: what the exoskeleton sagged before
/// (during its drives' CiA 402 walk) stays as a misalignment, not as a strap load that would
/// yank the light wrist links into place.
/// attach_s = engage_s = 0 (the default) is strapped from the start.
struct StrapEngagement {
  double attach_s = 0.0;  ///< time the straps begin to engage [s], in [0, 3600]
  double engage_s = 0.0;  ///< duration of the ramp-in [s], in [0, 10]; 0 = a step at attach_s

  /// The wrench factor at simulated time `time_s` [s], in [0, 1] (see the struct comment).
  [[nodiscard]] double Factor(double time_s) const noexcept;
  /// @throws std::runtime_error naming the key when a value is out of its range
  void Validate() const;
};

/// The strap's last computed state. Forces and torques are what the human applies to the
/// exoskeleton (on the cuff); the human segment receives the opposite.
struct StrapState {
  btVector3 force{0, 0, 0};         ///< on the cuff, world axes [N]
  btVector3 torque{0, 0, 0};        ///< on the cuff about `point`, world axes [N m]
  btVector3 point{0, 0, 0};         ///< p_C, the cuff frame origin, world [m]
  btVector3 displacement{0, 0, 0};  ///< d, A's axes [m]
  btVector3 rotation{0, 0, 0};      ///< r, A's axes [rad]
  btTransform attachment = btTransform::getIdentity();  ///< A in world
};

/// See the file comment. Holds link indices and constant frames; the bodies are passed in.
class StrapModel {
 public:
  /// Builds the strap with A_nominal = the cuff frame in the current state of both bodies (the
  /// donning pose); `human` and `exo` must be Refresh()ed.
  /// @throws std::runtime_error naming the strap and the link when a link does not exist or a
  ///         gain is negative or not finite
  StrapModel(const StrapParams& params, const BodyKinematics& human, const BodyKinematics& exo);

  /// Closes the strap where the bodies are now: A_nominal = the cuff frame in their current
  /// state, then the donning offset on it (the engagement of the donning phase; noexcept).
  void Seat(const BodyKinematics& human, const BodyKinematics& exo) noexcept;
  /// Sets A in the human segment's URDF link frame (a saved seat; SimWorld::SetState).
  void SetSeat(const btTransform& segment_to_attachment) noexcept {
    segment_to_attachment_ = segment_to_attachment;
  }
  /// Computes the wrench from the bodies' last Refresh() (noexcept, no allocation), times
  /// `engagement` in [0, 1] (StrapEngagement::Factor; 1 = fully strapped).
  void Compute(const BodyKinematics& human, const BodyKinematics& exo,
               double engagement = 1.0) noexcept;
  /// Adds the last computed wrench to both bodies (addLinkForce/addLinkTorque, world frame).
  void Apply(const BodyKinematics& human, const BodyKinematics& exo) const noexcept;

  [[nodiscard]] const StrapParams& params() const noexcept { return params_; }
  [[nodiscard]] const StrapState& state() const noexcept { return state_; }
  /// Bullet link index of the rigid body carrying the human segment's frame.
  [[nodiscard]] int human_link() const noexcept { return human_link_; }
  /// Bullet link index of the rigid body carrying the cuff frame (with merged fixed links, the
  /// link the cuff is folded into).
  [[nodiscard]] int cuff_link() const noexcept { return cuff_link_; }
  /// A in the human segment's URDF link frame (nominal x offset).
  [[nodiscard]] const btTransform& segment_to_attachment() const noexcept {
    return segment_to_attachment_;
  }

 private:
  StrapParams params_;
  int human_frame_ = 0;  // link ids (UrdfMultiBody::LinkIndex) of the two frames
  int cuff_frame_ = 0;
  int human_link_ = 0;  // Bullet links that carry them
  int cuff_link_ = 0;
  btTransform segment_to_attachment_;
  StrapState state_;
};

/// Rotation vector (axis x angle, angle in [0, pi]) of a rotation [rad].
btVector3 RotationVector(const btMatrix3x3& rotation) noexcept;
/// Rotation matrix of a rotation vector [rad] (Rodrigues).
btMatrix3x3 RotationFromVector(const btVector3& rotation_vector) noexcept;

}  // namespace exo::sim
