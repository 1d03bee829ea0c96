#pragma once
/// @file
/// One exoskeleton joint drive (motor + harmonic drive gear) as the physics sees it, at the
/// joint (output) side: a torque command with a torque limit, joint friction and the encoder.
///
/// Friction torque magnitude at joint speed v [rad/s] (Stribeck curve):
///   F(v) = f_c + (f_s - f_c) exp(-(v / v_s)^2)   plus viscous  -b v.
/// The viscous part is an explicit joint torque (-b v, stable while b dt is well below the
/// joint's effective inertia). The dry part (static + Coulomb + Stribeck) depends on the speed:
///
/// Near rest (|v| below 4 v_s) it is a velocity constraint with a bounded impulse, the
/// formulation of a zero-velocity joint motor whose impulse limit is the friction torque: the
/// joint's velocity at the end of the sub-step must equal the stick target, with a friction
/// impulse |p| <= F(v) dt. JointConstraintSolver solves these constraints for all such joints of
/// the exoskeleton together, and with the hard stops, with the exact joint-space inverse mass
/// matrix, after Bullet's articulated-body pass (joint_constraint_solver.hpp). Below breakaway the
/// impulse stays inside its bound and the joint holds still without chatter; above it, the impulse
/// saturates and brakes with F(v) against the motion. Holding: the stick target is a velocity 0.2
/// (anchor - q) / dt towards the stick anchor (the angle where the joint stuck), so residual creep
/// is pulled back instead of accumulating; the anchor follows the joint while the impulse is
/// saturated (slipping).
///
/// Sliding fast, the constraint is not needed: once |v| exceeds 4 v_s (Stribeck term below
/// e^-16 of f_s - f_c) the dry friction is applied as an explicit torque -F(v) sign(v) and the
/// joint leaves the constraint set (motor_active() false), until |v| drops below 2 v_s
/// (hysteresis). The explicit torque cannot reverse the joint by more than F dt / I_eff in one
/// step (0.07 rad/s for the smallest unit against its bare link, below the 0.1 rad/s
/// switch-back speed), and the constraint takes over again near zero speed, so stick-slip is
/// still solved as a constraint. With friction disabled (f_s = f_c = 0) there is no constraint.
///
/// Quick-stop brake (SetBrake(T_b) with T_b > 0, the drive in Quick stop active): the motor
/// ignores the torque command and brakes the joint to standstill as fast as T_b allows, then
/// holds it there, evaluated every sub-step as a drive's own velocity loop is (not once per
/// SYNC: a velocity gain held over a 12.5 ms cycle is unstable on the light joints). It is the
/// same velocity constraint as the friction near rest, at every speed: target velocity 0 (with
/// the stick anchor's pull-back once stopped), impulse bound (F(v) + T_b) dt, the motor and the
/// dry friction acting together on the joint. The solved joint torque is split into friction
/// first (up to F(v), against the motion) and motor the rest (motor_torque_nm(), at most T_b),
/// which is what the drive reports as its torque actual.
///
/// Holding brake (SetHoldingBrake(T_h) with T_h > 0: the motor's spring-applied brake, engaged
/// while the drive's power stage does not hold the joint, docs/simulator.md "Holding brake"):
/// the same constraint with the bound (F(v) + T_b + T_h) dt, so the joint is stopped and held
/// with up to T_h besides friction. It is mechanical: the motor produces nothing
/// (motor_torque_nm() is the command, which the drive has set to 0), and the brake's torque is
/// not reported on the bus.
///
/// Encoder: position counts = round(q * counts_per_rev * gear_ratio / (2 pi)) on the motor side
/// (as 0x6064 in config/can/bus_map.yaml), velocity counts/s the same scale.
///
/// Construction is configuration (throws); the per-sub-step calls are noexcept and allocate
/// nothing.

#include <BulletDynamics/Featherstone/btMultiBody.h>

#include <cstdint>
#include <string>
#include <vector>

namespace exo::sim {

/// Joint friction, joint side.
struct FrictionParams {
  double stiction_nm = 0.0;         ///< breakaway torque f_s [N m], >= coulomb_nm
  double coulomb_nm = 0.0;          ///< Coulomb (sliding) torque f_c [N m], >= 0
  double viscous_nm_s = 0.0;        ///< viscous coefficient b [N m s/rad], >= 0
  double stribeck_velocity = 0.05;  ///< Stribeck velocity v_s [rad/s], > 0
};

/// Constant parameters of one drive (scenario/device parameters; loadable from YAML).
struct JointDriveParams {
  double torque_limit_nm = 1.0;  ///< |command| is clipped to this [N m at the joint], > 0
  FrictionParams friction;
  std::int32_t counts_per_rev = 16384;  ///< encoder counts per motor revolution, > 0
  double gear_ratio = 100.0;            ///< motor revolutions per joint revolution, > 0
};

/// What a drive carries from one sub-step to the next (everything but the joint's q and qd,
/// which Bullet holds); part of the simulator's SimState.
struct JointDriveState {
  double command_nm = 0.0;        ///< torque command after the limit [N m at the joint]
  double brake_nm = 0.0;          ///< quick-stop brake bound [N m], 0 = off
  double holding_brake_nm = 0.0;  ///< holding brake's torque [N m], 0 = released (or none)
  double last_dry_nm = 0.0;       ///< F(v) of the last sub-step [N m]
  double last_dt_s = 0.0;         ///< length of the last sub-step [s]
  double anchor_rad = 0.0;        ///< stick anchor: where the joint stuck [rad]
  bool sliding = false;           ///< explicit dry friction (fast sliding)
  bool motor_active = false;      ///< the friction or brake constraint is set
  double explicit_dry_nm = 0.0;   ///< explicit dry torque of the last sub-step [N m]
  double impulse_limit = 0.0;     ///< constraint bound of the coming sub-step [N m s]
  double target_velocity = 0.0;   ///< constraint target [rad/s]
  double applied_impulse = 0.0;   ///< solved impulse of the last constrained sub-step [N m s]
};

/// Default drive of an exoskeleton joint with URDF effort limit `effort_nm`: torque limit =
/// effort, friction f_s = 3 %, f_c = 2 % of it, b = 0.2 % of it per rad/s, v_s = 0.05 rad/s
/// (harmonic-drive units of this size start at a few per cent of their rated torque; an
/// assumption to be replaced by measured values), encoder 16384 counts x gear 100 (bus map).
JointDriveParams DefaultJointDriveParams(double effort_nm);

/// Friction magnitude F(v) of the dry part [N m] (see the file comment).
double DryFriction(const FrictionParams& p, double velocity_rad_s) noexcept;

/// See the file comment. The dry-friction constraint of a joint near rest is solved by a
/// JointConstraintSolver over all drives of the body.
class JointDriveModel {
 public:
  /// @param body  the exoskeleton multibody (must outlive the drive)
  /// @param link  Bullet link index of the joint (UrdfMultiBody::joint_link())
  /// @param name  joint name for messages
  /// @throws std::runtime_error naming the joint and the parameter when one is out of range
  JointDriveModel(btMultiBody& body, int link, const std::string& name,
                  const JointDriveParams& params);

