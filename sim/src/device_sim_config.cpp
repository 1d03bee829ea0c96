#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "exo/sim/devices/sim_config.hpp"
#include "exo/sim/human/motor_model.hpp"
#include "exo/support/format.hpp"
#include "exo/support/yaml_reader.hpp"

namespace exo::sim::devices {

double SimConfig::SubStep() const noexcept {
  const double period = static_cast<double>(cycle_period_ns) * 1e-9;
  const double n = std::ceil(period / max_sub_step_s - 1e-9);
  return period / std::max(1.0, n);
}

namespace {

using support::YamlReader;

/// Six numbers [Fx Fy Fz Tx Ty Tz], each in [lo, hi].
std::array<double, 6> Six(const YamlReader& r, const YAML::Node& node, const std::string& key,
                          double lo, double hi) {
  (void)r.Numbers(node, key, 6, "Fx Fy Fz Tx Ty Tz");  // a list of six finite numbers
  std::array<double, 6> out{};
  for (std::size_t i = 0; i < 6; ++i) out[i] = r.Number(node[i], YamlReader::Item(key, i), lo, hi);
  return out;
}

/// Three numbers, each in [lo, hi].
std::array<double, 3> Three(const YamlReader& r, const YAML::Node& node, const std::string& key,
                            double lo, double hi, const char* what) {
  (void)r.Numbers(node, key, 3, what);  // a list of three finite numbers
  std::array<double, 3> out{};
  for (std::size_t i = 0; i < 3; ++i) out[i] = r.Number(node[i], YamlReader::Item(key, i), lo, hi);
  return out;
}

/// [lo, hi] with min <= lo <= hi <= max.
std::array<double, 2> Interval(const YamlReader& r, const YAML::Node& node, const std::string& key,
                               double min, double max) {
  const std::vector<double> v = r.Numbers(node, key, 2, "lo hi");
  for (std::size_t i = 0; i < 2; ++i) (void)r.Number(node[i], YamlReader::Item(key, i), min, max);
  if (v[0] > v[1]) {
    r.Fail(node, key,
           "expected lo <= hi, got [" + support::FormatNumber(v[0]) + ", " +
               support::FormatNumber(v[1]) + "]");
  }
  return {v[0], v[1]};
}

void ParseTrial(const YamlReader& r, const YAML::Node& t, TrialConfig& c) {
  r.CheckKeys(t, "trial", {"donning", "motor_noise"});
  if (const YAML::Node d = t["donning"]) {
    r.CheckKeys(d, "trial.donning", {"offset_mm_std", "offset_deg_std", "tightness"});
    if (d["offset_mm_std"]) {
      c.offset_mm_std =
          Three(r, d["offset_mm_std"], "trial.donning.offset_mm_std", 0, 25, "x y z in mm");
    }
    if (d["offset_deg_std"]) {
      c.offset_deg_std =
          Three(r, d["offset_deg_std"], "trial.donning.offset_deg_std", 0, 15, "x y z in deg");
    }
    if (d["tightness"]) {
      c.tightness = Interval(r, d["tightness"], "trial.donning.tightness", 0.1, 3);
    }
  }
  if (const YAML::Node n = t["motor_noise"]) {
    r.CheckKeys(n, "trial.motor_noise", {"base_nm", "signal_fraction", "band_hz", "sines"});
    if (n["base_nm"]) c.noise_base_nm = r.Number(n["base_nm"], "trial.motor_noise.base_nm", 0, 1);
    if (n["signal_fraction"]) {
      c.noise_signal_fraction =
          r.Number(n["signal_fraction"], "trial.motor_noise.signal_fraction", 0, 0.5);
    }
    if (n["band_hz"]) {
      c.noise_band_hz = Interval(r, n["band_hz"], "trial.motor_noise.band_hz", 0.01, 50);
    }
    if (n["sines"]) {
      c.noise_sines = static_cast<int>(
          r.Integer(n["sines"], "trial.motor_noise.sines", 1, human::MotorNoiseParams::kMaxSines));
    }
  }
}

SimConfig Parse(const support::YamlReader& r) {
  const YAML::Node& root = r.root();
  const std::filesystem::path& base = r.base_dir();
  SimConfig c;
  c.source = r.source();
  c.bus_map = base / "can/bus_map.yaml";
  c.exoskeleton = base / "exoskeleton.yaml";
  c.subjects = base / "subjects.yaml";
  c.scenarios = base / "scenarios";
  if (root.IsNull()) return c;
  r.CheckKeys(root, "",
              {"paths", "cycle_period_us", "master_loss_periods", "physics", "human", "straps",
               "sensors", "drives", "report", "faults", "hardware_drives", "trial"});
  if (const YAML::Node p = root["paths"]) {
    r.CheckKeys(p, "paths", {"bus_map", "exoskeleton", "subjects", "scenarios"});
    if (p["bus_map"]) c.bus_map = r.Path(p["bus_map"], "paths.bus_map");
    if (p["exoskeleton"]) c.exoskeleton = r.Path(p["exoskeleton"], "paths.exoskeleton");
    if (p["subjects"]) c.subjects = r.Path(p["subjects"], "paths.subjects");
    if (p["scenarios"]) c.scenarios = r.Path(p["scenarios"], "paths.scenarios");
  }
  if (root["cycle_period_us"]) {
    c.cycle_period_ns =
        1000 * r.Integer(root["cycle_period_us"], "cycle_period_us", 100, 1'000'000);
  }
  if (root["master_loss_periods"]) {
    c.master_loss_periods =
        static_cast<int>(r.Integer(root["master_loss_periods"], "master_loss_periods", 0, 100'000));
  }
  if (const YAML::Node p = root["physics"]) {
    r.CheckKeys(p, "physics", {"max_sub_step_s", "friction", "joint_limits", "solver_iterations"});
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
    r.CheckKeys(h, "human",
                {"enabled", "hold_s", "lead_in_s", "feedforward_scale", "hand_stiffness_n_per_m",
                 "hand_damping_ns_per_m", "joint_impedance_scale"});
    if (h["enabled"]) c.human = r.Bool(h["enabled"], "human.enabled");
    if (h["hold_s"]) c.hold_s = r.Number(h["hold_s"], "human.hold_s", 0, 3600);
    if (h["lead_in_s"]) c.lead_in_s = r.Number(h["lead_in_s"], "human.lead_in_s", 0, 60);
    if (h["feedforward_scale"]) {
      c.feedforward_scale = r.Number(h["feedforward_scale"], "human.feedforward_scale", 0, 2);
    }
    // Hand impedance: up to the stiffest hands measured with co-contraction, about 2000 N/m,
    // and ten times the measured viscosity (docs/scenarios.md "Human motor model").
    if (h["hand_stiffness_n_per_m"]) {
      c.hand_stiffness =
          r.Number(h["hand_stiffness_n_per_m"], "human.hand_stiffness_n_per_m", 0, 2000);
    }
    if (h["hand_damping_ns_per_m"]) {
      c.hand_damping = r.Number(h["hand_damping_ns_per_m"], "human.hand_damping_ns_per_m", 0, 100);
    }
    // Co-contraction raises the arm's joint stiffness several-fold (up to about 4 x at the
    // elbow between relaxed and maximal co-contraction, docs/scenarios.md); 5 x bounds it.
    if (h["joint_impedance_scale"]) {
      c.joint_impedance_scale =
          r.Number(h["joint_impedance_scale"], "human.joint_impedance_scale", 0.2, 5);
    }
  }
  if (const YAML::Node s = root["straps"]) {
    r.CheckKeys(s, "straps", {"attach_s", "engage_s"});
    if (s["attach_s"]) {
      c.strap_engagement.attach_s = r.Number(s["attach_s"], "straps.attach_s", 0, 3600);
    }
    if (s["engage_s"]) {
      c.strap_engagement.engage_s = r.Number(s["engage_s"], "straps.engage_s", 0, 10);
    }
  }
  if (const YAML::Node s = root["sensors"]) {
    r.CheckKeys(s, "sensors", {"rate_hz", "noise_std", "bias", "seed"});
    if (s["rate_hz"]) c.sensor_rate_hz = r.Number(s["rate_hz"], "sensors.rate_hz", 1e-3, 1e6);
    if (s["noise_std"]) c.sensor_noise_std = Six(r, s["noise_std"], "sensors.noise_std", 0, 1e3);
    if (s["bias"]) c.sensor_bias = Six(r, s["bias"], "sensors.bias", -1e3, 1e3);
    if (s["seed"]) {
      c.seed = static_cast<std::uint64_t>(
          r.Integer(s["seed"], "sensors.seed", 0, 9'000'000'000'000'000));
    }
  }
  if (const YAML::Node d = root["drives"]) {
    r.CheckKeys(
        d, "drives",
        {"sdo_timeout_ms", "overload_continuous_ratio", "overload_peak_time_s", "holding_brake"});
    if (d["holding_brake"]) c.holding_brakes = r.Bool(d["holding_brake"], "drives.holding_brake");
    if (d["sdo_timeout_ms"]) {
      c.sdo_timeout_ms = r.Integer(d["sdo_timeout_ms"], "drives.sdo_timeout_ms", 1, 3'600'000);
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
  if (const YAML::Node h = root["hardware_drives"]) {
    if (!h.IsSequence()) {
      r.Fail(h, "hardware_drives", "expected a list of joint names or node ids, e.g. [EL2]");
    }
    for (std::size_t i = 0; i < h.size(); ++i) {
      c.hardware_drives.push_back(
          r.NonEmptyString(h[i], "hardware_drives[" + std::to_string(i) + "]"));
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
  if (const YAML::Node t = root["trial"]) ParseTrial(r, t, c.trial);
  if (const YAML::Node p = root["report"]) {
    r.CheckKeys(p, "report", {"period_s"});
    if (p["period_s"]) c.report_period_s = r.Number(p["period_s"], "report.period_s", 0.01, 3600);
  }
  return c;
}

}  // namespace

SimConfig ParseSimConfig(const std::string& yaml_text, const std::string& source,
                         const std::filesystem::path& base) {
  return Parse(support::YamlReader::FromText(yaml_text, source, base));
}

SimConfig LoadSimConfig(const std::filesystem::path& path) {
  return Parse(support::YamlReader::FromFile(path));
}

}  // namespace exo::sim::devices
