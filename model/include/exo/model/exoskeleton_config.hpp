#pragma once
/// @file
/// The exoskeleton's per-user mechanical settings (config/exoskeleton.yaml): which URDF, and the
/// length of each adjustable segment (the telescopic tubes real exoskeletons have at the shoulder,
/// upper arm and forearm), applied to the URDF before anything is built from it, so the
/// controller's model and the simulator's bodies see the same adjusted chain.
///
/// An adjustment names a URDF joint and sets the length [m] of that joint's origin translation
/// (the segment from the previous joint centre to this one), keeping its direction: everything
/// distal moves along the segment; the links' inertial parameters are kept (the tube's own mass
/// shift is neglected, see docs/models.md).
///
/// Configuration only: throws std::runtime_error naming the file, the key and what was expected.

#include <urdf_model/model.h>

#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace exo::model {

/// One adjustable segment.
struct SegmentLength {
  std::string name;     ///< key under `segment_lengths`, e.g. "upper_arm"
  std::string joint;    ///< URDF joint whose origin translation is the segment
  double length = 0.0;  ///< set length [m]
  double min = 0.0;     ///< shortest setting the hardware allows [m]
  double max = 0.0;     ///< longest setting the hardware allows [m]
  int joint_line = 0;   ///< 1-based line of `joint` in the file (messages; 0 = unknown)
};

/// Contents of config/exoskeleton.yaml.
struct ExoskeletonConfig {
  std::string source;                   ///< the YAML file it came from
  std::string urdf_path;                ///< URDF file, resolved against the YAML's folder
  std::vector<SegmentLength> segments;  ///< in file order
  int urdf_line = 0;                    ///< 1-based line of `urdf` in the file (0 = unknown)
};

/// Reads config/exoskeleton.yaml.
/// Expected layout: `urdf: <path relative to the YAML file>` and `segment_lengths:` mapping
/// segment names to `{joint: <URDF joint>, length: <m>, min: <m>, max: <m>}`.
/// @throws std::runtime_error naming `path`, the key and what was expected; a length outside
///         [min, max] is an error
ExoskeletonConfig LoadExoskeletonConfig(const std::string& path);

/// Sets every segment's length on `model` (urdfdom's description, mutated in place).
/// @param[in] urdf_source  label of the URDF for messages
/// @throws std::runtime_error naming the config file, the segment and the joint when the joint
///         is not in the URDF or its nominal origin translation is zero (no direction to scale)
void ApplySegmentLengths(const ExoskeletonConfig& config, urdf::ModelInterface& model,
                         std::string_view urdf_source);

/// LoadExoskeletonConfig() + LoadUrdfFile() + ApplySegmentLengths(): the exoskeleton URDF as
/// configured, ready for Model<9>::FromUrdf() and exo::sim's multibody builder.
std::shared_ptr<urdf::ModelInterface> LoadConfiguredExoskeleton(const std::string& config_path);

}  // namespace exo::model
