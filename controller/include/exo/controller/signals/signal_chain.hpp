#pragma once
/// @file
/// The controller's signal chain (docs/safety.md, "Signals"): from what the
/// drives and the F/T sensors sent this cycle to the law's ControlInput.
///
/// - F/T sensors: tare (bias = mean of the first `tare_samples` readings, refused when the
///   reading spread, a joint moved, a value was non-finite or at the sensor's range during it),
///   then raw - bias through a 2nd-order Butterworth low-pass per axis (filters.hpp).
/// - Joints: q is the drives' position actual as received (held when a frame is missing);
///   qd from the backward difference of q, or from the drives' velocity actual 0x606C
///   (`velocity_source`), through a low-pass; qdd = backward difference of that filtered qd
///   through a second low-pass.
/// - Missing or non-finite samples: the previous good sample is used (held) and counted; the
///   difference after a gap spans the gap. The safety supervisor decides when that is a fault.
///
/// Configuration (YAML section `signals:` of config/controller.yaml, all keys optional):
/// | key | default | meaning |
/// |---|---|---|
/// | ft_cutoff_hz | 10.0 | F/T low-pass cutoff [Hz], 0 = off, < 1/(2T) |
/// | velocity_source | differentiated | `differentiated` (0x6064, the paper) or `drive` (0x606C) |
/// | velocity_cutoff_hz | 20.0 | low-pass on qd [Hz], 0 = off, < 1/(2T) |
/// | acceleration_cutoff_hz | 10.0 | low-pass on qdd [Hz], 0 = off, < 1/(2T) |
/// | tare_samples | 40 | readings averaged for the bias, >= 1 (0.5 s at 80 Hz) |
/// | tare_max_force_spread_n | 1.0 | max - min of each force axis during tare [N], > 0 |
/// | tare_max_torque_spread_nm | 0.1 | max - min of each torque axis during tare [N m], > 0 |
/// | tare_max_joint_motion_rad | 0.02 | largest joint motion during tare [rad], > 0 |
/// | force_range_n | 50.0 | sensor force range [N]; |F| >= it is saturated, > 0 |
/// | torque_range_nm | 5.0 | sensor torque range [N m], > 0 |

#include <array>
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

#include "exo/controller/law/control_law.hpp"
#include "exo/controller/signals/filters.hpp"
#include "exo/support/config_error.hpp"

namespace exo::controller {

/// A configuration value of the signal chain or the supervisor is invalid; the message names
/// the file (when loaded from one), the key, the value and what was expected.
using SignalConfigError = support::ConfigError;

/// Where qd comes from.
enum class VelocitySource : std::uint8_t {
  kDifferentiated,  ///< backward difference of position actual 0x6064 (the paper's way; default)
  kDrive,           ///< the drive's velocity actual 0x606C (TPDO2)
};
/// "differentiated", "drive".
std::string_view ToString(VelocitySource s) noexcept;

/// Parameters of the signal chain. Plain values; see the file comment for keys and defaults.
struct SignalConfig {
  double ft_cutoff_hz = 10.0;
  VelocitySource velocity_source = VelocitySource::kDifferentiated;
  double velocity_cutoff_hz = 20.0;
  double acceleration_cutoff_hz = 10.0;
  int tare_samples = 40;
  double tare_max_force_spread_n = 1.0;
  double tare_max_torque_spread_nm = 0.1;
  double tare_max_joint_motion_rad = 0.02;
  double force_range_n = 50.0;
  double torque_range_nm = 5.0;
};

/// Checks every field for the cycle period `period_s` [s].
/// @throws SignalConfigError "signals.<key>: <value>: expected ..." (the first bad key)
void ValidateSignalConfig(const SignalConfig& config, double period_s);

/// Reads the top-level mapping `section` of a YAML file (keys as in the file comment; absent
/// keys keep their defaults; an absent section gives all defaults). With a cycle period
/// `period_s` > 0 it also checks every range as ValidateSignalConfig(), naming the value's line;
/// without, call ValidateSignalConfig() (SignalChain's constructor does).
/// @throws SignalConfigError naming the file, line and key: unreadable file, not YAML, a value
///         of the wrong type, an unknown key, an unknown velocity_source, a value out of range
SignalConfig LoadSignalConfig(const std::filesystem::path& file,
                              std::string_view section = "signals", double period_s = 0.0);

/// One F/T sensor's reading as the runtime received it this cycle.
struct SensorSample {
  Wrench wrench = Wrench::Zero();  ///< raw (untared) reading, sensor frame [N, N m]
  std::uint8_t overload_mask = 0;  ///< the profile's overload bits (bit i = axis i)
  bool fresh = false;              ///< a complete reading arrived this cycle
};

/// One drive's feedback as the runtime received it this cycle.
struct JointSample {
  double position_rad = 0.0;    ///< position actual 0x6064 converted [rad]
  double velocity_rad_s = 0.0;  ///< velocity actual 0x606C converted [rad/s]
  bool position_fresh = false;  ///< TPDO1 (statusword, position, torque) arrived this cycle
  bool velocity_fresh = false;  ///< TPDO2 (velocity actual) arrived this cycle
};

/// Everything the signal chain takes in one cycle.
struct SignalSample {
  std::array<JointSample, kJoints> joints{};
  std::array<SensorSample, kCuffs> sensors{};
};

/// Outcome of a tare (per sensor and for the chain).
enum class TareStatus : std::uint8_t {
  kCollecting,  ///< fewer than tare_samples readings so far
  kDone,        ///< bias taken; readings are tared from now on
  kMoved,       ///< a sensor axis spread more than allowed, or a joint moved (refused)
  kSaturated,   ///< a reading was at the range or flagged overloaded (refused)
  kNonFinite,   ///< a reading held NaN or infinity (refused)
};
/// "collecting", "done", "moved", "saturated", "non-finite".
std::string_view ToString(TareStatus s) noexcept;

/// Bias of one F/T sensor, taken over the first N readings. Real-time: noexcept, no heap.
class SensorTare {
 public:
  SensorTare() = default;
  /// @param config  validated; uses tare_samples, the spreads and the ranges
  explicit SensorTare(const SignalConfig& config) noexcept;

