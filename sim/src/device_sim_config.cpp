#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <vector>

#include "exo/sim/devices/sim_config.hpp"

namespace exo::sim::devices {
namespace {

class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void Fail(const YAML::Node& node, const std::string& key,
                         const std::string& what) const {
    std::string where = file_;
    if (node.IsDefined() && node.Mark().line >= 0) {
      where += ":" + std::to_string(node.Mark().line + 1);
    }
    throw SimConfigError(where + ": " + key + ": " + what);
  }

  void CheckKeys(const YAML::Node& map, const std::string& prefix,
                 const std::vector<std::string>& allowed) const {
    if (!map.IsMap()) Fail(map, prefix.empty() ? "(top level)" : prefix, "expected a mapping");
    for (const auto& item : map) {
      const std::string key = item.first.as<std::string>();
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
        std::string list;
        for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
        Fail(item.first, prefix + key, "unknown key (expected one of: " + list + ")");
      }
    }
  }

  double Number(const YAML::Node& node, const std::string& key, double lo, double hi) const {
    if (!node.IsScalar()) Fail(node, key, "expected a number");
    double v = 0.0;
    try {
      v = node.as<double>();
    } catch (const YAML::BadConversion&) {
      Fail(node, key, "expected a number, got '" + node.Scalar() + "'");
    }
    if (!std::isfinite(v) || v < lo || v > hi) {
      std::ostringstream os;
      os << "expected a number in [" << lo << ", " << hi << "], got " << node.Scalar();
      Fail(node, key, os.str());
    }
    return v;
  }

  std::int64_t Integer(const YAML::Node& node, const std::string& key, double lo, double hi) const {
    const double v = Number(node, key, lo, hi);
    if (v != std::round(v)) Fail(node, key, "expected an integer, got " + node.Scalar());
    return static_cast<std::int64_t>(v);
  }

  bool Bool(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar()) Fail(node, key, "expected true or false");
    try {
      return node.as<bool>();
    } catch (const YAML::BadConversion&) {
      Fail(node, key, "expected true or false, got '" + node.Scalar() + "'");
    }
  }

  std::string String(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar() || node.Scalar().empty()) Fail(node, key, "expected a non-empty string");
    return node.Scalar();
  }

  std::array<double, 6> Six(const YAML::Node& node, const std::string& key, double lo,
                            double hi) const {
    if (!node.IsSequence() || node.size() != 6) {
      Fail(node, key, "expected a list of 6 numbers [Fx Fy Fz Tx Ty Tz]");
    }
    std::array<double, 6> out{};
    for (std::size_t i = 0; i < 6; ++i) {
      out[i] = Number(node[i], key + "[" + std::to_string(i) + "]", lo, hi);
    }
    return out;
  }

 private:
  std::string file_;
};

}  // namespace

double SimConfig::SubStep() const noexcept {
  const double period = static_cast<double>(cycle_period_ns) * 1e-9;
  const double n = std::ceil(period / max_sub_step_s - 1e-9);
  return period / std::max(1.0, n);
}

