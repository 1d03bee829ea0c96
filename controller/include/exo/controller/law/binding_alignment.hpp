#pragma once
/// @file
/// Binding alignment strategy (BAS), the seed paper's Strategy 1.
///
/// At each cuff every major force is paired with its assistant torque: (F_y, T_z) and
/// (F_z, T_y); T_x of the hand (a major component) has no pair and passes unchanged. For one
/// pair (F, T) with the threshold F_max > 0:
///   F <- F_max sgn(F)  when |F| > F_max                    (saturation)
///   r = |F| / F_max in [0, 1]
///   k_f = (sin(pi r) + 1) / 2   on the force:   F' = k_f F
///   k_t = (cos(pi r) + 1) / 2   on the torque:  T' = k_t T
/// The paper's numbered equations swap the names k_t and k_f; its strategy box and its text
/// ("the torque gain k_t for the assistant component ... gradually decreases, while the force
/// gain for the major component gradually increases") agree with the assignment used here,
/// which is also the only one that matches its figure: at F = 0 the torque counts fully
/// (k_t = 1) and the force half (k_f = 1/2); at F_max/2 the force counts fully (k_f = 1) and
/// the torque half; at and beyond F_max the torque counts nothing (k_t = 0) and the force half
/// again ("diminished to maintain safety").
///
/// Wrenches (paper, after Strategy 1):
///   F_a^s = [0, F_y', F_z', rc T_x, T_y', T_z'],  F_a^e likewise,
///   F_a^w = [0, F_y', F_z', T_x, T_y', T_z']
/// (rc = ClassifierConfig::redundant_gain, 0 by default as in the paper), and
///   tau_BAS^s = J_SC2^UA^T F_a^s   (SC2, SH1, SH2)
///   tau_BAS^e = J_EL1^FA^T F_a^e   (EL1, EL2)
///   tau_BAS^w = J_WR1^HA^T F_a^w   (WR1, WR2, WR3)
/// with the Jacobians of the sensor frames ft_ua, ft_fa, ft_ha in their own axes
/// (ReferenceFrame::kLocal), so J^T maps a sensor-frame wrench about the sensor origin.
/// tau_BAS = [0; tau^s; tau^e; tau^w] (the paper's tau_BAS has 3 + 2 + 3 = 8 entries: SC1 gets
/// no alignment torque), then multiplied per joint by BasConfig::gain.

#include <array>

#include "exo/controller/law/control_law.hpp"
#include "exo/controller/law/force_classifier.hpp"
#include "exo/controller/law/law_config.hpp"
#include "exo/model/model.hpp"

namespace exo::controller {

/// The gains of one (force, torque) pair.
struct BasPairGains {
  double force = 0.0;  ///< F after saturation [N]
  double k_f = 0.0;    ///< gain on the major force [-], in [1/2, 1]
  double k_t = 0.0;    ///< gain on the assistant torque [-], in [0, 1]
};

/// Saturation and the two gains for major force `force` [N] and threshold `f_max` [N] > 0.
/// NaN in -> NaN out (the supervisor rejects NaN sensor data; the law does not hide it).
BasPairGains BasGains(double force, double f_max) noexcept;

/// Everything BAS computed in one cycle.
struct BasResult {
  std::array<Wrench, kCuffs> f_a{};  ///< F_a^s, F_a^e, F_a^w [N, N m]
  /// [cuff][0] for (F_y, T_z), [cuff][1] for (F_z, T_y).
  std::array<std::array<BasPairGains, 2>, kCuffs> gains{};
  JointVector tau_raw = JointVector::Zero();  ///< [0; J^T F_a per cuff] before the gain [N m]
  JointVector tau = JointVector::Zero();      ///< gain * tau_raw [N m]
};

/// Strategy 1 with the model's Jacobians. Const after construction.
class BindingAlignment {
 public:
  /// Resolves the frames ft_ua, ft_fa, ft_ha and the ranges SC2..SH2, EL1..EL2, WR1..WR3.
  /// @throws std::runtime_error when the model lacks one of them
  BindingAlignment(const model::Model<kJoints>& model, const BasConfig& config);

  /// @param data  kinematics of the current q (ForwardKinematics()/ComputeDynamics() done)
  void Compute(const model::Data<kJoints>& data, const ClassifiedForces& forces,
               BasResult& out) const noexcept;

  [[nodiscard]] const BasConfig& config() const noexcept { return config_; }

 private:
  const model::Model<kJoints>* model_;
  BasConfig config_;
  std::array<int, kCuffs> frame_{};
  std::array<model::JointRange, kCuffs> range_{};
};

}  // namespace exo::controller
