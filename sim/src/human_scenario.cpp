#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "exo/sim/human/scenario.hpp"
#include "exo/support/yaml_reader.hpp"

namespace exo::sim::human {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

using support::YamlReader;

/// A list of exactly Size numbers.
template <int Size>
Eigen::Matrix<double, Size, 1> Vector(const YamlReader& r, const YAML::Node& node,
                                      const std::string& key) {
  const std::vector<double> v = r.Numbers(node, key, static_cast<std::size_t>(Size));
  return Eigen::Map<const Eigen::Matrix<double, Size, 1>>(v.data());
}

StrapSettings ReadStrap(const YamlReader& r, const YAML::Node& node, const std::string& prefix) {
  r.CheckKeys(node, prefix,
              {"offset_mm", "offset_deg", "stiffness_n_per_mm", "stiffness_nm_per_rad",
               "damping_ns_per_m", "damping_nms_per_rad"});
  StrapSettings s;
  auto vec = [&](const char* key, std::optional<Eigen::Vector3d>& out, bool positive) {
    if (!node[key]) return;
    out = Vector<3>(r, node[key], YamlReader::Child(prefix, key));
    if (positive && ((out->array() < 0.0).any())) {
      r.Fail(node[key], YamlReader::Child(prefix, key), "expected values >= 0");
    }
  };
  vec("offset_mm", s.offset_mm, false);
  vec("offset_deg", s.offset_deg, false);
  vec("stiffness_n_per_mm", s.stiffness_n_per_mm, true);
  vec("stiffness_nm_per_rad", s.stiffness_nm_per_rad, true);
  vec("damping_ns_per_m", s.damping_ns_per_m, true);
  vec("damping_nms_per_rad", s.damping_nms_per_rad, true);
  return s;
}

std::optional<PathPlane> ParsePlane(const std::string& name) {
  if (name == "frontal") return PathPlane::kFrontal;
  if (name == "sagittal") return PathPlane::kSagittal;
  if (name == "horizontal") return PathPlane::kHorizontal;
  return std::nullopt;
}

std::string SpeedLabel(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%g", v);
  return buffer;
}

}  // namespace

