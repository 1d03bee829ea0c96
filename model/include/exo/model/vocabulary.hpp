#pragma once
/// @file
/// The names both sides of the bench share: the exoskeleton's nine joints and three cuffs, in
/// chain order, and the fixed-size vectors the controller and the simulator exchange through
/// them. Index i of a JointVector is joint kJointNames[i]; index c of a per-cuff array is cuff
/// kCuffNames[c].

#include <Eigen/Core>
#include <array>
#include <string_view>

namespace exo::model {

inline constexpr int kJoints = 9;  ///< SC1 SC2 SH1 SH2 EL1 EL2 WR1 WR2 WR3
inline constexpr int kCuffs = 3;   ///< UA, FA, HA

/// Joint names in chain order (the bus map's `joint` keys, the URDF's joint names).
inline constexpr std::array<std::string_view, kJoints> kJointNames = {
    "SC1", "SC2", "SH1", "SH2", "EL1", "EL2", "WR1", "WR2", "WR3"};
/// Cuff (strap, F/T sensor) names in chain order, as the bus map spells them.
inline constexpr std::array<std::string_view, kCuffs> kCuffNames = {"UA", "FA", "HA"};

using JointVector = Eigen::Matrix<double, kJoints, 1>;  ///< one value per joint, chain order
using Wrench = Eigen::Matrix<double, 6, 1>;             ///< [Fx Fy Fz Tx Ty Tz] [N, N m]

}  // namespace exo::model
