#pragma once
/// @file
/// exo-sim's configuration file (config/sim.yaml; keys documented in docs/simulator.md and in
/// that file). Every key is optional (defaults below); unknown keys are errors. Paths are
/// relative to the configuration file's folder.
///
/// ```yaml
/// paths: {bus_map: can/bus_map.yaml, exoskeleton: exoskeleton.yaml,
///         subjects: subjects.yaml, scenarios: scenarios}
/// cycle_period_us: 12500        # T: physics per SYNC; should equal the master's 0x60C2
/// master_loss_periods: 16       # no SYNC for this many periods: physics on its own clock
/// physics: {max_sub_step_s: 0.001, friction: true, joint_limits: true, solver_iterations: 100}
/// human: {enabled: true, hold_s: 0.5, lead_in_s: 1.0, feedforward_scale: 1.0,
///         hand_stiffness_n_per_m: 300, hand_damping_ns_per_m: 10, joint_impedance_scale: 1}
/// straps: {attach_s: 0.45, engage_s: 0.1}  # donning: no strap load before attach_s
/// sensors: {rate_hz: 1000, noise_std: [0.05, 0.05, 0.05, 0.002, 0.002, 0.002],
///           bias: [0, 0, 0, 0, 0, 0], seed: 1}
/// drives: {sdo_timeout_ms: 1000, overload_continuous_ratio: 1.0, overload_peak_time_s: 1.0}
/// report: {period_s: 1.0}
/// faults: []                    # e.g. ["emcy=0x2310:EL2@2.0+0.5", "sensor_stuck:UA@3"]
/// hardware_drives: []           # Mixed HIL: drives a real drive plays, e.g. [EL2]
/// trial:                        # exo-sim --trial-seed N: this trial's donning and motor noise
///   donning: {offset_mm_std: [5, 5, 5], offset_deg_std: [3, 3, 3], tightness: [0.7, 1.3]}
///   motor_noise: {base_nm: 0.05, signal_fraction: 0.05, band_hz: [0.5, 5.0], sines: 8}
/// ```
/// Errors throw SimConfigError "<file>:<line>: <key>: <what was expected>".

#include <array>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "exo/sim/devices/fault_injection.hpp"
#include "exo/sim/strap_model.hpp"
#include "exo/support/config_error.hpp"