std::vector<Scenario> LoadScenarioFile(const std::string& path) {
  const YamlReader r = YamlReader::FromFile(path);
  const YAML::Node& root = r.root();
  if (!root.IsMap()) r.Fail(root, "(file)", "expected a mapping with name, task, ...");
  const std::vector<std::string> common = {"name",       "description", "task",   "subject",
                                           "duration_s", "cycles",      "straps", "posture_deg"};
  const std::vector<std::string> pendulum = {"peak_speed", "amplitude_deg", "center_deg"};
  const std::vector<std::string> closed = {"center_m",        "plane", "side_m",
                                           "corner_radius_m", "laps",  "ramp_s"};
  const std::vector<std::string> square = {"center_m", "plane", "side_m", "laps", "pause_s"};
  const std::vector<std::string> punch = {"center_m", "direction", "distance_m", "strike_s",
                                          "hold_s",   "retract_s", "rest_s"};
  if (!root["task"]) r.Fail(root, "task", "missing (one of: " + TaskKindNames() + ")");
  const std::string kind_name = r.String(root["task"], "task");
  const std::optional<TaskKind> kind = ParseTaskKind(kind_name);
  if (!kind) {
    r.Fail(root["task"], "task",
           "unknown task '" + kind_name + "' (one of: " + TaskKindNames() + ")");
  }
  std::vector<std::string> allowed = common;
  const std::vector<std::string>* specific = &pendulum;
  switch (*kind) {
    case TaskKind::kSliderTrack:
    case TaskKind::kTraceCircle:
    case TaskKind::kFastCircle: specific = &closed; break;
    case TaskKind::kTraceSquare: specific = &square; break;
    case TaskKind::kPunch: specific = &punch; break;
    default: break;
  }
  allowed.insert(allowed.end(), specific->begin(), specific->end());
  for (const auto& item : root) {
    const std::string key = item.first.Scalar();  // empty for a key that is not a scalar
    if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
    const bool other_task = std::find(pendulum.begin(), pendulum.end(), key) != pendulum.end() ||
                            std::find(closed.begin(), closed.end(), key) != closed.end() ||
                            std::find(square.begin(), square.end(), key) != square.end() ||
                            std::find(punch.begin(), punch.end(), key) != punch.end();
    std::string list;
    for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
    std::string message =
        other_task ? "not a parameter of task '" + kind_name + "'" : "unknown key";
    message += " (expected one of: ";
    message += list;
    message += ')';
    r.Fail(item.first, key, message);
  }

  Scenario base;
  base.source = path;
  if (!root["name"]) r.Fail(root, "name", "missing (the scenario's name)");
  base.name = r.NonEmptyString(root["name"], "name");
  if (root["description"]) base.description = r.String(root["description"], "description");
  if (root["subject"]) {
    base.subject = static_cast<int>(r.Integer(root["subject"], "subject", 1, 1'000'000));
  }
  TaskParameters& t = base.task;
  t = DefaultTaskParameters(*kind);
  if (root["posture_deg"]) t.posture = Vector<9>(r, root["posture_deg"], "posture_deg") * kDeg;
  if (root["straps"]) {
    const YAML::Node straps = root["straps"];
    r.CheckKeys(straps, "straps", {"ua", "fa", "ha"});
    if (straps["ua"]) base.straps.ua = ReadStrap(r, straps["ua"], "straps.ua");
    if (straps["fa"]) base.straps.fa = ReadStrap(r, straps["fa"], "straps.fa");
    if (straps["ha"]) base.straps.ha = ReadStrap(r, straps["ha"], "straps.ha");
  }
  const bool has_duration = static_cast<bool>(root["duration_s"]);
  const bool has_cycles = static_cast<bool>(root["cycles"]);
  if (has_duration && has_cycles) {
    r.Fail(root["cycles"], "cycles", "give either duration_s or cycles, not both");
  }
  if (has_cycles && !IsJointTask(*kind)) {
    r.Fail(root["cycles"], "cycles", "only pendulum tasks take cycles; use duration_s");
  }
  if (!has_duration && !has_cycles) {
    r.Fail(root, "duration_s",
           std::string("missing duration: expected duration_s [s]") +
               (IsJointTask(*kind) ? " or cycles (back-and-forth movements)" : ""));
  }
  double cycles = 0.0;
  if (has_duration) t.duration = r.Positive(root["duration_s"], "duration_s");
  if (has_cycles) cycles = r.Positive(root["cycles"], "cycles");

  std::vector<Scenario> out;
  if (IsJointTask(*kind)) {
    if (root["amplitude_deg"]) {
      const double a = r.Positive(root["amplitude_deg"], "amplitude_deg") * kDeg;
      for (int k = 0; k < t.num_joints; ++k) {
        PendulumJoint& j = t.pendulum[static_cast<std::size_t>(k)];
        j.amplitude = std::copysign(a, j.amplitude);
      }
    }
    if (root["center_deg"]) {
      if (t.num_joints != 1) {
        r.Fail(root["center_deg"], "center_deg", "only single-joint pendulums take center_deg");
      }
      t.pendulum[0].center = r.Number(root["center_deg"], "center_deg") * kDeg;
    }
    if (!root["peak_speed"]) {
      r.Fail(root, "peak_speed",
             "missing: expected a speed or a list of speeds in 0.5 .. 3.5 rad/s");
    }
    const YAML::Node speeds = root["peak_speed"];
    std::vector<std::pair<double, YAML::Node>> list;
    if (speeds.IsSequence()) {
      if (speeds.size() == 0) r.Fail(speeds, "peak_speed", "expected at least one speed");
      for (std::size_t i = 0; i < speeds.size(); ++i) {
        list.emplace_back(r.Number(speeds[i], "peak_speed[" + std::to_string(i) + "]"), speeds[i]);
      }
    } else {
      list.emplace_back(r.Number(speeds, "peak_speed"), speeds);
    }
    for (const auto& [v, node] : list) {
      if (!(v >= 0.5 - 1e-9 && v <= 3.5 + 1e-9)) {
        r.Fail(node, "peak_speed",
               "speed " + SpeedLabel(v) + " rad/s outside 0.5 .. 3.5 rad/s (the paper's range)");
      }
      Scenario s = base;
      s.task.peak_speed = v;
      if (has_cycles) s.task.duration = cycles * PendulumPeriod(s.task);
      s.name = base.name + "@" + SpeedLabel(v);
      out.push_back(std::move(s));
    }
    return out;
  }
  if (root["center_m"]) t.center = Vector<3>(r, root["center_m"], "center_m");
  if (root["plane"]) {
    const std::string plane = r.String(root["plane"], "plane");
    const std::optional<PathPlane> p = ParsePlane(plane);
    if (!p) {
      r.Fail(root["plane"], "plane",
             "unknown plane '" + plane + "' (expected frontal, sagittal or horizontal)");
    }
    t.plane = *p;
  }
  if (root["side_m"]) t.side = r.Positive(root["side_m"], "side_m");
  if (root["corner_radius_m"]) {
    t.corner_radius = r.Positive(root["corner_radius_m"], "corner_radius_m");
    if (2.0 * t.corner_radius > t.side) {
      r.Fail(root["corner_radius_m"], "corner_radius_m", "expected at most side_m / 2");
    }
  }
  if (root["laps"]) t.laps = r.Positive(root["laps"], "laps");
  if (root["ramp_s"]) t.ramp = r.Positive(root["ramp_s"], "ramp_s");
  if (root["pause_s"]) t.pause = r.NonNegative(root["pause_s"], "pause_s");
  if (root["direction"]) {
    t.direction = Vector<3>(r, root["direction"], "direction");
    if (t.direction.norm() < 1e-9)
      r.Fail(root["direction"], "direction", "expected a non-zero vector");
  }
  if (root["distance_m"]) t.distance = r.Positive(root["distance_m"], "distance_m");
  if (root["strike_s"]) t.strike = r.Positive(root["strike_s"], "strike_s");
  if (root["hold_s"]) t.hold = r.NonNegative(root["hold_s"], "hold_s");
  if (root["retract_s"]) t.retract = r.Positive(root["retract_s"], "retract_s");
  if (root["rest_s"]) t.rest = r.NonNegative(root["rest_s"], "rest_s");
  if ((*kind == TaskKind::kSliderTrack || *kind == TaskKind::kTraceCircle ||
       *kind == TaskKind::kFastCircle) &&
      t.duration < 2.0 * t.ramp) {
    r.Fail(root["duration_s"], "duration_s", "expected at least 2 ramp_s");
  }
  out.push_back(base);
  return out;
}

std::vector<Scenario> LoadScenarioDirectory(const std::string& directory) {
  std::vector<std::string> files;
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(directory, error)) {
    if (entry.path().extension() == ".yaml") files.push_back(entry.path().string());
  }
  if (error) throw std::runtime_error(directory + ": cannot list the scenario directory");
  std::sort(files.begin(), files.end());
  std::vector<Scenario> all;
  std::set<std::string> names;
  for (const std::string& f : files) {
    for (Scenario& s : LoadScenarioFile(f)) {
      if (!names.insert(s.name).second) {
        std::string message = f;
        message += ": name: scenario '";
        message += s.name;
        message += "' is also defined by another file in ";
        message += directory;
        throw std::runtime_error(message);
      }
      all.push_back(std::move(s));
    }
  }
  return all;
}

const Scenario& FindScenario(const std::vector<Scenario>& scenarios, std::string_view name) {
  for (const Scenario& s : scenarios) {
    if (s.name == name) return s;
  }
  std::string list;
  for (const Scenario& s : scenarios) list += (list.empty() ? "" : ", ") + s.name;
  throw std::runtime_error("no scenario '" + std::string(name) + "' (scenarios: " + list + ")");
}

}  // namespace exo::sim::human
