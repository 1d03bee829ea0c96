#pragma once
/// @file
/// The human motor model: the joint torques [N m] with which the simulated person leads a task.
///
///   tau_h = sat( tau_c + (b + k |tau_c|) n(t) ),
///   tau_c = s_ff (M(q) qdd_ref + h(q, qd) + g(q)) + Kp (q_ref - q) + Kd (qd_ref - qd)
///           + J_h(q)^T ( K_h (p_ref - p_h(q)) + D_h (pd_ref - J_h(q) qd) )   [hand tasks]
///
/// The bracket is the person's internal model of their own arm (feed-forward; s_ff < 1 makes it
/// imperfect; it knows nothing of an exoskeleton), Kp and Kd are the finite joint stiffness and
/// viscosity of a moving human arm, and sat() clips each joint at the subject's maximum
/// voluntary torque. In a target-oriented task (the reference has a hand target) the person
/// also drives the hand point (frame `hand_end`, p_h, its 3 x 9 position Jacobian J_h, arm base
/// axes) towards the intended hand motion with the hand impedance K_h, D_h: the intent is in
/// task space, so a lag of the hand behind the target (an exoskeleton that does not follow)
/// is answered by a push along the intended hand motion, shared by all the arm's joints as J_h^T
/// shares it, which the straps carry to the cuffs. Joint-oriented tasks (pendulums) have no hand
/// target and only the joint impedance acts. With an exoskeleton attached, any
/// resistance the internal model does not know about is taken up only by Kp and Kd, so it shows
/// up as tracking deviation (about tau_resist / Kp at low speed) and as strap force, as it does
/// for a person. Human effort (integral of tau^2 and |tau|) is the fatigue proxy.
///
/// (b + k |tau_c|) n(t) is the optional signal-dependent motor noise (MotorNoiseParams; off by
/// default): its standard deviation grows with the motor command (Harris and Wolpert 1998), and
/// its shape n_j(t) is a band-limited unit-RMS function of time alone, so it carries no state.
///
/// Parameters (const) apart from state; Compute() is noexcept and does not allocate.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>

#include "exo/sim/human/task.hpp"

namespace exo::sim::human {

/// Signal-dependent motor noise on every joint j (chain order), added to the command tau_c,j
/// before the saturation:
///
///   tau_noise,j(t) = (base_nm + signal_fraction |tau_c,j|) n_j(t),
///   n_j(t) = sqrt(2 / K) sum_k sin(omega_jk t + phase_jk),   k = 0 .. K-1 (K = num_sines)
///
/// t is simulated time [s]. With distinct frequencies the mean of n_j^2 over a long time is
/// K (2 / K) / 2 = 1 (unit RMS), so base_nm + signal_fraction |tau| is the noise's RMS torque.
/// n_j is a pure function of t (no generator state: a saved simulator state needs nothing of
/// it). Drawn per trial by exo::sim::devices::DrawTrial() (frequencies uniform in a band,
/// phases uniform); all zero = off (the default).
struct MotorNoiseParams {
  static constexpr int kMaxSines = 16;  ///< most sines per joint
  double base_nm = 0.0;                 ///< b: RMS torque at zero command [N m], >= 0
  double signal_fraction = 0.0;         ///< k: RMS growth per |tau_c| [-], >= 0
  int num_sines = 0;                    ///< K in [0, kMaxSines]; 0 = off
  /// omega_jk [rad/s], joint j (chain order), sine k < num_sines.
  std::array<std::array<double, kMaxSines>, 9> omega{};
  /// phase_jk [rad].
  std::array<std::array<double, kMaxSines>, 9> phase{};

