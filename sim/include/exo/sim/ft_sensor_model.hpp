#pragma once
/// @file
/// A 6-axis force/torque sensor between an exoskeleton cuff and the structure (ft_ua, ft_fa,
/// ft_ha): what it reads of its strap's wrench.
///
/// Sign and frame: the reading is the wrench the human applies to the exoskeleton through the
/// cuff (StrapState::force/torque, i.e. the load the cuff side puts on the structure side, as a
/// real sensor mounted between them measures it), expressed in the sensor frame: force
/// F_s = R_s^T F [N], torque about the sensor origin T_s = R_s^T (T + (p_C - p_s) x F) [N m].
/// Order [Fx Fy Fz Tx Ty Tz] (exo::hil::rft::Wrench). The cuff's own weight and inertia are not
/// in the reading (as after taring the sensor with the cuff on it).
///
/// Signal chain of one sample, per axis i: x = true_i + bias_i + noise_i (Gaussian, std_i,
/// seeded: the same seed gives the same sequence); |x| > range -> clipped to +-range and
/// overload bit i set (SimFtSensor sends it as the profile's overload flag); then quantised to
/// the protocol resolution (round to nearest multiple of 1/50 N, 1/2000 N m for the Robotous
/// profile). Sample-and-hold: a new sample is taken at the first Update() at or after each
/// sampling instant k / rate_hz; in between the output holds.
///
/// Construction is configuration (throws); Update() is noexcept and allocates nothing.

#include <LinearMath/btTransform.h>

#include <array>
#include <cstdint>
#include <random>
#include <string>

namespace exo::sim {

/// [Fx Fy Fz (N) Tx Ty Tz (N m)]; the same type as exo::hil::rft::Wrench (both are
/// std::array<double, 6>), so a sample feeds the RFT encoder without conversion.
using Wrench = std::array<double, 6>;

/// Constant parameters of one sensor (device parameters; loadable from YAML).
struct FtSensorParams {
  std::string name;                            ///< label, e.g. "UA"
  std::array<double, 6> noise_std{};           ///< per axis [N | N m], >= 0
  std::array<double, 6> bias{};                ///< constant offset per axis [N | N m]
  double force_range_n = 50.0;                 ///< |F| saturation, > 0
  double torque_range_nm = 5.0;                ///< |T| saturation, > 0
  double force_resolution_n = 1.0 / 50.0;      ///< quantum [N], > 0 (Robotous: raw / 50)
  double torque_resolution_nm = 1.0 / 2000.0;  ///< quantum [N m], > 0 (raw / 2000)
  double rate_hz = 1000.0;                     ///< sampling rate, > 0
  std::uint64_t seed = 1;                      ///< noise seed
};

/// One held sample.
struct FtSample {
  Wrench wrench{};                 ///< reading [N | N m], quantised and saturated
  std::uint8_t overload_mask = 0;  ///< bit i: axis i (0 Fx .. 5 Tz) was clipped to its range
  double time_s = -1.0;            ///< simulated time the sample was taken [s]; < 0: none yet
  std::uint64_t count = 0;         ///< samples taken so far
};

/// What a sensor model carries from one update to the next (part of the simulator's SimState).
struct FtSensorState {
  /// The noise generator: the engine and the normal distribution (which keeps a spare
  /// variate) as their standard text (operator<<).
  std::string rng;
  double next_sample_s = 0.0;  ///< simulated time of the next sample [s]
  FtSample output;             ///< the sample held
};

/// The strap wrench (force F and torque T about `point`, world axes) in a sensor frame whose
/// world pose is `sensor` (see the file comment).
Wrench WrenchInSensorFrame(const btTransform& sensor, const btVector3& point,
                           const btVector3& force, const btVector3& torque) noexcept;

/// See the file comment.
class FtSensorModel {
 public:
  /// @throws std::runtime_error naming the sensor and the parameter when one is out of range
  explicit FtSensorModel(const FtSensorParams& params);

  /// At simulated time `time_s` [s] (non-decreasing), with the true wrench in the sensor frame:
  /// takes a sample when one is due, else holds.
  /// @returns true when a new sample was taken
  bool Update(double time_s, const Wrench& true_wrench) noexcept;

  [[nodiscard]] const FtSample& output() const noexcept { return output_; }
  [[nodiscard]] const FtSensorParams& params() const noexcept { return params_; }
  /// The model's state (SimState; allocates: not for the real-time path).
  [[nodiscard]] FtSensorState State() const;
  /// Restores a State() of a model with the same parameters.
  /// @throws std::runtime_error when state.rng is not a generator's text
  void SetState(const FtSensorState& state);

 private:
  FtSensorParams params_;
  double period_s_;
  double next_sample_s_ = 0.0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  FtSample output_;
};

}  // namespace exo::sim
