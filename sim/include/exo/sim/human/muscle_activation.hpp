#pragma once
/// @file
/// Muscle activation estimated from joint torque: the activation [% of maximum voluntary
/// contraction, MVC] of biceps brachii (BB) and anterior deltoid (AD) that the simulated
/// person's elbow and shoulder flexion torques need, for the ground truth (act_bb, act_ad),
/// where an exoskeleton study would record surface EMG.
///
/// Mapping (moment arm / torque share). Each joint's flexor group has muscles i with maximum
/// isometric force F_i [N] and flexion moment arm r_i [m]. The equal-activation share, the
/// solution of "minimise the largest activation" for a flexion torque tau carried by the group
/// alone, activates every muscle of the group alike:
///
///   a = clip(max(0, tau) / sum_i F_i r_i, 0, 1),     activation [%] = 100 a,
///
/// muscle i then pulling a F_i and carrying a F_i r_i of tau. Extension torque (tau < 0) is the
/// extensors' (triceps, posterior deltoid): 0 % for the flexors. BB's activation is the elbow
/// group's a (from the elbow flexion torque), AD's the shoulder group's (from the shoulder
/// flexion torque); the biceps' share of shoulder flexion counts in the shoulder group's
/// strength but is not added to its elbow activation. Co-contraction, the force-length and
/// force-velocity relations and the moment arms' change with posture are not modelled.
///
/// Groups (LiteratureFlexorGroups()): the flexors of the Holzbaur, Murray and Delp (2005)
/// upper-limb model with its maximum isometric forces: elbow BIClong 624.3, BICshort 435.6,
/// BRA 987.3, BRD 261.3 N; shoulder DELT1 1142.6, PECM1 983.4, CORB 242.5, BIClong, BICshort.
/// Moment arms: representative mid-range flexion moment arms (elbow at 90 deg: biceps 40 mm,
/// brachialis 20 mm, brachioradialis 60 mm; shoulder near neutral: anterior deltoid, clavicular
/// pectoralis and biceps long head 20 mm, coracobrachialis and biceps short head 15 mm; values
/// chosen, of the order such models give). Strength sum F_i r_i: elbow 77.82 N m, shoulder
/// 65.18 N m. Per subject (ScaledFlexorGroups()) every F_i of a group is scaled so that the
/// group's strength equals the subject's maximum flexion torque (the arm model's effort limit,
/// config/subjects.yaml max_torque: 70 N m at both joints); then a = tau / tau_max, the moment
/// arms only setting the split between the muscles.
///
/// Parameters (const) apart from the computation; Compute() is noexcept and allocates nothing.

#include <array>
#include <string_view>

namespace exo::sim::human {

/// One muscle of a flexor group.
struct Muscle {
  std::string_view name;      ///< Holzbaur et al. 2005 abbreviation (BIClong, DELT1, ...)
  double max_force_n = 0.0;   ///< F_i, maximum isometric force [N], >= 0
  double moment_arm_m = 0.0;  ///< r_i, flexion moment arm [m], >= 0
};

/// The flexor muscles of one joint.
struct FlexorGroup {
  static constexpr int kMaxMuscles = 6;
  std::array<Muscle, kMaxMuscles> muscles{};
  int num_muscles = 0;  ///< the first num_muscles entries are used
  /// sum_i F_i r_i: the group's flexion torque at full activation [N m].
  [[nodiscard]] double Strength() const noexcept;
};

/// The two groups of the model.
struct MuscleActivationParams {
  FlexorGroup elbow;     ///< elbow flexors: BB's activation
  FlexorGroup shoulder;  ///< shoulder flexors: AD's activation
};

/// The groups with the literature values of the file comment (unscaled).
MuscleActivationParams LiteratureFlexorGroups();
/// The literature groups, each group's forces scaled so that its strength equals the subject's
/// maximum flexion torque [N m] at that joint.
/// @throws std::runtime_error when a maximum torque is not finite and > 0
MuscleActivationParams ScaledFlexorGroups(double elbow_max_flexion_nm,
                                          double shoulder_max_flexion_nm);

/// Activations [% MVC], each in [0, 100].
struct MuscleActivation {
  double biceps_pct = 0.0;            ///< biceps brachii (BB)
  double anterior_deltoid_pct = 0.0;  ///< anterior deltoid (AD)
};

/// See the file comment.
class MuscleActivationModel {
 public:
  /// @throws std::runtime_error when a group has no muscle, more than kMaxMuscles, a negative
  ///         or non-finite force or moment arm, or no strength
  explicit MuscleActivationModel(const MuscleActivationParams& params);

  /// The group's common activation a in [0, 1] for flexion torque `flexion_nm` [N m] (+ =
  /// flexion); 0 for a non-finite torque.
  [[nodiscard]] static double GroupActivation(const FlexorGroup& group, double flexion_nm) noexcept;
  /// BB from the elbow flexion torque, AD from the shoulder flexion torque [N m].
  [[nodiscard]] MuscleActivation Compute(double elbow_flexion_nm,
                                         double shoulder_flexion_nm) const noexcept;

  [[nodiscard]] const MuscleActivationParams& params() const noexcept { return params_; }

 private:
  MuscleActivationParams params_;
};

}  // namespace exo::sim::human