  /// Sets the torque command [N m at the joint]; clipped to +-torque_limit_nm (NaN -> 0).
  /// @returns true when the command was clipped
  bool SetTorqueCommand(double torque_nm) noexcept;
  /// Quick-stop brake with at most `max_torque_nm` [N m at the joint] (clipped to
  /// torque_limit_nm; 0, negative or NaN: brake off, the torque command applies again). While
  /// braking the torque command is 0. See the file comment.
  void SetBrake(double max_torque_nm) noexcept;
  /// Holding brake engaged with `holding_nm` [N m at the joint] (not clipped to the motor's
  /// limit: the brake is not the motor); 0, negative or NaN: released. See the file comment.
  void SetHoldingBrake(double holding_nm) noexcept;
  /// Before each sub-step of `dt` [s]: adds the command and the viscous torque (and, sliding
  /// fast, the dry friction) to the joint; near rest, sets the friction constraint (impulse
  /// limit F(v) dt, stick target) for JointConstraintSolver; braking, the brake's constraint.
  void BeforeSubStep(double dt) noexcept;

  [[nodiscard]] double command_nm() const noexcept {
    return state_.command_nm;
  }  ///< after the limit
  /// Brake torque bound [N m] (0: not braking).
  [[nodiscard]] double brake_nm() const noexcept { return state_.brake_nm; }
  /// Holding brake's torque [N m] (0: released).
  [[nodiscard]] double holding_brake_nm() const noexcept { return state_.holding_brake_nm; }
  /// Torque the motor produced in the last sub-step [N m at the joint]: the command after the
  /// limit, or while braking the motor's share of the brake constraint's torque.
  [[nodiscard]] double motor_torque_nm() const noexcept;
  /// Dry friction torque applied in the last sub-step [N m] (the constraint's impulse / dt, or
  /// the explicit torque while sliding).
  [[nodiscard]] double dry_friction_nm() const noexcept;
  /// Whether the dry friction is a constraint in the coming sub-step (set by BeforeSubStep();
  /// false while sliding fast or with friction disabled).
  [[nodiscard]] bool motor_active() const noexcept { return state_.motor_active; }
  /// The constraint for JointConstraintSolver: impulse bound F(v) dt [N m s] (0: none) and the
  /// joint velocity it aims at [rad/s]; SetStickImpulse() stores the solved impulse [N m s].
  [[nodiscard]] double stick_impulse_limit() const noexcept { return state_.impulse_limit; }
  [[nodiscard]] double stick_target_velocity() const noexcept { return state_.target_velocity; }
  void SetStickImpulse(double impulse) noexcept { state_.applied_impulse = impulse; }
  [[nodiscard]] int link() const noexcept { return link_; }           ///< Bullet link index
  [[nodiscard]] double position_rad() const noexcept;                 ///< true joint angle [rad]
  [[nodiscard]] double velocity_rad_s() const noexcept;               ///< true joint speed [rad/s]
  [[nodiscard]] std::int32_t EncoderCounts() const noexcept;          ///< position [counts]
  [[nodiscard]] std::int32_t EncoderVelocityCounts() const noexcept;  ///< speed [counts/s]
  /// Joint angle [rad] per encoder count.
  [[nodiscard]] double rad_per_count() const noexcept { return rad_per_count_; }
  [[nodiscard]] const JointDriveParams& params() const noexcept { return params_; }
  /// What the drive carries between sub-steps (SimState).
  [[nodiscard]] const JointDriveState& state() const noexcept { return state_; }
  /// Restores a state() taken from a drive with the same parameters.
  void SetState(const JointDriveState& state) noexcept { state_ = state; }

 private:
  btMultiBody* body_;
  int link_;
  JointDriveParams params_;
  double rad_per_count_;
  JointDriveState state_;
  /// Sliding speeds, in Stribeck velocities: explicit above kSlideEnter, motor below kSlideExit.
  static constexpr double kSlideEnter = 4.0;
  static constexpr double kSlideExit = 2.0;
  /// Fraction of the stick-anchor error the constraint removes per step.
  static constexpr double kAnchorGain = 0.2;
};

}  // namespace exo::sim
