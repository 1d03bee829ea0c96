#pragma once
/// @file
/// The simulator's physics core: one double-precision btMultiBodyDynamicsWorld holding the
/// exoskeleton and (optionally) one subject's arm, the straps that bind them, and the
/// exoskeleton's joint drives (torque command, friction, encoder).
///
/// Frames: both bodies are fixed-base btMultiBodys whose URDF root frames (exoskeleton
/// `base_link`, arm `thorax`) coincide with the world frame at the sternoclavicular (SC) joint:
/// x anterior, y left, z up, gravity (0, 0, -9.81) m/s^2 by default (docs/models.md). Both
/// chains share the zero pose (arm hanging, elbow extended, every link frame world-aligned);
/// the straps are built there, so the zero pose of both bodies is the unloaded donning pose
/// (plus the straps' donning offsets).
///
/// Time: Step(n) advances n fixed sub-steps of WorldParams::sub_step_s (1 ms by default, any
/// finer step by configuration), each one btMultiBodyDynamicsWorld::stepSimulation(dt, 0) (no
/// internal sub-stepping or interpolation). Order inside one sub-step at time t:
///   1. the ArmTorqueSource (the human motor model) is asked for the arm's joint torques from
///      the state at t (kinematics, strap states and drive states are current) and they are
///      added (addJointTorque);
///   2. each strap's wrench computed from the state at t is applied to both bodies;
///   3. each drive adds its command and viscous torque and either sets its dry-friction
///      constraint (near rest) or, sliding fast, adds its dry friction as a torque
///      (JointDriveModel);
///   4. Bullet steps (CollisionFreeMultiBodyWorld: gravity, articulated-body dynamics; then,
///      per body, the drives' friction constraints and the hard stops, solved together by a
///      JointConstraintSolver; semi-implicit Euler);
///   5. t += dt; both bodies' kinematics are refreshed (forwardKinematics, link velocities) and
///      every strap's wrench is recomputed, so after Step() all outputs belong to the new time.
/// The bodies have no colliders and there is no contact between them or with anything else:
/// the straps are the only coupling. The world is a CollisionFreeMultiBodyWorld (below), which
/// steps bodies without the colliders Bullet's island code needs (with the stock world, a motor
/// or limit whose link has no collider is silently never solved). Links on fixed joints
/// (sensors, cuffs, the hand's end frame) are merged into their parent's rigid body
/// (MultiBodyOptions::merge_fixed_links) and stay addressable as frames. Link damping 0,
/// velocity clamps off (exo::sim::UrdfMultiBody). Joint hard stops at the URDF limits of both
/// bodies (JointConstraintSolver: inelastic, speculative, so a joint lands on its limit
/// instead of passing it; a row exists only while a joint is at its limit or would cross it
/// within the sub-step, so a free joint costs nothing).
///
/// Construction is configuration (throws std::runtime_error naming the item); Step() and the
/// accessors are noexcept and allocate nothing.

#include <BulletCollision/BroadphaseCollision/btDbvtBroadphase.h>
#include <BulletCollision/CollisionDispatch/btCollisionDispatcher.h>
#include <BulletCollision/CollisionDispatch/btDefaultCollisionConfiguration.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <urdf_model/model.h>

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "exo/sim/body_kinematics.hpp"
#include "exo/sim/joint_constraint_solver.hpp"
#include "exo/sim/joint_drive_model.hpp"
#include "exo/sim/multibody_builder.hpp"
#include "exo/sim/strap_model.hpp"

