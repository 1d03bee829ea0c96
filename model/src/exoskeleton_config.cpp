#include "exo/model/exoskeleton_config.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>

#include "exo/model/urdf_loader.hpp"
#include "exo/support/format.hpp"
#include "exo/support/yaml_reader.hpp"

namespace exo::model {
namespace {

[[noreturn]] void Fail(std::string_view source, const std::string& what) {
  throw std::runtime_error(std::string(source) + ": " + what);
}

using support::FormatNumber;
using support::YamlReader;

/// "a, b, c" of the names in `joints` (for messages).
std::string JointList(const std::map<std::string, urdf::JointSharedPtr>& joints) {
  std::string list;
  for (const auto& entry : joints) {
    if (!list.empty()) list += ", ";
    list += entry.first;
  }
  return list;
}

}  // namespace

ExoskeletonConfig LoadExoskeletonConfig(const std::string& path) {
  const YamlReader r = YamlReader::FromFile(path);
  const YAML::Node& root = r.root();
  ExoskeletonConfig config;
  config.source = path;
  r.CheckKeys(root, "", {"urdf", "segment_lengths"});
  const YAML::Node urdf = r.Required(root, "", "urdf", "the URDF path, relative to this file");
  config.urdf_path = r.Path(urdf, "urdf").lexically_normal().string();
  config.urdf_line = urdf.Mark().line + 1;
  if (const YAML::Node segments = root["segment_lengths"]) {
    if (!segments.IsMap()) {
      r.Fail(segments, "segment_lengths", "expected a mapping of segment names");
    }
    for (const auto& entry : segments) {
      SegmentLength s;
      s.name = entry.first.Scalar();
      const std::string key = YamlReader::Child("segment_lengths", s.name);
      const YAML::Node& node = entry.second;
      r.CheckKeys(node, key, {"joint", "length", "min", "max"});
      const YAML::Node joint = r.Required(node, key, "joint", "a URDF joint name");
      s.joint = r.NonEmptyString(joint, YamlReader::Child(key, "joint"));
      s.joint_line = joint.Mark().line + 1;
      const auto length = [&](const char* field) {
        return r.Positive(r.Required(node, key, field, "a length in metres"),
                          YamlReader::Child(key, field));
      };
      s.length = length("length");
      s.min = length("min");
      s.max = length("max");
      if (!(s.min <= s.max)) {
        r.Fail(node, key,
               "min " + FormatNumber(s.min) + " m exceeds max " + FormatNumber(s.max) + " m");
      }
      if (s.length < s.min || s.length > s.max) {
        r.Fail(node["length"], YamlReader::Child(key, "length"),
               FormatNumber(s.length) + " m is outside the adjustable range [" +
                   FormatNumber(s.min) + ", " + FormatNumber(s.max) + "] m");
      }
      config.segments.push_back(s);
    }
  }
  return config;
}

void ApplySegmentLengths(const ExoskeletonConfig& config, urdf::ModelInterface& model,
                         std::string_view urdf_source) {
  for (const SegmentLength& s : config.segments) {
    const std::string key = "segment_lengths." + s.name + ".joint";
    const std::string source =
        s.joint_line > 0 ? config.source + ":" + std::to_string(s.joint_line) : config.source;
    const auto it = model.joints_.find(s.joint);
    if (it == model.joints_.end()) {
      Fail(source, key + ": joint '" + s.joint + "' is not in " + std::string(urdf_source) +
                       " (joints: " + JointList(model.joints_) + ")");
    }
    urdf::Vector3& p = it->second->parent_to_joint_origin_transform.position;
    const double nominal = std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z);
    if (!(nominal > 1e-9)) {
      Fail(source, key + ": joint '" + s.joint + "' has a zero origin translation in " +
                       std::string(urdf_source) + ", so there is no segment to adjust");
    }
    const double scale = s.length / nominal;
    p.x *= scale;
    p.y *= scale;
    p.z *= scale;
  }
}

std::shared_ptr<urdf::ModelInterface> LoadConfiguredExoskeleton(const std::string& config_path) {
  const ExoskeletonConfig config = LoadExoskeletonConfig(config_path);
  std::shared_ptr<urdf::ModelInterface> model;
  try {
    model = LoadUrdfFile(config.urdf_path);
  } catch (const std::runtime_error& e) {
    // Which file named the URDF, then what is wrong with it.
    Fail(config.source + ":" + std::to_string(config.urdf_line), "urdf: " + std::string(e.what()));
  }
  ApplySegmentLengths(config, *model, config.urdf_path);
  return model;
}

}  // namespace exo::model