  /// True when the noise is not identically zero.
  [[nodiscard]] bool enabled() const noexcept {
    return num_sines > 0 && (base_nm > 0.0 || signal_fraction > 0.0);
  }
  /// The unit-RMS shape n_j(t) of joint `joint` in [0, 9) at time t [s]; 0 when num_sines is 0.
  [[nodiscard]] double Shape(int joint, double t) const noexcept;
};

/// Constant parameters of the motor model, joint vectors in chain order.
struct MotorParameters {
  Vector9 stiffness = Vector9::Zero();   ///< Kp [N m/rad]
  Vector9 damping = Vector9::Zero();     ///< Kd [N m s/rad]
  Vector9 max_torque = Vector9::Zero();  ///< saturation |tau| <= max_torque [N m]
  /// K_h: hand-point stiffness about the task's hand reference [N/m], per arm base axis (x
  /// anterior, y left, z up); target-oriented tasks only; all 0 = a joint-space tracker only.
  Eigen::Vector3d hand_stiffness = Eigen::Vector3d::Zero();
  /// D_h: hand-point viscosity [N s/m], per arm base axis.
  Eigen::Vector3d hand_damping = Eigen::Vector3d::Zero();
  double feedforward_scale = 1.0;  ///< s_ff, 1 = exact internal model [-]
  MotorNoiseParams noise;          ///< signal-dependent motor noise (default: off)
};

/// Defaults: stiffness and viscosity of the moving arm and of the hand in target-oriented tasks
/// (docs/scenarios.md gives the sources), max torque = the arm model's URDF effort limits (the
/// subject's strength: config/subjects.yaml `max_torque` times the subject's `strength`).
MotorParameters DefaultMotorParameters(const Model9& model);

/// Running human-effort integrals (the fatigue proxy).
struct HumanEffort {
  double squared_torque = 0.0;   ///< sum over joints of integral tau^2 dt [N^2 m^2 s]
  double absolute_torque = 0.0;  ///< sum over joints of integral |tau| dt [N m s]
  double peak_torque = 0.0;      ///< largest |tau| of any joint [N m]
  double time = 0.0;             ///< integrated time [s]
  /// Adds one step of length dt [s] with torques tau [N m] (rectangle rule).
  void Add(const Vector9& tau, double dt) noexcept;
};

/// Counters of HumanMotorModel::Compute().
struct MotorStats {
  std::uint64_t calls = 0;
  std::uint64_t saturated = 0;   ///< calls in which at least one joint was clipped
  std::uint64_t bad_inputs = 0;  ///< calls with a non-finite state (torque set to zero)
};

/// The motor model of one subject's arm.
class HumanMotorModel {
 public:
  /// @throws std::runtime_error when a gain, limit or noise parameter is negative or not
  ///         finite, the noise has more than kMaxSines sines, or a hand gain is set and the
  ///         model has no frame `hand_end`
  HumanMotorModel(std::shared_ptr<const Model9> model, const MotorParameters& parameters);

  /// Joint torques [N m] for measured q [rad], qd [rad/s] and the task's reference `ref`, with
  /// the motor noise (if any) at simulated time `time_s` [s].
  /// A non-finite q or qd gives zero torque and counts in stats().bad_inputs.
  const Vector9& Compute(const Vector9& q, const Vector9& qd, const TaskSample& ref,
                         double time_s = 0.0) noexcept;

  /// Samples `task` at t [s] and computes the torques for it (the sample stays in reference()).
  const Vector9& Compute(const Vector9& q, const Vector9& qd, Task& task, double t) noexcept;

  [[nodiscard]] const MotorParameters& parameters() const noexcept { return parameters_; }
  [[nodiscard]] const Vector9& torque() const noexcept { return tau_; }  ///< last output
  /// The hand impedance's force in the last Compute() [N], arm base axes (zero without a hand
  /// target): the person's intent in task space, K_h (p_ref - p_h) + D_h (pd_ref - pd_h).
  [[nodiscard]] const Eigen::Vector3d& hand_force() const noexcept { return hand_force_; }
  /// The motor noise added in the last Compute(), before the saturation [N m] (zero when off).
  [[nodiscard]] const Vector9& noise() const noexcept { return noise_; }
  [[nodiscard]] const TaskSample& reference() const noexcept { return sample_; }
  [[nodiscard]] const MotorStats& stats() const noexcept { return stats_; }
  /// Restores the counters (a saved simulator state).
  void SetStats(const MotorStats& stats) noexcept { stats_ = stats; }

 private:
  std::shared_ptr<const Model9> model_;
  MotorParameters parameters_;
  int hand_frame_ = -1;  // frame `hand_end`, -1 when the hand gains are zero
  exo::model::Data<9> data_;
  Eigen::Matrix<double, 6, 9> hand_jacobian_ = Eigen::Matrix<double, 6, 9>::Zero();
  Eigen::Vector3d hand_force_ = Eigen::Vector3d::Zero();
  TaskSample sample_;
  Vector9 tau_ = Vector9::Zero();
  Vector9 noise_ = Vector9::Zero();
  MotorStats stats_;
};

}  // namespace exo::sim::human
