#pragma once
/// @file
/// The contract between the control law (controller/…/law/: classification, BAS, FCM with the
/// intention distinction module, feed-forward, the FF and VMC baselines) and the controller's
/// runtime (controller/…/runtime/: bus, cycle, signals in, torques out, safety supervisor).
///
/// The runtime fills a ControlInput once per cycle from the drives' TPDOs and the three F/T
/// sensors (tared, low-pass filtered, in each sensor's own frame), calls ControlLaw::Compute(),
/// and hands ControlTerms::tau_cmd to the safety supervisor, which alone decides what reaches
/// the drives. The law never talks to the bus and never sees the supervisor's limits.
///
/// Conventions (docs/models.md): joints in chain order SC1 SC2 SH1 SH2 EL1 EL2 WR1 WR2 WR3;
/// wrenches are 6-vectors [Fx Fy Fz Tx Ty Tz] in the sensor frame, x along the segment towards
/// distal; the wrench a sensor reports is the one the human applies to the exoskeleton's cuff
/// (so tau = J^T w pushes the exoskeleton the way the person pushes), torque about the sensor
/// origin. exo::sim reports exactly that: StrapState is the wrench on the cuff (the strap pulls
/// the cuff towards where the human holds it) and WrenchInSensorFrame() moves it to the
/// ft_* frame's axes and origin (sim/src/ft_sensor_model.cpp, sim/src/device_sim_bus.cpp).

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <string_view>

#include "exo/controller/vocabulary.hpp"

namespace exo::controller {

/// The three binding points, in chain order; also the index into per-cuff arrays.
enum class Cuff : std::uint8_t { kUpperArm = 0, kForearm = 1, kHand = 2 };

/// The control methods of the paper's experiments, all run by the same binary.
enum class Method : std::uint8_t {
  kFeedForward,  ///< "ff": feed-forward + decoupled J^T F force control at each cuff
  kVirtualMass,  ///< "vmc": virtual mass control, acceleration feedback through the inverse
                 ///< dynamics (the paper's reference, zimmermann2020iros; ANYexo)
  kBas,          ///< "bas": feed-forward + binding alignment strategy
  kFcm,          ///< "fcm": feed-forward + full-arm coordination mechanism
  kBasFcm,       ///< "bas+fcm": feed-forward + BAS + FCM (the paper's method)
};

/// What the law is given each cycle. Filled by the runtime; no heap memory.
struct ControlInput {
  JointVector q = JointVector::Zero();    ///< joint positions [rad]
  JointVector qd = JointVector::Zero();   ///< joint velocities (filtered) [rad/s]
  JointVector qdd = JointVector::Zero();  ///< joint accelerations (filtered) [rad/s^2]
  /// Interaction wrench at UA, FA, HA: tared, low-pass filtered, sensor frame [N, N m].
  std::array<Wrench, kCuffs> wrench{Wrench::Zero(), Wrench::Zero(), Wrench::Zero()};
  double dt = 0.0;  ///< cycle period [s]
  /// The joint torque the drives apply from this SYNC until the next [N m]: the command the
  /// master sent in the previous cycle (after the supervisor), which each drive latched at this
  /// SYNC (at activation: the drives' hold torque). The wrench-balance acceleration estimate
  /// uses it (acceleration_estimate.hpp); the drives' own 0x6077 reports the torque of the
  /// cycle before, one cycle older.
  JointVector tau_applied = JointVector::Zero();
};

/// Everything the law computed in one cycle, for the command and for the signal log.
/// Terms a method does not use stay zero.
struct ControlTerms {
  JointVector tau_cmd = JointVector::Zero();       ///< tau_com + tau_ft [N m] (before safety)
  JointVector tau_com = JointVector::Zero();       ///< feed-forward M qdd + h + g + f [N m]
  JointVector tau_friction = JointVector::Zero();  ///< the friction part f(qd) of tau_com [N m]
  JointVector tau_gravity = JointVector::Zero();   ///< the gravity part g(q) of tau_com [N m]
  JointVector tau_ft = JointVector::Zero();        ///< force feedback (BAS + FCM, or FF/VMC) [N m]
  JointVector tau_bas = JointVector::Zero();       ///< binding alignment part [N m]
  JointVector tau_fcm = JointVector::Zero();       ///< full-arm coordination part [N m]
  /// BAS gains per cuff and pair: [cuff][0] for (F_y, T_z), [cuff][1] for (F_z, T_y).
  std::array<std::array<double, 2>, kCuffs> k_f{};  ///< on the major force [-]
  std::array<std::array<double, 2>, kCuffs> k_t{};  ///< on the assistant torque [-]
  double k_c_elbow = 0.0;                           ///< FCM coordination gain k_c^e [-]
  double k_c_wrist = 0.0;                           ///< FCM coordination gain k_c^w [-]
  /// Intention distinction outcome at FA and HA: 0 undefined/none, 1 joint-, 2 target-oriented.
  std::uint8_t intent_elbow = 0;
  std::uint8_t intent_wrist = 0;
  // Added by the law; zero where a method does not use them.
  JointVector tau_inertia = JointVector::Zero();   ///< the inertia part s_M M qdd of tau_com [N m]
  JointVector tau_coriolis = JointVector::Zero();  ///< the Coriolis part s_h h of tau_com [N m]
  double p_c_elbow = 0.0;  ///< IDM ratio p_c^e (0 unless target-oriented) [-]
  double p_c_wrist = 0.0;  ///< IDM ratio p_c^w [-]
  /// The person's torque on the joints, tau_h = sum_i J_i^T w_i (all methods) [N m]
  JointVector tau_human = JointVector::Zero();
  /// The breakaway assistance, part of tau_friction (feed_forward.hpp) [N m]
  JointVector tau_breakaway = JointVector::Zero();
  /// tau_net = tau_applied + tau_h - h - g - f = M qdd_hat, the wrench balance [N m]
  JointVector tau_net = JointVector::Zero();
};

/// One control method. Compute() is the real-time call: noexcept, no allocation, no I/O.
class ControlLaw {
 public:
  virtual ~ControlLaw() = default;
  ControlLaw() = default;
  ControlLaw(const ControlLaw&) = delete;
  ControlLaw& operator=(const ControlLaw&) = delete;

  [[nodiscard]] virtual Method method() const noexcept = 0;
  /// Forgets internal state (none of the five methods keeps any since issue 17) and starts from
  /// `input`.
  virtual void Reset(const ControlInput& input) noexcept = 0;
  /// One cycle: fills `terms` (every field, zeroing those the method does not use).
  virtual void Compute(const ControlInput& input, ControlTerms& terms) noexcept = 0;
};

/// "ff", "vmc", "bas", "fcm", "bas+fcm".
std::string_view ToString(Method m) noexcept;

}  // namespace exo::controller
