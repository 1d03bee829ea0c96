#pragma once
/// @file
/// One trial's own variation, drawn reproducibly from a trial seed (exo-sim --trial-seed N): how
/// the exoskeleton was donned (a cuff offset and a strap tightness per cuff) and the person's
/// motor noise (human::MotorNoiseParams), from the distributions of config `trial:`
/// (TrialConfig, docs/simulator.md "Trials").
///
/// Reproducible everywhere: the generator is std::mt19937_64 seeded with N (its output sequence
/// is fixed by the C++ standard), and the mapping to distributions is ours, not the standard
/// library's (whose std::normal_distribution differs between implementations):
///   uniform u in [0, 1):   (x >> 11) 2^-53, x the generator's next 64-bit output;
///   uniform in [lo, hi]:   lo + (hi - lo) u;
///   normal, truncated:     Box-Muller z = sqrt(-2 ln(1 - u1)) cos(2 pi u2), drawn again
///                          while |z| > 2 (truncated at 2 SD); offset = SD z.
/// Draw order: for UA, FA, HA in turn: offset_mm x, y, z; offset_deg x, y, z; tightness. Then
/// for each arm joint in chain order and each of its K sines: frequency (uniform in band_hz),
/// phase (uniform in [0, 2 pi)). Every value is drawn even when its SD is 0, so the stream does
/// not depend on the SDs.
///
/// Drawing is configuration (allocates); the motor noise it gives is evaluated noexcept.

#include <array>
#include <cstdint>
#include <random>
#include <string>

#include "exo/sim/devices/sim_config.hpp"
#include "exo/sim/human/motor_model.hpp"

namespace exo::sim::devices {

/// The trial's random numbers (see the file comment).
class TrialRandom {
 public:
  explicit TrialRandom(std::uint64_t seed) : engine_(seed) {}
  /// Uniform in [0, 1), 53 random bits.
  double Uniform() noexcept;
  /// Uniform in [lo, hi].
  double Uniform(double lo, double hi) noexcept { return lo + (hi - lo) * Uniform(); }
  /// Standard normal truncated to [-limit, limit] (limit > 0), by rejection.
  double TruncatedNormal(double limit) noexcept;

 private:
  std::mt19937_64 engine_;
};

/// The truncation of the donning offsets' normal distributions [SD].
inline constexpr double kDonningTruncation = 2.0;

/// One cuff's drawn donning.
struct CuffDonning {
  std::string name;                    ///< strap / cuff: UA, FA, HA
  std::array<double, 3> offset_mm{};   ///< added to the strap's offset_position [mm]
  std::array<double, 3> offset_deg{};  ///< added to the strap's offset_rotation [deg]
  double tightness = 1.0;              ///< multiplies the strap's stiffness and damping [-]
};

/// Everything drawn for one trial.
struct TrialDraw {
  std::uint64_t seed = 0;
  std::array<CuffDonning, 3> cuffs;  ///< UA, FA, HA
  human::MotorNoiseParams motor_noise;
};

/// Draws trial `seed` from `config` (see the file comment).
TrialDraw DrawTrial(const TrialConfig& config, std::uint64_t seed);

/// "UA offset_mm 1.2 -3.4 0.5 offset_deg 0.1 2.2 -1.9 tightness 1.07" (the ground truth's
/// header line and exo-sim's start line; 9 significant digits, as the truth's numbers).
std::string DescribeCuff(const CuffDonning& cuff);
/// "motor_noise base_nm 0.05 signal_fraction 0.05 band_hz 0.5 5 sines 8".
std::string DescribeMotorNoise(const TrialConfig& config);

}  // namespace exo::sim::devices
