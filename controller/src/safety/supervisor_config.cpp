// The supervisor's configuration: validation of SafetyConfig and SafetyLimits, the stability
// check of the gains, the YAML section, and the limits fixed at construction.
#include "exo/controller/safety/supervisor_config.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "exo/controller/safety/supervisor.hpp"
#include "exo/support/format.hpp"
#include "exo/support/yaml_reader.hpp"

namespace exo::controller {
namespace {

using support::FormatNumber;

[[noreturn]] void Fail(const std::string& key, const std::string& value, std::string_view what) {
  throw SafetyConfigError(key + ": " + value + ": expected " + std::string(what));
}

void CheckPositive(const std::string& key, double v, std::string_view what) {
  if (!std::isfinite(v) || !(v > 0.0)) Fail(key, FormatNumber(v), what);
}

void CheckJoints(const std::string& key, const JointVector& v, bool allow_zero,
                 std::string_view what) {
  for (int j = 0; j < kJoints; ++j) {
    const bool ok = std::isfinite(v(j)) && (allow_zero ? v(j) >= 0.0 : v(j) > 0.0);
    if (!ok) {
      Fail(key + "[" + std::to_string(j) + " " + std::string(kJointNames[j]) + "]",
           FormatNumber(v(j)), what);
    }
  }
}

void CheckCount(const std::string& key, int v, int min, std::string_view what) {
  if (v < min || v > 1000000) Fail(key, std::to_string(v), what);
}

}  // namespace

void ValidateSafetyConfig(const SafetyConfig& c) {
  const std::string p = "safety.";
  CheckPositive(p + "wall_margin_rad", c.wall_margin_rad, "a margin > 0 rad");
  CheckJoints(p + "wall_stiffness_nm_per_rad", c.wall_stiffness_nm_per_rad, true,
              "a stiffness >= 0 N m/rad");
  CheckJoints(p + "wall_damping_nm_s_per_rad", c.wall_damping_nm_s_per_rad, true,
              "a damping >= 0 N m s/rad");
  CheckJoints(p + "hold_damping_nm_s_per_rad", c.hold_damping_nm_s_per_rad, true,
              "a damping >= 0 N m s/rad");
  if (!std::isfinite(c.position_limit_tolerance_rad) || c.position_limit_tolerance_rad < 0.0) {
    Fail(p + "position_limit_tolerance_rad", FormatNumber(c.position_limit_tolerance_rad),
         "a tolerance >= 0 rad");
  }
  CheckPositive(p + "velocity_limit_rad_s", c.velocity_limit_rad_s, "a velocity > 0 rad/s");
  CheckJoints(p + "torque_limit_nm", c.torque_limit_nm, true,
              "a torque limit >= 0 N m (0 = the drive's and URDF's)");
  CheckPositive(p + "torque_rate_limit_nm_per_s", c.torque_rate_limit_nm_per_s, "a rate > 0 N m/s");
  CheckCount(p + "max_missed_cycles", c.max_missed_cycles, 0, "a number of cycles >= 0");
  CheckCount(p + "stuck_cycles", c.stuck_cycles, 0, "a number of cycles >= 0 (0 = off)");
  CheckPositive(p + "force_range_n", c.force_range_n, "a sensor force range > 0 N");
  CheckPositive(p + "torque_range_nm", c.torque_range_nm, "a sensor torque range > 0 N m");
  CheckCount(p + "hold_velocity_cycles", c.hold_velocity_cycles, 1, "a number of cycles >= 1");
  CheckCount(p + "quick_stop_cycles", c.quick_stop_cycles, 1, "a number of cycles >= 1");
}

void ValidateSafetyLimits(const SafetyLimits& l, const SafetyConfig& c) {
  for (int j = 0; j < kJoints; ++j) {
    const std::string at = "[" + std::to_string(j) + " " + std::string(kJointNames[j]) + "]";
    if (!std::isfinite(l.lower(j)) || !std::isfinite(l.upper(j)) || !(l.lower(j) < l.upper(j))) {
      Fail("limits.position" + at, FormatNumber(l.lower(j)) + " .. " + FormatNumber(l.upper(j)),
           "finite lower < upper [rad]");
    }
    if (!(l.upper(j) - l.lower(j) > 2.0 * c.wall_margin_rad)) {
      Fail("safety.wall_margin_rad", FormatNumber(c.wall_margin_rad),
           "less than half the range of " + std::string(kJointNames[j]) + " (" +
               FormatNumber(l.upper(j) - l.lower(j)) + " rad)");
    }
    CheckPositive("limits.velocity" + at, l.velocity(j), "a velocity limit > 0 rad/s");
    CheckPositive("limits.torque" + at, l.torque(j), "a torque limit > 0 N m");
    if (!std::isfinite(l.inertia(j)) || l.inertia(j) < 0.0) {
      Fail("limits.inertia" + at, FormatNumber(l.inertia(j)),
           "an inertia >= 0 kg m^2 (0 = unknown)");
    }
  }
}

namespace {
/// A spring-damper acting one cycle late on inertia I: unstable once (D T + K T^2) / I >= 1.
void CheckStability(const SafetyConfig& c, const SafetyLimits& l, double t) {
  for (int j = 0; j < kJoints; ++j) {
    const double inertia = l.inertia(j);
    if (!(inertia > 0.0)) continue;
    const std::string at = "[" + std::to_string(j) + " " + std::string(kJointNames[j]) + "]";
    const std::string why =
        " (unstable: D T / I >= 1 with the one-cycle delay, T = " + FormatNumber(t) +
        " s, I = " + FormatNumber(inertia) + " kg m^2)";
    if (c.hold_damping_nm_s_per_rad(j) * t / inertia >= 1.0) {
      Fail("safety.hold_damping_nm_s_per_rad" + at, FormatNumber(c.hold_damping_nm_s_per_rad(j)),
           "less than " + FormatNumber(inertia / t) + " N m s/rad" + why);
    }
    const double wall =
        (c.wall_damping_nm_s_per_rad(j) * t + c.wall_stiffness_nm_per_rad(j) * t * t) / inertia;
    if (wall >= 1.0) {
      Fail("safety.wall_stiffness_nm_per_rad" + at,
           FormatNumber(c.wall_stiffness_nm_per_rad(j)) + " with wall_damping_nm_s_per_rad " +
               FormatNumber(c.wall_damping_nm_s_per_rad(j)),
           "(D T + K T^2) / I < 1 (it is " + FormatNumber(wall) + ", T = " + FormatNumber(t) +
               " s, I = " + FormatNumber(inertia) + " kg m^2)");
    }
  }
}
}  // namespace

SafetyConfig LoadSafetyConfig(const std::filesystem::path& file, std::string_view section) {
  const support::YamlReader r = support::YamlReader::FromFile(file);
  SafetyConfig c;
  const std::string sec(section);
  const YAML::Node node = r.TopLevel(sec);
  if (node.IsNull()) return c;
  using Node = const YAML::Node&;
  using Key = const std::string&;
  const auto number = [&](double& out) { return r.NumberInto(out); };
  const auto count = [&](int& out) { return r.IntegerInto(out, 0, 1'000'000); };
  // One number for every joint, or a list of nine (SC1 .. WR3).
  const auto joints = [&](JointVector& out) {
    return [&](Node n, Key k) {
      if (n.IsScalar()) {
        out.setConstant(r.Number(n, k));
        return;
      }
      if (!n.IsSequence() || n.size() != kJoints) {
        r.Fail(n, k,
               "expected a number or a list of 9 numbers (SC1 SC2 SH1 SH2 EL1 EL2 WR1 WR2 WR3), "
               "got " +
                   (n.IsSequence() ? std::to_string(n.size()) + " entries" : "a mapping"));
      }
      const std::vector<double> v = r.Numbers(n, k, kJoints);
      for (int j = 0; j < kJoints; ++j) out(j) = v[static_cast<std::size_t>(j)];
    };
  };
  r.Section(node, sec,
            {{"wall_margin_rad", number(c.wall_margin_rad)},
             {"wall_stiffness_nm_per_rad", joints(c.wall_stiffness_nm_per_rad)},
             {"wall_damping_nm_s_per_rad", joints(c.wall_damping_nm_s_per_rad)},
             {"hold_damping_nm_s_per_rad", joints(c.hold_damping_nm_s_per_rad)},
             {"position_limit_tolerance_rad", number(c.position_limit_tolerance_rad)},
             {"velocity_limit_rad_s", number(c.velocity_limit_rad_s)},
             {"torque_limit_nm", joints(c.torque_limit_nm)},
             {"torque_rate_limit_nm_per_s", number(c.torque_rate_limit_nm_per_s)},
             {"max_missed_cycles", count(c.max_missed_cycles)},
             {"stuck_cycles", count(c.stuck_cycles)},
             {"force_range_n", number(c.force_range_n)},
             {"torque_range_nm", number(c.torque_range_nm)},
             {"hold_velocity_cycles", count(c.hold_velocity_cycles)},
             {"quick_stop_cycles", count(c.quick_stop_cycles)}});
  try {
    ValidateSafetyConfig(c);
  } catch (const SafetyConfigError& e) {
    throw SafetyConfigError(r.source() + ": " + e.what());
  }
  return c;
}

SafetySupervisor::Fixed SafetySupervisor::MakeFixed(const SafetyConfig& config,
                                                    const SafetyLimits& limits, double period_s) {
  ValidateSafetyConfig(config);
  ValidateSafetyLimits(limits, config);
  if (!std::isfinite(period_s) || !(period_s > 0.0)) {
    Fail("cycle period", FormatNumber(period_s), "a period > 0 s");
  }
  CheckStability(config, limits, period_s);
  Fixed f;
  f.config = config;
  f.limits = limits;
  f.period_s = period_s;
  f.torque_limit = limits.torque;
  for (int j = 0; j < kJoints; ++j) {
    if (config.torque_limit_nm(j) > 0.0) {
      f.torque_limit(j) = std::min(f.torque_limit(j), config.torque_limit_nm(j));
    }
  }
  f.velocity_limit = limits.velocity.cwiseMin(config.velocity_limit_rad_s);
  f.wall_lo = limits.lower.array() + config.wall_margin_rad;
  f.wall_hi = limits.upper.array() - config.wall_margin_rad;
  f.rate_step = config.torque_rate_limit_nm_per_s * period_s;
  return f;
}

}  // namespace exo::controller
