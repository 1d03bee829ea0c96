#pragma once
/// @file
/// Parameters of the control law (config/controller_law.yaml; docs/control-law.md lists every
/// key with its unit and default and says how the defaults were chosen).
///
/// Configuration only: the loader throws std::runtime_error naming the file, the key and what
/// was expected. Every key is required (a missing gain is an error, never a silent default);
/// unknown keys are errors too (a misspelt key would otherwise be ignored).

#include <array>
#include <filesystem>
#include <string>
#include <string_view>

#include "exo/controller/law/control_law.hpp"

namespace exo::controller {

/// Per cuff (UA, FA, HA) and per axis pair (F_y, F_z) [N].
using CuffForcePair = std::array<std::array<double, 2>, kCuffs>;

/// Friction of one joint, joint side, for the smoothed Stribeck model (friction.hpp):
/// f(v) = s(v) (f_c + (f_s - f_c) exp(-|v / v_s|)) + b v,  s(v) = (2/pi) arctan(v / a),
/// and its breakaway assistance (feed_forward.hpp, BreakawayAssistance):
///   beta sat(tau_h / tau_on) exp(-|v / v_s|) max(0, f_s - |f(v)|).
struct FrictionParameters {
  double coulomb = 0.0;              ///< f_c, Coulomb (sliding) torque [N m], >= 0
  double stiction = 0.0;             ///< f_s, static (breakaway) torque [N m], >= f_c
  double stribeck_velocity = 0.05;   ///< v_s, decay of the static excess [rad/s], > 0
  double smoothing_velocity = 0.01;  ///< a, width of the arctan sign [rad/s], > 0
  double viscous = 0.0;              ///< b [N m s/rad], >= 0
  double breakaway_fraction = 0.0;   ///< beta, share of the missing static friction [-], [0, 1]
  double breakaway_torque = 1.0;     ///< tau_on, person's torque of full assistance [N m], > 0
};

/// tau_com = s_M M(q) qdd + s_h h(q, qd) + s_g g(q) + s_f f(qd).
struct FeedForwardConfig {
  /// s_M [-], in [0, 0.1]: on M qdd_hat = tau_net, the wrench-balance acceleration estimate
  /// (acceleration_estimate.hpp); the bound is the closed loop's (docs/control-law.md).
  double inertia_scale = 0.0;
  double coriolis_scale = 0.0;  ///< s_h [-], in [0, 1]
  double gravity_scale = 0.0;   ///< s_g [-], in [0, 1]
  double friction_scale = 0.0;  ///< s_f [-], in [0, 1] (on f and the breakaway assistance)
  std::array<FrictionParameters, kJoints> friction{};  ///< per joint, chain order
};

/// The paper's classification table (force_classifier.hpp).
struct ClassifierConfig {
  /// Factor on the redundant components T_x^s, T_x^e [-], in [0, 1]; 0 = the paper's F_a
  /// vectors (the RC slots are zero there). A non-zero factor passes that fraction of the RC
  /// through the BAS Jacobian of its cuff.
  double redundant_gain = 0.0;
};

/// Binding alignment strategy (Strategy 1).
struct BasConfig {
  CuffForcePair f_max{};  ///< saturation F_max of each major force (F_y, F_z) per cuff [N], > 0
  JointVector gain = JointVector::Zero();  ///< on J^T F_a per joint [N m per N m], >= 0
};

/// Full-arm coordination mechanism with the intention distinction module (Strategy 2).
struct FcmConfig {
  /// Joint-movement thresholds F_mc_th of the major forces (F_y, F_z) per cuff [N], > 0.
  CuffForcePair threshold{};
  /// Coordination parameters F_mc_c per cuff [N]; only their norms enter a = |F_mc| / |F_mc_c|.
  CuffForcePair f_mc_c{};
  double lambda_elbow = 0.0;               ///< lambda_c^e, rate of change of k_c^e [-], > 0
  double lambda_wrist = 0.0;               ///< lambda_c^w [-], > 0
  JointVector gain = JointVector::Zero();  ///< on tau_FCM per joint [N m per N m], >= 0
};

/// "bas+fcm": both strategies at once, each with a gain of its own for this method (so that bas,
/// fcm and bas+fcm are each tuned on their own by the one procedure of scripts/tune-gains,
/// docs/control-law.md "Tuning"); F_max, thresholds and F_mc_c are the strategies' own.
struct CombinedGainsConfig {
  JointVector bas_gain = JointVector::Zero();  ///< BAS's gain on J^T F_a [N m per N m], >= 0
  JointVector fcm_gain = JointVector::Zero();  ///< FCM's gain on tau_FCM [N m per N m], >= 0
};

/// The paper's FF baseline: decoupled J^T F at each cuff (UA -> SC1..SH2, FA -> EL1..EL2,
/// HA -> WR1..WR3), full wrench.
struct DecoupledConfig {
  JointVector gain = JointVector::Zero();  ///< per joint [N m per N m], >= 0
};

/// Virtual mass control (VMC, the paper's reference zimmermann2020iros): acceleration feedback
/// through the inverse dynamics. tau_cmd = rho .* (M qdd_hat) + h + g + f (+ breakaway), with
/// M qdd_hat = tau_net the wrench-balance estimate (acceleration_estimate.hpp): the closed loop
/// is (M - diag(rho) M) qdd ~ tau_h, the apparent inertia reduced by the fraction rho.
struct VmcConfig {
  JointVector inertia_reduction = JointVector::Zero();  ///< rho per joint [-], in [0, 0.175]
};

/// Contents of config/controller_law.yaml.
struct ControlLawConfig {
  std::string source;  ///< the file it came from (messages)
  FeedForwardConfig feedforward;
  ClassifierConfig classifier;
  DecoupledConfig ff;
  BasConfig bas;
  FcmConfig fcm;
  CombinedGainsConfig bas_fcm;
  VmcConfig vmc;
};

/// Reads config/controller_law.yaml (layout in docs/control-law.md).
/// @throws std::runtime_error "<file>: <key>: <what was expected>" for a missing or unknown
///         key, a list of the wrong length, a non-number, or a value out of its range (e.g. a
///         zero or negative F_max)
ControlLawConfig LoadControlLawConfig(const std::filesystem::path& path);

/// Checks every range of `config` (what the loader checks after parsing); for configurations
/// built in code.
/// @throws std::runtime_error "<config.source>: <key>: <what was expected>"
void ValidateControlLawConfig(const ControlLawConfig& config);

/// "ff", "vmc", "bas", "fcm", "bas+fcm" -> Method.
/// @param where  file and key for the message, e.g. "config/controller.yaml: method"
/// @throws std::runtime_error "<where>: unknown method '<text>' (expected ff, vmc, bas, fcm,
///         bas+fcm)"
Method ParseMethod(std::string_view text, std::string_view where);

}  // namespace exo::controller
