#pragma once
/// @file
/// Full-arm coordination mechanism (FCM) with its intention distinction module (IDM), the seed
/// paper's Strategy 2 and the equations after it. docs/control-law.md explains each reading.
///
/// Coordination forces (paper): F_c^s = [F_x^s, 0, 0, 0, 0, 0], F_c^e = [F_x^e, F_y^e, F_z^e,
/// 0, 0, 0], F_c^w = [F_x^w, F_y^w, F_z^w, 0, 0, 0] (uncoupled + coupled CC of the table).
///
/// IDM at the elbow (FA is the target, UA the proximal cuff). "Below" at a cuff means every
/// major force is below its joint-movement threshold: |F_y| < th_y and |F_z| < th_z.
///   joint-oriented  if below(FA) or below(UA)   -> F_c^e' = 0 (Strategy 2: tau_c^e = 0)
///   target-oriented otherwise (both cuffs have a major force at or above its threshold):
///     a_e = |F_mc^e| / |F_mc_c^e|,  a_s = |F_mc^s| / |F_mc_c^s|   (F_mc = (F_y, F_z))
///     p = 1 - a_s / a_e  if a_e / a_s < 1,  else  a_e / a_s - 1
///     k_c^e = (2/pi) arctan(lambda_c^e p) + 1,   F_c^e' = k_c^e F_c^e
///   neither (a NaN input, a zero magnitude) -> intent kNone, F_c^e' = 0.
/// Readings (the printed strategy compares signed forces, mixes < and > and its two
/// conditions overlap and leave gaps): magnitudes, because a push in -y is as much an intent as
/// one in +y; "all MC below" as the text says ("If either all MC of FA or all MC of UA are
/// respectively smaller than their joint movement threshold ... joint-oriented"); the two
/// branches are then exact complements, and anything that is neither gives no coordination.
///
/// IDM at the wrist (HA the target; "the sum of the major components of the upper arm and
/// forearm replaces the major component of the upper arm"): joint-oriented if below(HA) or
/// (below(FA) and below(UA)); target-oriented otherwise, with a_w = |F_mc^w| / |F_mc_c^w|,
/// a_es = a_e + a_s, p^w from a_w / a_es as above, k_c^w with lambda_c^w, F_c^w' = k_c^w F_c^w.
/// The proximal "sum" is read as "either proximal cuff above its threshold" (summing forces
/// of two sensor frames has no physical meaning; the magnitudes a_e + a_s are summed as
/// printed).
///
/// Torques (eq. tau_fcm; the selection matrices fix the Jacobians' joint ranges):
///   tau^s = J_B^UA^T F_c^s         SC1..SH2 (E_4x4 over rows 1-4)
///   tau^e = J^FA^T F_c^e'          SC2..EL2 (O_1x5 over E_5x5: rows 2-6)
///   tau^w = J^HA^T F_c^w'          SC2..WR3 (O_1x8 over E_8x8: rows 2-9)
///   tau_FCM = gain * (S_s tau^s + S_e tau^e + S_w tau^w)
/// with the sensor frames' Jacobians in their own axes. The paper names the FA and HA
/// Jacobians J_SC1 ("relative to the exoskeleton base") but its selection matrices have 5 and
/// 8 columns, which leave SC1 out; the selection matrices are followed (SC1 is then driven by
/// the uncoupled UA component only).

#include <array>
#include <cstdint>

#include "exo/controller/law/control_law.hpp"
#include "exo/controller/law/force_classifier.hpp"
#include "exo/controller/law/law_config.hpp"
#include "exo/model/model.hpp"

namespace exo::controller {

/// Outcome of the intention distinction (same numbers as ControlTerms::intent_*).
enum class Intent : std::uint8_t {
  kNone = 0,    ///< undefined input: no coordination torque
  kJoint = 1,   ///< joint-oriented: no coordination torque
  kTarget = 2,  ///< target-oriented: coordination with gain k_c
};

/// The ratio p_c of the distal magnitude `a_distal` to the proximal `a_proximal` (both > 0):
/// 1 - a_p / a_d if a_d / a_p < 1, else a_d / a_p - 1. Zero or NaN input -> NaN.
double CoordinationRatio(double a_distal, double a_proximal) noexcept;

/// k_c = (2/pi) arctan(lambda p) + 1, in (0, 2): 1 at p = 0, -> 0 and 2 as p -> -inf, +inf.
double CoordinationGain(double p, double lambda) noexcept;

/// One IDM decision.
struct IntentResult {
  Intent intent = Intent::kNone;
  double a_distal = 0.0;    ///< a_e (elbow) or a_w (wrist) [-]
  double a_proximal = 0.0;  ///< a_s (elbow) or a_es (wrist) [-]
  double p = 0.0;           ///< p_c (0 unless target-oriented) [-]
  double k_c = 0.0;         ///< gain applied to F_c (0 unless target-oriented) [-]
};

/// Strategy 2's decision logic (no Jacobians). Const after construction.
class IntentionDistinction {
 public:
  explicit IntentionDistinction(const FcmConfig& config) noexcept;

  /// FA as the target, UA proximal.
  [[nodiscard]] IntentResult Elbow(const ClassifiedForces& forces) const noexcept;
  /// HA as the target, FA + UA proximal.
  [[nodiscard]] IntentResult Wrist(const ClassifiedForces& forces) const noexcept;
  /// Whether every major force (F_y, F_z) of `cuff` is below its threshold; false on NaN.
  [[nodiscard]] bool Below(const ClassifiedForces& forces, Cuff cuff) const noexcept;
  /// a = |(F_y, F_z)| / |F_mc_c| of `cuff`.
  [[nodiscard]] double Magnitude(const ClassifiedForces& forces, Cuff cuff) const noexcept;

 private:
  [[nodiscard]] IntentResult Decide(bool joint, bool target, double a_distal, double a_proximal,
                                    double lambda) const noexcept;
  FcmConfig config_;
  std::array<double, kCuffs> f_mc_c_norm_{};
};

/// Everything FCM computed in one cycle.
struct FcmResult {
  IntentResult elbow;
  IntentResult wrist;
  std::array<Wrench, kCuffs> f_c{};           ///< F_c^s, F_c^e', F_c^w' (after k_c) [N, N m]
  JointVector tau_raw = JointVector::Zero();  ///< S_s tau^s + S_e tau^e + S_w tau^w [N m]
  JointVector tau = JointVector::Zero();      ///< gain * tau_raw [N m]
};

/// Strategy 2 with the model's Jacobians. Const after construction.
class CoordinationMechanism {
 public:
  /// Resolves ft_ua, ft_fa, ft_ha and the ranges SC1..SH2, SC2..EL2, SC2..WR3.
  /// @throws std::runtime_error when the model lacks one of them
  CoordinationMechanism(const model::Model<kJoints>& model, const FcmConfig& config);

  /// @param data  kinematics of the current q (ForwardKinematics()/ComputeDynamics() done)
  void Compute(const model::Data<kJoints>& data, const ClassifiedForces& forces,
               FcmResult& out) const noexcept;

  [[nodiscard]] const IntentionDistinction& idm() const noexcept { return idm_; }

 private:
  const model::Model<kJoints>* model_;
  FcmConfig config_;
  IntentionDistinction idm_;
  std::array<int, kCuffs> frame_{};
  std::array<model::JointRange, kCuffs> range_{};
};

}  // namespace exo::controller