namespace exo::sim {

/// Constant parameters of the Bullet world.
struct WorldParams {
  double sub_step_s = 1e-3;            ///< physics step [s], in (0, 0.01]
  btVector3 gravity{0.0, 0.0, -9.81};  ///< world frame [m/s^2]
  /// Gauss-Seidel sweeps at most of the joint constraint solver (friction and stops; it stops
  /// earlier once converged) and of Bullet's multibody solver (no constraints of it are used),
  /// >= 1
  int solver_iterations = 100;
  bool joint_limits = true;  ///< hard stops at the URDF limits, both bodies
  bool friction = true;      ///< drive friction (false: frictionless joints)
  /// The joint constraint solver's exact pivoting step (false: Gauss-Seidel only, the
  /// independent reference the tests compare it with).
  bool joint_solver_pivoting = true;
};

/// Everything the scene is built from (scenario parameters; loadable from YAML).
struct SceneParams {
  WorldParams world;
  /// Straps (built only with an arm). Default: DefaultStrapParams("UA"), ("FA"), ("HA").
  std::vector<StrapParams> straps = {DefaultStrapParams("UA"), DefaultStrapParams("FA"),
                                     DefaultStrapParams("HA")};
  /// When the straps engage (the donning phase); default: strapped from t = 0.
  StrapEngagement engagement;
  /// One per exoskeleton joint in chain order; empty = DefaultJointDriveParams(URDF effort).
  std::vector<JointDriveParams> drives;
};

/// btMultiBodyDynamicsWorld for multibodies without colliders, stepping exactly what such
/// bodies need. One stepSimulation(dt, 0, dt) of it, per body: gravity m g at every link's
/// centre of mass (Bullet's applyGravity()), Featherstone's articulated-body pass (Bullet's own
/// computeAccelerationsArticulatedBodyAlgorithmMultiDof: the velocities after the applied
/// forces), then every multibody constraint of the world (joint motors, joint limits) solved as
/// one group by the btMultiBodyConstraintSolver (projected Gauss-Seidel, the world's solver
/// iterations) and its velocity change applied, then the positions integrated
/// (stepPositionsMultiDof): the semi-implicit Euler step of btMultiBodyDynamicsWorld. An
/// optional hook runs between the articulated-body pass and Bullet's constraint solver (SimWorld
/// solves its joint constraints there); the solver runs only when the world has multibody
/// constraints (SimWorld adds none). Left out,
/// as dead work without colliders: collision detection and islands (the stock world solves a
/// constraint only inside an island built from colliders), the predicted and collider
/// transforms, and the forward-kinematics pass at the start of each step (nothing in the step
/// reads the cached link transforms; callers that read them refresh them after the step, as
/// SimWorld does). Rigid bodies and contacts are not supported; RK4 integration neither.
class CollisionFreeMultiBodyWorld : public btMultiBodyDynamicsWorld {
 public:
  CollisionFreeMultiBodyWorld(btDispatcher* dispatcher, btBroadphaseInterface* broadphase,
                              btMultiBodyConstraintSolver* solver,
                              btCollisionConfiguration* configuration);
  void solveConstraints(btContactSolverInfo& info) override;
  void predictUnconstraintMotion(btScalar time_step) override;
  void integrateTransforms(btScalar time_step) override;

  /// Called with `context` and the step [s] after the articulated-body pass of every step.
  using VelocityHook = void (*)(void* context, double dt) noexcept;
  void SetVelocityHook(VelocityHook hook, void* context) noexcept {
    hook_ = hook;
    hook_context_ = context;
  }