  /// Starts collecting again (bias back to zero).
  void Restart() noexcept;
  /// Adds one reading while collecting; returns the status after it. Once kDone or a refusal,
  /// further readings change nothing until Restart().
  TareStatus Add(const Wrench& raw, std::uint8_t overload_mask) noexcept;

  [[nodiscard]] TareStatus status() const noexcept { return status_; }
  [[nodiscard]] const Wrench& bias() const noexcept { return bias_; }  ///< [N, N m]
  [[nodiscard]] int samples() const noexcept { return count_; }
  /// max - min per axis of the readings so far [N, N m].
  [[nodiscard]] Wrench spread() const noexcept { return max_ - min_; }
  /// raw - bias (the bias is zero until kDone).
  [[nodiscard]] Wrench Apply(const Wrench& raw) const noexcept { return raw - bias_; }

 private:
  int needed_ = 1;
  double max_force_spread_ = 1.0, max_torque_spread_ = 0.1;
  double force_range_ = 50.0, torque_range_ = 5.0;
  TareStatus status_ = TareStatus::kCollecting;
  int count_ = 0;
  Wrench sum_ = Wrench::Zero(), min_ = Wrench::Zero(), max_ = Wrench::Zero();
  Wrench bias_ = Wrench::Zero();
};

/// Counters of the chain (monotonic until Reset()).
struct SignalStats {
  std::uint64_t cycles = 0;
  std::array<std::uint64_t, kJoints> position_held{};    ///< missing/non-finite position samples
  std::array<std::uint64_t, kJoints> velocity_held{};    ///< missing/non-finite 0x606C samples
  std::array<std::uint64_t, kCuffs> sensor_held{};       ///< missing/non-finite sensor readings
  std::array<std::uint64_t, kCuffs> sensor_saturated{};  ///< readings at the range / overloaded
};

/// Result of one SignalChain::Update().
enum class SignalStatus : std::uint8_t {
  kTaring,      ///< still collecting the bias: output wrenches are zero
  kReady,       ///< output is the full chain
  kTareFailed,  ///< a tare was refused (see tare_status()): output wrenches are zero
};
/// "taring", "ready", "tare failed".
std::string_view ToString(SignalStatus s) noexcept;

/// The whole chain for the 9 joints and 3 sensors. Construct (validates, may throw), then call
/// Update() once per cycle: noexcept, no heap memory.
class SignalChain {
 public:
  /// @param config    the configuration (validated here)
  /// @param period_s  cycle period T [s], > 0 (also written to ControlInput::dt)
  /// @throws SignalConfigError as ValidateSignalConfig()
  SignalChain(const SignalConfig& config, double period_s);

  /// Forgets everything: filters at rest at the next sample, tare restarted, counters zero.
  void Reset() noexcept;
  /// Restarts only the tare of every sensor (the filters keep running on untared data).
  void RestartTare() noexcept;

  /// One cycle: fills `out` (q, qd, qdd, wrench, dt). The first Update() after construction or
  /// Reset() initialises the filters at rest at its sample. While taring the wrenches are zero.
  SignalStatus Update(const SignalSample& sample, ControlInput& out) noexcept;

  [[nodiscard]] const SignalConfig& config() const noexcept { return config_; }
  [[nodiscard]] double period_s() const noexcept { return period_s_; }
  /// Combined: kDone when all three are, the first refusal (UA, FA, HA order) otherwise.
  [[nodiscard]] TareStatus tare_status() const noexcept;
  [[nodiscard]] const SensorTare& tare(Cuff c) const noexcept { return tare_[static_cast<int>(c)]; }
  [[nodiscard]] const SignalStats& stats() const noexcept { return stats_; }

 private:
  SignalConfig config_;
  double period_s_;
  bool started_ = false;
  bool joints_moved_ = false;
  std::array<bool, kJoints> seen_{};  ///< a fresh position of the joint has been taken
  std::array<SensorTare, kCuffs> tare_;
  std::array<LowPassFilter<6>, kCuffs> ft_filter_;
  std::array<Wrench, kCuffs> last_wrench_{};  ///< last good raw reading
  Differentiator<kJoints> velocity_from_position_;
  LowPassFilter<kJoints> velocity_filter_;  ///< for VelocitySource::kDrive
  Differentiator<kJoints> acceleration_;
  JointVector q_ = JointVector::Zero();         ///< last good position [rad]
  JointVector qd_drive_ = JointVector::Zero();  ///< last good 0x606C [rad/s]
  JointVector q_start_ = JointVector::Zero();   ///< position at the start of the tare [rad]
  Eigen::Matrix<int, kJoints, 1> gap_ = Eigen::Matrix<int, kJoints, 1>::Ones();
  SignalStats stats_;
};

}  // namespace exo::controller
