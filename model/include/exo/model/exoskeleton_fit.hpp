#pragma once
/// @file
/// The exoskeleton's per-subject fit: its adjustable segments (the telescopic tubes of
/// config/exoskeleton.yaml) set to one subject's segment lengths, as an experimenter adjusts
/// the exoskeleton to each volunteer before donning (docs/models.md "Per-subject fit").
///
/// Fit rule: each adjustable segment gets the length of the human segment it spans, clamped to
/// the tube's stroke [min, max]:
///
///   shoulder_width (SC axes to the glenohumeral centre)  <- the subject's SC-to-GH distance
///   upper_arm      (glenohumeral centre to the elbow)    <- the subject's upper arm
///   forearm        (elbow to the wrist centre)           <- the subject's forearm
///
/// (exo::model::ComputeArmSegments gives the human lengths: the volunteer table's segments and
/// the clavicle per stature). A segment of another name has no human counterpart and is an
/// error. Configuration only: throws std::runtime_error naming the file and the segment.

#include <string>
#include <vector>

#include "exo/model/exoskeleton_config.hpp"
#include "exo/model/human_arm.hpp"

namespace exo::model {

/// One fitted segment (for reports: what the subject wanted and what the stroke allowed).
struct FittedSegment {
  std::string name;      ///< the segment key, e.g. "upper_arm"
  double wanted = 0.0;   ///< the subject's segment length [m]
  double length = 0.0;   ///< the set length, `wanted` clamped to [min, max] [m]
  bool clamped = false;  ///< true when the stroke did not reach `wanted`
};

/// The fit of `base` (its URDF, joints and strokes) to `subject`.
struct ExoskeletonFit {
  ExoskeletonConfig config;             ///< `base` with the fitted lengths
  std::vector<FittedSegment> segments;  ///< in `base`'s segment order
};

/// Applies the fit rule (the file comment) to every segment of `base`.
/// @throws std::runtime_error naming base.source and the segment when a segment has no human
///         counterpart
ExoskeletonFit FitExoskeleton(const ExoskeletonConfig& base, const Subject& subject,
                              const ArmModelSettings& settings);

/// The text of an exoskeleton YAML file for `fit` (the layout LoadExoskeletonConfig reads),
/// with `urdf` written as given (a path relative to the written file's folder, or absolute)
/// and a comment header naming `origin` (e.g. "subject 3 of config/subjects.yaml").
std::string WriteExoskeletonConfig(const ExoskeletonFit& fit, const std::string& urdf,
                                   const std::string& origin);

}  // namespace exo::model