 private:
  btMultiBodyConstraintSolver* solver_;
  VelocityHook hook_ = nullptr;
  void* hook_context_ = nullptr;
};

class SimWorld;

/// The physics part of the simulator's state (SimState, exo/sim/devices/sim_state.hpp): what
/// SimWorld carries from one sub-step to the next. With it, a world built from the same
/// configuration continues bit for bit as the one it was taken from.
struct WorldState {
  double time_s = 0.0;          ///< simulated time [s]
  std::uint64_t sub_steps = 0;  ///< sub-steps taken
  std::vector<double> exo_q;    ///< exoskeleton joint positions [rad], exo().joint_name() order
  std::vector<double> exo_qd;   ///< and velocities [rad/s]
  std::vector<double>
      arm_q;  ///< arm joint positions [rad], arm().joint_name() order (no arm: empty)
  std::vector<double> arm_qd;           ///< and velocities [rad/s]
  std::vector<JointDriveState> drives;  ///< per exoskeleton joint
  /// Joint constraint solvers' warm starts [N m s] (JointConstraintSolver::drive_warm_start()).
  std::vector<double> exo_drive_warm_start;
  std::vector<double> exo_stop_warm_start;
  std::vector<double> arm_stop_warm_start;
  /// Where the straps were closed (StrapEngagement): per strap its attachment frame in the
  /// human segment's frame, origin [m] then the rotation matrix row by row (12 per strap);
  /// empty while not yet closed.
  std::vector<double> strap_seats;
};

/// The hook through which a human motor model drives the arm: called once per sub-step (step
/// 1 of the order in the file comment). Real-time path: noexcept, no allocation.
class ArmTorqueSource {
 public:
  ArmTorqueSource() = default;
  ArmTorqueSource(const ArmTorqueSource&) = delete;
  ArmTorqueSource& operator=(const ArmTorqueSource&) = delete;
  virtual ~ArmTorqueSource() = default;
  /// @param world     the world at time `time_s`: arm_kinematics(), exo_kinematics(),
  ///                  strap(i).state() and the drives are current
  /// @param time_s    simulated time at the start of this sub-step [s]
  /// @param dt_s      sub-step length [s]
  /// @param tau_nm    out: joint torques [N m] in the arm's joint order (arm().joint_name()),
  ///                  zeroed before the call; the world applies them for this sub-step
  virtual void ComputeArmTorques(const SimWorld& world, double time_s, double dt_s,
                                 std::span<double> tau_nm) noexcept = 0;
};

/// See the file comment. Not copyable or movable (Bullet holds pointers into it).
class SimWorld {
 public:
  /// @param exo_urdf  the configured exoskeleton (exo::model::LoadConfiguredExoskeleton)
  /// @param arm_urdf  the subject's arm (exo::model::GenerateArmUrdf, loaded), or null for
  ///                  the exoskeleton alone (no straps then)
  /// @throws std::runtime_error naming the parameter, strap, drive or joint at fault
  SimWorld(const urdf::ModelInterface& exo_urdf, const urdf::ModelInterface* arm_urdf,
           const SceneParams& params = {});
  ~SimWorld();
  SimWorld(const SimWorld&) = delete;
  SimWorld& operator=(const SimWorld&) = delete;

  /// Advances `sub_steps` sub-steps (see the file comment).
  void Step(int sub_steps) noexcept;
  /// An extra torque [N m] on joint `joint` of the exoskeleton (`arm` false: exo().joint_name()
  /// order; a push on the link by something else than its drive, added every sub-step after
  /// the drives, step 3) or of the arm (`arm` true: arm().joint_name() order; added to the
  /// ArmTorqueSource's torques, step 1, so arm_torques() includes it) until set again (0:
  /// none). Fault injection's hard_stop and jerk; an out-of-range joint is ignored. Not part
  /// of State().
  void SetExtraTorque(bool arm, int joint, double torque_nm) noexcept;
  /// Sets the hook for the arm's joint torques (null: none); it must outlive its use.
  void SetArmTorqueSource(ArmTorqueSource* source) noexcept { arm_source_ = source; }

  /// Sets the exoskeleton's joint positions [rad] and velocities [rad/s] (joint order of
  /// exo().joint_name(); a shorter span leaves the rest) and refreshes kinematics and straps.
  /// @returns false, and changes nothing, when a value is not finite or a position lies outside
  /// its joint's hard stops (the URDF limits, with joint_limits on) by more than
  /// kStateLimitTolerance: the stops would throw such a joint back at once.
  [[nodiscard]] bool SetExoState(std::span<const double> q, std::span<const double> qd) noexcept;
  /// The same for the arm (true and no-op without one).
  [[nodiscard]] bool SetArmState(std::span<const double> q, std::span<const double> qd) noexcept;
  /// How far SetExoState()/SetArmState() accept a position past a stop [rad] (rounding of a
  /// pose at the limit; a stop's own penetration in a run is far smaller than a degree).
  static constexpr double kStateLimitTolerance = 1e-9;
  /// Refreshes both bodies' kinematics and recomputes the straps (after editing Bullet state
  /// directly).
  void Refresh() noexcept;
  /// Sets exoskeleton joint j's position [rad] and velocity [rad/s] as a motion source (Mixed
  /// HIL: a real drive's measured motion), without the checks of SetExoState() and without a
  /// refresh: call Refresh() after the last one, before Step(). Non-finite values are ignored.
  void PrescribeExoJoint(int j, double q, double qd) noexcept;

  /// The state of the world (allocates: not for the real-time path).
  [[nodiscard]] WorldState State() const;
  /// Sets the world to a State() of a world built from the same configuration, so that it
  /// continues bit for bit as that one did; kinematics and straps are refreshed.
  /// @throws std::runtime_error naming the entry whose size does not fit this world (the world
  ///         is left unchanged then)
  void SetState(const WorldState& state);

