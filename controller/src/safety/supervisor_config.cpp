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

// The physical ranges of the keys (docs/safety.md 3.6, column "range"), and why.
// Walls: a margin below 5 mm-rad leaves the wall no room to stop a joint before the hard stop at
// the speed limit; above 0.5 rad (29 deg) the walls take most of a joint's range.
constexpr double kMinWallMargin = 0.005;
constexpr double kMaxWallMargin = 0.5;
// Spring and damping of the walls and the hold: bounded again by the stability check against
// each joint's inertia; these bounds only refuse what no joint of an arm exoskeleton carries.
constexpr double kMaxStiffness = 2000.0;    // N m/rad
constexpr double kMaxDamping = 100.0;       // N m s/rad
constexpr double kMaxLimitTolerance = 0.2;  // rad past the URDF limit before the fault
// The paper's fastest joint peaks at 9.45 rad/s; 20 rad/s is beyond any arm motion.
constexpr double kMaxVelocity = 20.0;
constexpr double kMaxTorqueLimit = 200.0;    // N m: beyond the largest drive's 30 N m
constexpr double kMinTorqueRate = 1.0;       // N m/s: below it no joint follows a person
constexpr double kMaxTorqueRate = 10'000.0;  // N m/s: 30 N m in 3 ms, a step
constexpr int kMaxMissedCycles = 20;         // 0.25 s of a held value at 80 Hz
constexpr int kMaxCycles = 1'000'000;        // any other count of cycles
constexpr double kMaxForceRange = 2000.0;    // N: the largest six-axis cuff sensors
constexpr double kMaxTorqueRange = 200.0;    // N m

/// The checks, with the file's reader for the line (null: a configuration built in code).
class SafetyChecker {
 public:
  explicit SafetyChecker(const support::YamlReader* file) : file_(file) {}

  [[noreturn]] void Fail(const std::string& key, const std::string& value,
                         std::string_view what) const {
    if (file_ != nullptr)
      file_->Fail(file_->Find(key), key, value + ": expected " + std::string(what));
    exo::controller::Fail(key, value, what);
  }
  void Number(const std::string& key, double v, double lo, double hi, bool open_lo,
              std::string_view unit) const {
    const bool ok = std::isfinite(v) && (open_lo ? v > lo : v >= lo) && v <= hi;
    if (!ok) {
      Fail(key, FormatNumber(v),
           std::string("a value in ") + (open_lo ? "(" : "[") + FormatNumber(lo) + ", " +
               FormatNumber(hi) + "] " + std::string(unit));
    }
  }
  void Joints(const std::string& key, const JointVector& v, double hi,
              std::string_view unit) const {
    for (int j = 0; j < kJoints; ++j) {
      Number(key + "[" + std::to_string(j) + " " + std::string(kJointNames[j]) + "]", v(j), 0.0, hi,
             false, unit);
    }
  }
  void Count(const std::string& key, int v, int min, int max, std::string_view what) const {
    if (v < min || v > max) {
      Fail(key, std::to_string(v),
           std::string(what) + " in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
    }
  }

 private:
  const support::YamlReader* file_;
};

void Validate(const SafetyConfig& c, const support::YamlReader* file) {
  const SafetyChecker k(file);
  const std::string p = "safety.";
  k.Number(p + "wall_margin_rad", c.wall_margin_rad, kMinWallMargin, kMaxWallMargin, false, "rad");
  k.Joints(p + "wall_stiffness_nm_per_rad", c.wall_stiffness_nm_per_rad, kMaxStiffness, "N m/rad");
  k.Joints(p + "wall_damping_nm_s_per_rad", c.wall_damping_nm_s_per_rad, kMaxDamping, "N m s/rad");
  k.Joints(p + "hold_damping_nm_s_per_rad", c.hold_damping_nm_s_per_rad, kMaxDamping, "N m s/rad");
  k.Number(p + "position_limit_tolerance_rad", c.position_limit_tolerance_rad, 0.0,
           kMaxLimitTolerance, false, "rad");
  k.Number(p + "velocity_limit_rad_s", c.velocity_limit_rad_s, 0.0, kMaxVelocity, true, "rad/s");
  k.Joints(p + "torque_limit_nm", c.torque_limit_nm, kMaxTorqueLimit,
           "N m (0 = the drive's and URDF's)");
  k.Number(p + "torque_rate_limit_nm_per_s", c.torque_rate_limit_nm_per_s, kMinTorqueRate,
           kMaxTorqueRate, false, "N m/s");
  k.Count(p + "max_missed_cycles", c.max_missed_cycles, 0, kMaxMissedCycles, "a number of cycles");
  k.Count(p + "stuck_cycles", c.stuck_cycles, 0, kMaxCycles, "a number of cycles (0 = off)");
  k.Number(p + "force_range_n", c.force_range_n, 0.0, kMaxForceRange, true, "N");
  k.Number(p + "torque_range_nm", c.torque_range_nm, 0.0, kMaxTorqueRange, true, "N m");
  k.Count(p + "hold_velocity_cycles", c.hold_velocity_cycles, 1, kMaxCycles, "a number of cycles");
  k.Count(p + "quick_stop_cycles", c.quick_stop_cycles, 1, kMaxCycles, "a number of cycles");
}

}  // namespace

void ValidateSafetyConfig(const SafetyConfig& c) { Validate(c, nullptr); }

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
  Validate(c, &r);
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
