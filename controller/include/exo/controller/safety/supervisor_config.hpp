#pragma once
/// @file
/// The safety supervisor's configuration (exo/controller/safety/supervisor.hpp): its parameters,
/// the mechanical and drive limits it enforces, their checks, and the YAML section they are read
/// from. Everything here runs before the first cycle and throws SafetyConfigError.
///
/// Configuration (YAML section `safety:` of config/controller.yaml, all keys optional;
/// per-joint keys take one number for all joints or a list of 9 in chain order):
/// | key | default | meaning |
/// |---|---|---|
/// | wall_margin_rad | 0.1 | walls start this far inside the URDF limits [rad], > 0 |
/// | wall_stiffness_nm_per_rad | 100 100 30 60 4 7 2 2 0.5 | K_w [N m/rad], >= 0 |
/// | wall_damping_nm_s_per_rad | 3 3 0.8 1.5 0.08 0.15 0.04 0.03 0.01 | D_w [N m s/rad], >= 0 |
/// | hold_damping_nm_s_per_rad | 2 2 0.5 1 0.05 0.1 0.03 0.02 0.008 | D_hold [N m s/rad], >= 0 |
/// | position_limit_tolerance_rad | 0.05 | q this far beyond a URDF limit is a fault [rad], >= 0 |
/// | velocity_limit_rad_s | 5.0 | |qd| limit [rad/s] (min with the URDF's), > 0 |
/// | torque_limit_nm | 0 | per-joint torque limit [N m], min with SafetyLimits; 0 = those |
/// | torque_rate_limit_nm_per_s | 200 | |dtau/dt| limit [N m/s], > 0 |
/// | max_missed_cycles | 2 | consecutive missing cycles tolerated (held); N+1 trips, >= 0 |
/// | stuck_cycles | 80 | identical readings for a stuck sensor (0 = check off), >= 0 |
/// | force_range_n | 50.0 | sensor force range [N], > 0 |
/// | torque_range_nm | 5.0 | sensor torque range [N m], > 0 |
/// | hold_velocity_cycles | 40 | cycles in hold above the velocity limit -> quick stop, >= 1 |
/// | quick_stop_cycles | 80 | cycles in quick stop before disable voltage, >= 1 |
///
/// The gains are tuned for the 12.5 ms cycle and the exoskeleton's effective joint inertias
/// I = 1 / (M^-1)_jj at q = 0 (docs/safety.md 3.2): D T / I and K T^2 / I about 0.1 to 0.2.
/// The constructor refuses gains for which a one-cycle-late spring-damper is unstable:
/// D_hold T / I >= 1 or (D_w T + K_w T^2) / I >= 1 (when SafetyLimits::inertia is known).

#include <filesystem>
#include <string_view>

#include "exo/controller/vocabulary.hpp"
#include "exo/model/dynamics.hpp"
#include "exo/model/model.hpp"
#include "exo/support/config_error.hpp"

namespace exo::controller {

/// A supervisor configuration value is invalid; the message names the file (when loaded), the
/// key, the value and what was expected.
using SafetyConfigError = support::ConfigError;

/// Parameters of the supervisor (keys and defaults in the file comment).
struct SafetyConfig {
  double wall_margin_rad = 0.1;
  JointVector wall_stiffness_nm_per_rad =
      (JointVector() << 100, 100, 30, 60, 4, 7, 2, 2, 0.5).finished();
  JointVector wall_damping_nm_s_per_rad =
      (JointVector() << 3, 3, 0.8, 1.5, 0.08, 0.15, 0.04, 0.03, 0.01).finished();
  JointVector hold_damping_nm_s_per_rad =
      (JointVector() << 2, 2, 0.5, 1, 0.05, 0.1, 0.03, 0.02, 0.008).finished();
  double position_limit_tolerance_rad = 0.05;
  double velocity_limit_rad_s = 5.0;
  JointVector torque_limit_nm = JointVector::Zero();  ///< 0 = use SafetyLimits::torque only
  double torque_rate_limit_nm_per_s = 200.0;
  int max_missed_cycles = 2;
  int stuck_cycles = 80;
  double force_range_n = 50.0;
  double torque_range_nm = 5.0;
  int hold_velocity_cycles = 40;
  int quick_stop_cycles = 80;
};

/// Checks every field. @throws SafetyConfigError "safety.<key>[<joint>]: <value>: expected ..."
void ValidateSafetyConfig(const SafetyConfig& config);

/// Reads the top-level mapping `section` of a YAML file (absent keys keep their defaults; an
/// absent section gives all defaults) and validates it.
/// @throws SafetyConfigError naming the file and key: unreadable file, not YAML, wrong type,
///         a list not of 9, an unknown key, a value out of range
SafetyConfig LoadSafetyConfig(const std::filesystem::path& file,
                              std::string_view section = "safety");

/// The mechanical and drive limits the supervisor enforces (from the model and the bus map).
struct SafetyLimits {
  JointVector lower = JointVector::Constant(-1.0);     ///< URDF lower limit [rad]
  JointVector upper = JointVector::Constant(1.0);      ///< URDF upper limit [rad]
  JointVector velocity = JointVector::Constant(12.0);  ///< URDF velocity limit [rad/s]
  /// Torque limit [N m]: the smaller of the URDF effort limit and the drive's maximum torque
  /// (rated torque 0x6076 x max torque 0x6072 x gear ratio) — the runtime takes the minimum.
  JointVector torque = JointVector::Constant(1.0);
  /// Effective inertia of each joint, 1 / (M^-1)_jj at q = 0 (the exoskeleton alone, every
  /// other joint free) [kg m^2], for the stability check of the gains; 0 = unknown (no check).
  JointVector inertia = JointVector::Zero();
};
/// lower/upper/velocity/effort limits of the model (torque = effort; take the minimum with the
/// drives' maximum torque afterwards) and the effective inertias at q = 0.
[[nodiscard]] inline SafetyLimits LimitsFromModel(const model::Model<kJoints>& model) {
  SafetyLimits l;
  l.lower = model.lower_limit();
  l.upper = model.upper_limit();
  l.velocity = model.velocity_limit();
  l.torque = model.effort_limit();
  model::Data<kJoints> data;
  const Eigen::Matrix<double, kJoints, kJoints> inverse =
      MassMatrix(model, data, JointVector::Zero())
          .ldlt()
          .solve(Eigen::Matrix<double, kJoints, kJoints>::Identity());
  for (int j = 0; j < kJoints; ++j) l.inertia(j) = inverse(j, j) > 0.0 ? 1.0 / inverse(j, j) : 0.0;
  return l;
}
/// @throws SafetyConfigError "limits.<what>[<joint>]" when a limit is not finite, lower >=
///         upper, the walls (margin) leave no room, or a velocity/torque limit is not > 0
void ValidateSafetyLimits(const SafetyLimits& limits, const SafetyConfig& config);

}  // namespace exo::controller