  [[nodiscard]] double time_s() const noexcept { return time_s_; }  ///< simulated time [s]
  [[nodiscard]] std::uint64_t sub_steps() const noexcept { return sub_steps_; }
  [[nodiscard]] const SceneParams& params() const noexcept { return params_; }
  [[nodiscard]] UrdfMultiBody& exo() noexcept { return *exo_; }
  [[nodiscard]] const UrdfMultiBody& exo() const noexcept { return *exo_; }
  [[nodiscard]] bool has_arm() const noexcept { return arm_ != nullptr; }
  /// The arm; only when has_arm().
  [[nodiscard]] UrdfMultiBody& arm() noexcept { return *arm_; }
  [[nodiscard]] const UrdfMultiBody& arm() const noexcept { return *arm_; }
  [[nodiscard]] const BodyKinematics& exo_kinematics() const noexcept { return *exo_kin_; }
  /// Only when has_arm().
  [[nodiscard]] const BodyKinematics& arm_kinematics() const noexcept { return *arm_kin_; }
  [[nodiscard]] int num_straps() const noexcept { return static_cast<int>(straps_.size()); }
  [[nodiscard]] const StrapModel& strap(int i) const noexcept {
    return straps_[static_cast<std::size_t>(i)];
  }
  /// Index of the strap called `name`; -1 if none.
  [[nodiscard]] int StrapIndex(std::string_view name) const noexcept;
  /// Drive of exoskeleton joint j (exo().joint_name(j)).
  [[nodiscard]] JointDriveModel& drive(int j) noexcept {
    return *drives_[static_cast<std::size_t>(j)];
  }
  [[nodiscard]] const JointDriveModel& drive(int j) const noexcept {
    return *drives_[static_cast<std::size_t>(j)];
  }
  /// Arm joint torques applied in the last sub-step [N m], arm joint order.
  [[nodiscard]] std::span<const double> arm_torques() const noexcept { return arm_tau_; }
  [[nodiscard]] btMultiBodyDynamicsWorld& bullet() noexcept { return *world_; }
  /// The exoskeleton's joint constraints (drive friction and stops).
  [[nodiscard]] const JointConstraintSolver& exo_solver() const noexcept { return *exo_solver_; }
  /// The arm's (stops); only when has_arm().
  [[nodiscard]] const JointConstraintSolver& arm_solver() const noexcept { return *arm_solver_; }

 private:
  /// Hard stops of every revolute joint of `body` with URDF limits.
  static std::vector<JointStop> Stops(const UrdfMultiBody& body, const urdf::ModelInterface& urdf);
  static bool StateFits(const UrdfMultiBody& body, const std::vector<JointStop>& stops,
                        std::span<const double> q, std::span<const double> qd) noexcept;

  SceneParams params_;
  std::unique_ptr<btDefaultCollisionConfiguration> configuration_;
  std::unique_ptr<btCollisionDispatcher> dispatcher_;
  std::unique_ptr<btDbvtBroadphase> broadphase_;
  std::unique_ptr<btMultiBodyConstraintSolver> solver_;
  std::unique_ptr<CollisionFreeMultiBodyWorld> world_;
  std::unique_ptr<UrdfMultiBody> exo_;
  std::unique_ptr<UrdfMultiBody> arm_;
  std::unique_ptr<BodyKinematics> exo_kin_;
  std::unique_ptr<BodyKinematics> arm_kin_;
  std::vector<std::unique_ptr<JointDriveModel>> drives_;
  std::unique_ptr<JointConstraintSolver> exo_solver_;
  std::unique_ptr<JointConstraintSolver> arm_solver_;
  std::vector<JointStop> exo_stops_;  // the solvers' stops, for SetExoState()/SetArmState()
  std::vector<JointStop> arm_stops_;
  std::vector<StrapModel> straps_;
  /// The straps were closed (StrapEngagement): from the start without a donning phase, else at
  /// the first Refresh() at or after attach_s. Saved in WorldState::strap_seats.
  bool straps_seated_ = false;
  std::vector<double> arm_tau_;
  std::vector<double> arm_extra_tau_;
  std::vector<double> exo_extra_tau_;
  ArmTorqueSource* arm_source_ = nullptr;
  double time_s_ = 0.0;
  std::uint64_t sub_steps_ = 0;
};

}  // namespace exo::sim
