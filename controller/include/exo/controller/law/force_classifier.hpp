#pragma once
/// @file
/// Sensor data classification: the seed paper's table "The classification of exoskeleton force
/// sensor data", applied to the three cuff wrenches [Fx Fy Fz Tx Ty Tz] (sensor frames, x along
/// the segment towards distal):
///
/// | component                  | UA (s)   | FA (e)   | HA (w)       |
/// |----------------------------|----------|----------|--------------|
/// | major (MC)                 | Fy Fz    | Fy Fz    | Tx Fy Fz     |
/// | assistant (AC)             | Ty Tz    | Ty Tz    | Ty Tz        |
/// | coordination, uncoupled    | Fx       | Fx       | Fx           |
/// | coordination, coupled      | -        | Fy Fz    | Fy Fz        |
/// | redundant (RC)             | Tx       | Tx       | -            |
///
/// The coupled coordination components are the same measurements as major components (that is
/// the conflict the intention distinction module resolves). Redundant components are
/// attenuated by a configurable factor (ClassifierConfig::redundant_gain; default 0, the
/// paper's F_a vectors, which carry zeros in those slots).

#include <array>
#include <cstdint>

#include "exo/controller/law/control_law.hpp"

namespace exo::controller {

/// Classes of one cuff's wrench; each is the wrench with the other axes zeroed [N, N m].
struct CuffComponents {
  Wrench major = Wrench::Zero();                   ///< MC
  Wrench assistant = Wrench::Zero();               ///< AC
  Wrench coordination_uncoupled = Wrench::Zero();  ///< CC not shared with the MC
  Wrench coordination_coupled = Wrench::Zero();    ///< CC that are also MC
  Wrench redundant = Wrench::Zero();               ///< RC, already multiplied by the factor
};

/// The classification of all three cuffs, indexed by Cuff.
struct ClassifiedForces {
  std::array<CuffComponents, kCuffs> cuff{};
};

/// Axis indices of a wrench.
enum WrenchAxis : int { kFx = 0, kFy = 1, kFz = 2, kTx = 3, kTy = 4, kTz = 5 };

/// Which axes belong to a class at a cuff: bit i = axis i (kFx .. kTz).
struct ClassMasks {
  std::uint8_t major, assistant, coordination_uncoupled, coordination_coupled, redundant;
};

/// The table above, as masks, indexed by Cuff.
inline constexpr std::array<ClassMasks, kCuffs> kClassTable{{
    // UA: MC Fy Fz, AC Ty Tz, CC uncoupled Fx, no coupled CC, RC Tx.
    {0b000110, 0b110000, 0b000001, 0b000000, 0b001000},
    // FA: MC Fy Fz, AC Ty Tz, CC uncoupled Fx, coupled Fy Fz, RC Tx.
    {0b000110, 0b110000, 0b000001, 0b000110, 0b001000},
    // HA: MC Tx Fy Fz, AC Ty Tz, CC uncoupled Fx, coupled Fy Fz, no RC.
    {0b001110, 0b110000, 0b000001, 0b000110, 0b000000},
}};

/// Splits the cuff wrenches by the table. Const after construction; Classify() is real-time.
class ForceClassifier {
 public:
  /// @param redundant_gain  factor on the RC [-], in [0, 1] (checked by the config loader)
  explicit ForceClassifier(double redundant_gain) noexcept : redundant_gain_(redundant_gain) {}

  /// @param[in]  wrench  UA, FA, HA wrenches, sensor frames [N, N m]
  /// @param[out] out     every field written
  void Classify(const std::array<Wrench, kCuffs>& wrench, ClassifiedForces& out) const noexcept;

  [[nodiscard]] double redundant_gain() const noexcept { return redundant_gain_; }

 private:
  double redundant_gain_;
};

}  // namespace exo::controller