SimConfig ParseSimConfig(const std::string& yaml_text, const std::string& source,
                         const std::filesystem::path& base) {
  const Reader r(source);
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw SimConfigError(source + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  SimConfig c;
  c.source = source;
  c.bus_map = base / "can/bus_map.yaml";
  c.exoskeleton = base / "exoskeleton.yaml";
  c.subjects = base / "subjects.yaml";
  c.scenarios = base / "scenarios";
  if (root.IsNull()) return c;
  r.CheckKeys(
      root, "",
      {"paths", "cycle_period_us", "physics", "human", "sensors", "drives", "report", "faults"});
  if (const YAML::Node p = root["paths"]) {
    r.CheckKeys(p, "paths.", {"bus_map", "exoskeleton", "subjects", "scenarios"});
    if (p["bus_map"]) c.bus_map = base / r.String(p["bus_map"], "paths.bus_map");
    if (p["exoskeleton"]) c.exoskeleton = base / r.String(p["exoskeleton"], "paths.exoskeleton");
    if (p["subjects"]) c.subjects = base / r.String(p["subjects"], "paths.subjects");
    if (p["scenarios"]) c.scenarios = base / r.String(p["scenarios"], "paths.scenarios");
  }
  if (root["cycle_period_us"]) {
    c.cycle_period_ns = 1000 * r.Integer(root["cycle_period_us"], "cycle_period_us", 100, 1e6);
  }
  if (const YAML::Node p = root["physics"]) {
    r.CheckKeys(p, "physics.", {"max_sub_step_s", "friction", "joint_limits", "solver_iterations"});
    if (p["max_sub_step_s"]) {
      c.max_sub_step_s = r.Number(p["max_sub_step_s"], "physics.max_sub_step_s", 1e-6, 0.01);
    }
    if (p["friction"]) c.friction = r.Bool(p["friction"], "physics.friction");
    if (p["joint_limits"]) c.joint_limits = r.Bool(p["joint_limits"], "physics.joint_limits");
    if (p["solver_iterations"]) {
      c.solver_iterations =
          static_cast<int>(r.Integer(p["solver_iterations"], "physics.solver_iterations", 1, 1000));
    }
  }
  if (const YAML::Node h = root["human"]) {
    r.CheckKeys(h, "human.", {"enabled", "hold_s", "lead_in_s", "feedforward_scale"});
    if (h["enabled"]) c.human = r.Bool(h["enabled"], "human.enabled");
    if (h["hold_s"]) c.hold_s = r.Number(h["hold_s"], "human.hold_s", 0, 3600);
    if (h["lead_in_s"]) c.lead_in_s = r.Number(h["lead_in_s"], "human.lead_in_s", 0, 60);
    if (h["feedforward_scale"]) {
      c.feedforward_scale = r.Number(h["feedforward_scale"], "human.feedforward_scale", 0, 2);
    }
  }
  if (const YAML::Node s = root["sensors"]) {
    r.CheckKeys(s, "sensors.", {"rate_hz", "noise_std", "bias", "seed"});
    if (s["rate_hz"]) c.sensor_rate_hz = r.Number(s["rate_hz"], "sensors.rate_hz", 1e-3, 1e6);
    if (s["noise_std"]) c.sensor_noise_std = r.Six(s["noise_std"], "sensors.noise_std", 0, 1e3);
    if (s["bias"]) c.sensor_bias = r.Six(s["bias"], "sensors.bias", -1e3, 1e3);
    if (s["seed"])
      c.seed = static_cast<std::uint64_t>(r.Integer(s["seed"], "sensors.seed", 0, 9e15));
  }
  if (const YAML::Node d = root["drives"]) {
    r.CheckKeys(d, "drives.",
                {"sdo_timeout_ms", "overload_continuous_ratio", "overload_peak_time_s"});
    if (d["sdo_timeout_ms"]) {
      c.sdo_timeout_ms = r.Integer(d["sdo_timeout_ms"], "drives.sdo_timeout_ms", 1, 3.6e6);
    }
    if (d["overload_continuous_ratio"]) {
      c.i2t.continuous_ratio =
          r.Number(d["overload_continuous_ratio"], "drives.overload_continuous_ratio", 0.01, 10);
    }
    if (d["overload_peak_time_s"]) {
      c.i2t.peak_time_s =
          r.Number(d["overload_peak_time_s"], "drives.overload_peak_time_s", 0, 3600);
    }
  }
  if (const YAML::Node f = root["faults"]) {
    if (!f.IsSequence()) r.Fail(f, "faults", "expected a list of " + std::string(kFaultSyntax));
    for (std::size_t i = 0; i < f.size(); ++i) {
      const std::string key = "faults[" + std::to_string(i) + "]";
      const std::string text = r.String(f[i], key);
      try {
        c.faults.push_back(ParseFaultSpec(text));
      } catch (const std::invalid_argument& e) {
        r.Fail(f[i], key, e.what());
      }
    }
  }
  if (const YAML::Node p = root["report"]) {
    r.CheckKeys(p, "report.", {"period_s"});
    if (p["period_s"]) c.report_period_s = r.Number(p["period_s"], "report.period_s", 0.01, 3600);
  }
  return c;
}

SimConfig LoadSimConfig(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw SimConfigError(path.string() + ": cannot be read");
  std::ostringstream text;
  text << in.rdbuf();
  return ParseSimConfig(text.str(), path.string(), path.parent_path());
}

}  // namespace exo::sim::devices