namespace exo::sim::devices {

/// A configuration error; what() names the file, the line and the key (exo::support's reader).
using SimConfigError = support::ConfigError;

/// The distributions a trial's donning and motor noise are drawn from (config `trial:`; used
/// only with a trial seed, exo-sim --trial-seed; trial.hpp draws them).
struct TrialConfig {
  /// Per cuff and axis of the cuff frame (x along the segment, y anterior, z lateral): SD of the
  /// donning offset's translation [mm], each in [0, 25]; normal, truncated at 2 SD.
  std::array<double, 3> offset_mm_std{5.0, 5.0, 5.0};
  /// SD of the donning offset's rotation (rotation vector components) [deg], each in [0, 15].
  std::array<double, 3> offset_deg_std{3.0, 3.0, 3.0};
  /// Strap tightness factor per cuff, uniform in [lo, hi], 0.1 <= lo <= hi <= 3 [-]: multiplies
  /// the strap's stiffness and damping, translational and rotational.
  std::array<double, 2> tightness{0.7, 1.3};
  /// Motor noise (human::MotorNoiseParams): RMS at zero command [N m], in [0, 1].
  double noise_base_nm = 0.05;
  /// RMS growth per |command| [-], in [0, 0.5].
  double noise_signal_fraction = 0.05;
  /// Band of the noise's sine frequencies [Hz], 0.01 <= lo <= hi <= 50.
  std::array<double, 2> noise_band_hz{0.5, 5.0};
  /// Sines per joint, 1 .. human::MotorNoiseParams::kMaxSines.
  int noise_sines = 8;
};

/// The parsed configuration (paths absolute or relative to the working directory).
struct SimConfig {
  std::filesystem::path source;               ///< the file read ("<defaults>" when none)
  std::filesystem::path bus_map;              ///< bus map YAML
  std::filesystem::path exoskeleton;          ///< config/exoskeleton.yaml
  std::filesystem::path subjects;             ///< config/subjects.yaml
  std::filesystem::path scenarios;            ///< folder of scenario files
  std::int64_t cycle_period_ns = 12'500'000;  ///< T [ns], 100 us .. 1 s
  /// Master loss (sim_bus.hpp): periods without SYNC before the physics runs on its own clock,
  /// 0 .. 100000, 0 = never.
  int master_loss_periods = 16;
  double max_sub_step_s = 1e-3;    ///< physics step bound [s], (0, 0.01]
  bool friction = true;            ///< drive friction on
  bool joint_limits = true;        ///< hard stops on
  int solver_iterations = 100;     ///< joint constraint solver sweeps at most, >= 1 (WorldParams)
  bool human = true;               ///< the arm in the exoskeleton (false: exoskeleton alone)
  double hold_s = 0.5;             ///< human timeline (HumanTimeline) [s]
  double lead_in_s = 1.0;          ///< [s]
  double feedforward_scale = 1.0;  ///< human internal-model scale s_ff, [0, 2]
  /// The person's hand impedance in target-oriented tasks (human::MotorParameters, every axis):
  /// stiffness K_h [N/m] in [0, 2000] and viscosity D_h [N s/m] in [0, 100]; 0 and 0 = the
  /// joint-space tracker of before issue 17.
  double hand_stiffness = 300.0;
  double hand_damping = 10.0;
  /// Co-contraction: multiplies the person's joint stiffness Kp and viscosity Kd (every joint,
  /// human::MotorParameters) [-], in [0.2, 5]; 1 = the moving arm's defaults (docs/scenarios.md
  /// "Human motor model"). A stiff wearer for the gain tuning (config/tuning.yaml).
  double joint_impedance_scale = 1.0;
  /// The donning phase (StrapEngagement, docs/simulator.md "Donning"): the straps carry no load
  /// before attach_s [s] (the controller tares then) and ramp in over engage_s [s]. The
  /// defaults engage them between 0.45 and 0.55 s: after the controller's tare (done about
  /// 0.25 s into the run with the holding brakes, 0.36 s without) and about when the person's hold
  /// ends (hold_s 0.5 s; the lead-in's minimum-jerk start is slow).
  StrapEngagement strap_engagement{.attach_s = 0.45, .engage_s = 0.1};
  double sensor_rate_hz = 1000.0;  ///< F/T sampling rate, > 0
  std::array<double, 6> sensor_noise_std{0.05, 0.05, 0.05, 0.002, 0.002, 0.002};  ///< [N|N m]
  std::array<double, 6> sensor_bias{};                                            ///< [N|N m]
  std::uint64_t seed = 1;              ///< sensor noise seed (--seed overrides)
  std::int64_t sdo_timeout_ms = 1000;  ///< segmented SDO idle timeout of the drives, > 0
  double report_period_s = 1.0;        ///< bus-load report period, > 0
  /// The exoskeleton's joints have holding brakes, engaged while their drives are not enabled
  /// (docs/simulator.md "Holding brake"; `drives.holding_brake`).
  bool holding_brakes = true;
  /// Drive over-current protection (I²t): c in (0, 10], t_peak [s] in [0, 3600], 0 = off.
  I2tParams i2t;
  /// Faults injected on demand (fault_injection.hpp syntax); exo-sim --fault adds to them.
  std::vector<FaultSpec> faults;
  /// Mixed HIL: drives played by real hardware (joint names or node ids; sim_bus.hpp).
  std::vector<std::string> hardware_drives;
  /// Distributions of a trial's donning and motor noise (used with a trial seed only).
  TrialConfig trial;

  /// The physics sub-step: T / ceil(T / max_sub_step_s) [s] (a whole number per cycle).
  [[nodiscard]] double SubStep() const noexcept;
};

/// Reads and checks a configuration file. Throws SimConfigError.
SimConfig LoadSimConfig(const std::filesystem::path& path);
/// The same from text; `source` names it and `base` is the folder paths are relative to.
SimConfig ParseSimConfig(const std::string& yaml_text, const std::string& source,
                         const std::filesystem::path& base);

}  // namespace exo::sim::devices
