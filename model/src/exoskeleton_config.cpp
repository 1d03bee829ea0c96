#include "exo/model/exoskeleton_config.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>

#include "exo/model/urdf_loader.hpp"

namespace exo::model {
namespace {

[[noreturn]] void Fail(std::string_view source, const std::string& what) {
  throw std::runtime_error(std::string(source) + ": " + what);
}

std::string Format(double value) {
  std::ostringstream out;
  out.precision(6);
  out << value;
  return out.str();
}

/// Reads `node[field]` as a positive length [m]; `where` is the key of `node` for messages.
double ReadLength(const YAML::Node& node, const std::string& field, std::string_view source,
                  const std::string& where) {
  const std::string key = where + "." + field;
  if (!node[field]) Fail(source, key + ": missing (expected a length in metres)");
  double value = 0.0;
  try {
    value = node[field].as<double>();
  } catch (const YAML::Exception&) {
    Fail(source, key + ": expected a number of metres, got '" + node[field].Scalar() + "'");
  }
  if (!std::isfinite(value) || !(value > 0.0)) {
    Fail(source, key + ": expected a positive length in metres, got " + Format(value));
  }
  return value;
}

/// "a, b, c" of the names in `joints` (for messages).
std::string JointList(const std::map<std::string, urdf::JointSharedPtr>& joints) {
  std::string list;
  for (const auto& entry : joints) {
    if (!list.empty()) list += ", ";
    list += entry.first;
  }
  return list;
}

[[noreturn]] void FailUnknownKey(std::string_view source, const std::string& key,
                                 const std::string& field) {
  Fail(source, key + "." + field + ": unknown key (expected joint, length, min, max)");
}

void CheckSegmentKeys(const YAML::Node& node, std::string_view source, const std::string& key) {
  for (const auto& field : node) {
    const std::string f = field.first.as<std::string>();
    if (f != "joint" && f != "length" && f != "min" && f != "max") FailUnknownKey(source, key, f);
  }
}

}  // namespace

ExoskeletonConfig LoadExoskeletonConfig(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    Fail(path, "cannot open the configuration file");
  } catch (const YAML::Exception& e) {
    Fail(path, std::string("not valid YAML: ") + e.what());
  }
  ExoskeletonConfig config;
  config.source = path;
  if (!root.IsMap()) Fail(path, "expected a mapping at the top level");
  if (!root["urdf"] || !root["urdf"].IsScalar()) {
    Fail(path, "urdf: missing (expected the URDF path, relative to this file)");
  }
  const std::filesystem::path urdf = root["urdf"].as<std::string>();
  config.urdf_path =
      urdf.is_absolute()
          ? urdf.string()
          : (std::filesystem::path(path).parent_path() / urdf).lexically_normal().string();
  const YAML::Node segments = root["segment_lengths"];
  if (segments) {
    if (!segments.IsMap()) Fail(path, "segment_lengths: expected a mapping of segment names");
    for (const auto& entry : segments) {
      SegmentLength s;
      s.name = entry.first.as<std::string>();
      const std::string key = "segment_lengths." + s.name;
      const YAML::Node& node = entry.second;
      if (!node.IsMap()) Fail(path, key + ": expected {joint, length, min, max}");
      CheckSegmentKeys(node, path, key);
      if (!node["joint"] || !node["joint"].IsScalar()) {
        Fail(path, key + ".joint: missing (expected a URDF joint name)");
      }
      s.joint = node["joint"].as<std::string>();
      s.length = ReadLength(node, "length", path, key);
      s.min = ReadLength(node, "min", path, key);
      s.max = ReadLength(node, "max", path, key);
      if (!(s.min <= s.max)) {
        Fail(path, key + ": min " + Format(s.min) + " m exceeds max " + Format(s.max) + " m");
      }
      if (s.length < s.min || s.length > s.max) {
        Fail(path, key + ".length: " + Format(s.length) + " m is outside the adjustable range [" +
                       Format(s.min) + ", " + Format(s.max) + "] m");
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
    const auto it = model.joints_.find(s.joint);
    if (it == model.joints_.end()) {
      Fail(config.source, key + ": joint '" + s.joint + "' is not in " + std::string(urdf_source) +
                              " (joints: " + JointList(model.joints_) + ")");
    }
    urdf::Vector3& p = it->second->parent_to_joint_origin_transform.position;
    const double nominal = std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z);
    if (!(nominal > 1e-9)) {
      Fail(config.source, key + ": joint '" + s.joint + "' has a zero origin translation in " +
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
  std::shared_ptr<urdf::ModelInterface> model = LoadUrdfFile(config.urdf_path);
  ApplySegmentLengths(config, *model, config.urdf_path);
  return model;
}

}  // namespace exo::model
