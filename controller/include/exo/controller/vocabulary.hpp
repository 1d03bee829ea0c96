#pragma once
/// @file
/// The shared vocabulary of exo/model/vocabulary.hpp (joint and cuff names and counts,
/// JointVector, Wrench) by its short names inside exo::controller.

#include "exo/model/vocabulary.hpp"

namespace exo::controller {

using model::JointVector;
using model::kCuffNames;
using model::kCuffs;
using model::kJointNames;
using model::kJoints;
using model::Wrench;

}  // namespace exo::controller
