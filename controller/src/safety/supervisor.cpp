#include "exo/controller/safety/supervisor.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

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

/// The same bits on every axis (as memcmp: +0.0 and -0.0 differ; the callers pass finite ones).
bool BitIdentical(const Wrench& a, const Wrench& b) noexcept {
  for (int i = 0; i < 6; ++i) {
    if (std::bit_cast<std::uint64_t>(a(i)) != std::bit_cast<std::uint64_t>(b(i))) return false;
  }
  return true;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Names

std::string_view ToString(SupervisorState s) noexcept {
  switch (s) {
    case SupervisorState::kRunning: return "running";
    case SupervisorState::kHold: return "hold";
    case SupervisorState::kQuickStop: return "quick stop";
    case SupervisorState::kDisabled: return "disabled";
  }
  return "?";
}

std::string_view ToString(DriveCommand c) noexcept {
  switch (c) {
    case DriveCommand::kEnable: return "enable";
    case DriveCommand::kQuickStop: return "quick stop";
    case DriveCommand::kDisableVoltage: return "disable voltage";
  }
  return "?";
}

std::uint16_t Controlword(DriveCommand c) noexcept {
  switch (c) {
    case DriveCommand::kEnable: return 0x000F;
    case DriveCommand::kQuickStop: return 0x0002;
    case DriveCommand::kDisableVoltage: return 0x0000;
  }
  return 0x0000;
}

std::string_view ToString(FaultKind k) noexcept {
  switch (k) {
    case FaultKind::kNone: return "none";
    case FaultKind::kSensorTimeout: return "sensor timeout";
    case FaultKind::kSensorNonFinite: return "sensor non-finite";
    case FaultKind::kSensorRange: return "sensor range";
    case FaultKind::kSensorStuck: return "sensor stuck";
    case FaultKind::kVelocityLimit: return "velocity limit";
    case FaultKind::kPositionLimit: return "position limit";
    case FaultKind::kCommandNonFinite: return "command non-finite";
    case FaultKind::kDriveTimeout: return "drive timeout";
    case FaultKind::kDriveFault: return "drive fault";
    case FaultKind::kDriveNotEnabled: return "drive not enabled";
    case FaultKind::kEmergency: return "emergency";
    case FaultKind::kHeartbeatLost: return "heartbeat lost";
    case FaultKind::kBusOff: return "bus off";
    case FaultKind::kJointNonFinite: return "joint non-finite";
    case FaultKind::kGravityNonFinite: return "gravity non-finite";
    case FaultKind::kHoldVelocity: return "hold velocity";
    case FaultKind::kShutdownRequest: return "shutdown request";
    case FaultKind::kQuickStopTimeout: return "quick stop timeout";
    case FaultKind::kBusErrorPassive: return "bus error passive";
    case FaultKind::kMissedFrame: return "missed frame";
  }
  return "?";
}

SupervisorState SafeState(FaultKind k) noexcept {
  switch (k) {
    case FaultKind::kSensorTimeout:
    case FaultKind::kSensorNonFinite:
    case FaultKind::kSensorRange:
    case FaultKind::kSensorStuck:
    case FaultKind::kVelocityLimit:
    case FaultKind::kPositionLimit:
    case FaultKind::kCommandNonFinite: return SupervisorState::kHold;
    case FaultKind::kDriveTimeout:
    case FaultKind::kDriveFault:
    case FaultKind::kDriveNotEnabled:
    case FaultKind::kEmergency:
    case FaultKind::kHeartbeatLost:
    case FaultKind::kBusOff:
    case FaultKind::kJointNonFinite:
    case FaultKind::kGravityNonFinite:
    case FaultKind::kHoldVelocity:
    case FaultKind::kShutdownRequest: return SupervisorState::kQuickStop;
    case FaultKind::kQuickStopTimeout: return SupervisorState::kDisabled;
    case FaultKind::kNone:
    case FaultKind::kBusErrorPassive:
    case FaultKind::kMissedFrame: return SupervisorState::kRunning;
  }
  return SupervisorState::kQuickStop;
}

std::string_view ToString(FaultSource s) noexcept {
  switch (s) {
    case FaultSource::kNone: return "none";
    case FaultSource::kJoint: return "joint";
    case FaultSource::kSensor: return "sensor";
    case FaultSource::kNode: return "node";
    case FaultSource::kBus: return "bus";
  }
  return "?";
}

// ---------------------------------------------------------------------------------------------
// Configuration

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
  if (!r.root().IsMap()) r.Fail(r.root(), "(file)", "expected a mapping");
  const std::string sec(section);
  const YAML::Node node = r.root()[sec];
  if (!node || node.IsNull()) return c;
  using Node = const YAML::Node&;
  using Key = const std::string&;
  const auto number = [&](double& out) { return [&](Node n, Key k) { out = r.Number(n, k); }; };
  const auto count = [&](int& out) {
    return [&](Node n, Key k) { out = static_cast<int>(r.Integer(n, k, 0, 1'000'000)); };
  };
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

// ---------------------------------------------------------------------------------------------
// SafetySupervisor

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

SafetySupervisor::SafetySupervisor(const SafetyConfig& config, const SafetyLimits& limits,
                                   double period_s)
    : fixed_(MakeFixed(config, limits, period_s)) {}

void SafetySupervisor::Reset(const JointVector& tau_now) noexcept {
  now_.state = SupervisorState::kRunning;
  now_.cause = FaultKind::kNone;
  now_.shutdown_requested = false;
  now_.quick_stop_elapsed = 0;
  now_.hold_velocity_elapsed = 0;
  for (int j = 0; j < kJoints; ++j) now_.tau_prev(j) = std::isfinite(tau_now(j)) ? tau_now(j) : 0.0;
  now_.drive_misses.fill(0);
  now_.velocity_misses.fill(0);
  now_.sensor_misses.fill(0);
  now_.identical.fill(0);
  now_.since_change.fill(0);
  now_.have_reading.fill(false);
  for (auto& row : now_.was_active) row.fill(false);
}

void SafetySupervisor::Raise(FaultKind kind, FaultSource source, int index, int axis,
                             double value) noexcept {
  FaultRecord r;
  r.cycle = now_.cycle;
  r.kind = kind;
  r.source = source;
  r.index = static_cast<std::uint16_t>(index);
  r.axis = static_cast<std::uint8_t>(axis);
  r.value = value;
  log_.Push(r);
  ++now_.faults_this_cycle;
  const SupervisorState s = SafeState(kind);
  if (s > now_.requested) {
    now_.requested = s;
    now_.requested_cause = kind;
  }
}

void SafetySupervisor::Condition(bool active, FaultKind kind, FaultSource source, int index,
                                 int axis, double value) noexcept {
  if (!active) return;
  const int k = static_cast<int>(kind);
  // Sensors share kinds with joints (missed frame): their edge slots lie above the joints'.
  const int slot = source == FaultSource::kSensor ? index + kJoints : index;
  const int i = std::clamp(slot, 0, kMaxIndex - 1);
  now_.active[k][i] = true;
  if (!now_.was_active[k][i]) {
    // Logged on the rising edge only; the state request stands every cycle it is active.
    Raise(kind, source, index, axis, value);
  } else {
    const SupervisorState s = SafeState(kind);
    if (s > now_.requested) {
      now_.requested = s;
      now_.requested_cause = kind;
    }
  }
}

void SafetySupervisor::Detect(const SafetyInput& in) noexcept {
  const int n = fixed_.config.max_missed_cycles;
  // Buses.
  for (std::size_t b = 0; b < in.buses.size() && b < kMaxIndex; ++b) {
    const BusCondition bs = in.buses[b];
    const int bi = static_cast<int>(b);
    Condition(bs == BusCondition::kBusOff, FaultKind::kBusOff, FaultSource::kBus, bi, 0,
              static_cast<double>(bs));
    Condition(bs == BusCondition::kErrorPassive || bs == BusCondition::kErrorWarning,
              FaultKind::kBusErrorPassive, FaultSource::kBus, bi, 0, static_cast<double>(bs));
  }
  // EMCY: every frame with a non-zero code is logged and trips.
  for (const EmcyEvent& e : in.emcy) {
    if (e.code == 0) {
      ++stats_.emcy_ignored;
    } else {
      Raise(FaultKind::kEmergency, FaultSource::kNode, e.node, 0, static_cast<double>(e.code));
    }
  }
  // Drives.
  const bool armed =
      now_.state == SupervisorState::kRunning || now_.state == SupervisorState::kHold;
  for (int j = 0; j < kJoints; ++j) {
    const DriveFeedback& d = in.drives[j];
    if (d.tpdo1_fresh) {
      now_.drive_misses[j] = 0;
    } else {
      ++now_.drive_misses[j];
      ++stats_.drive_missed[j];
    }
    if (in.supervise_drive_velocity) {
      now_.velocity_misses[j] = d.tpdo2_fresh ? 0 : now_.velocity_misses[j] + 1;
    } else {
      now_.velocity_misses[j] = 0;
    }
    const int misses = std::max(now_.drive_misses[j], now_.velocity_misses[j]);
    Condition(misses > n, FaultKind::kDriveTimeout, FaultSource::kJoint, j, 0, misses);
    Condition(misses > 0 && misses <= n, FaultKind::kMissedFrame, FaultSource::kJoint, j, 0,
              misses);
    const bool fault_bit = (d.statusword & 0x0008U) != 0;
    Condition(fault_bit, FaultKind::kDriveFault, FaultSource::kJoint, j, 0, d.statusword);
    Condition(armed && !fault_bit && (d.statusword & 0x006FU) != 0x0027U,
              FaultKind::kDriveNotEnabled, FaultSource::kJoint, j, 0, d.statusword);
    Condition(d.heartbeat_lost, FaultKind::kHeartbeatLost, FaultSource::kJoint, j, 0, 0.0);
    // Joint state.
    const bool finite = std::isfinite(in.q(j)) && std::isfinite(in.qd(j));
    Condition(!finite, FaultKind::kJointNonFinite, FaultSource::kJoint, j, 0,
              std::isfinite(in.q(j)) ? in.qd(j) : in.q(j));
    if (finite) {
      Condition(std::abs(in.qd(j)) > fixed_.velocity_limit(j), FaultKind::kVelocityLimit,
                FaultSource::kJoint, j, 0, in.qd(j));
      const double tol = fixed_.config.position_limit_tolerance_rad;
      Condition(in.q(j) < fixed_.limits.lower(j) - tol || in.q(j) > fixed_.limits.upper(j) + tol,
                FaultKind::kPositionLimit, FaultSource::kJoint, j, 0, in.q(j));
    }
    Condition(!std::isfinite(in.tau_cmd(j)), FaultKind::kCommandNonFinite, FaultSource::kJoint, j,
              0, in.tau_cmd(j));
  }
  // Sensors.
  std::array<bool, kCuffs> fresh_ok{};
  for (int s = 0; s < kCuffs; ++s) {
    const SensorSample& ss = in.sensors[s];
    if (ss.fresh) {
      now_.sensor_misses[s] = 0;
    } else {
      ++now_.sensor_misses[s];
      ++stats_.sensor_missed[s];
    }
    Condition(now_.sensor_misses[s] > n, FaultKind::kSensorTimeout, FaultSource::kSensor, s, 0,
              now_.sensor_misses[s]);
    Condition(now_.sensor_misses[s] > 0 && now_.sensor_misses[s] <= n, FaultKind::kMissedFrame,
              FaultSource::kSensor, s, 0, now_.sensor_misses[s]);
    ++now_.since_change[s];
    if (!ss.fresh) continue;
    int bad_axis = -1;
    int range_axis = -1;
    for (int a = 0; a < 6; ++a) {
      const double v = ss.wrench(a);
      if (!std::isfinite(v)) {
        if (bad_axis < 0) bad_axis = a;
        continue;
      }
      const double range = a < 3 ? fixed_.config.force_range_n : fixed_.config.torque_range_nm;
      if (range_axis < 0 && (std::abs(v) >= range || (ss.overload_mask & (1U << a)) != 0)) {
        range_axis = a;
      }
    }
    Condition(bad_axis >= 0, FaultKind::kSensorNonFinite, FaultSource::kSensor, s,
              std::max(bad_axis, 0), bad_axis >= 0 ? ss.wrench(bad_axis) : 0.0);
    Condition(range_axis >= 0, FaultKind::kSensorRange, FaultSource::kSensor, s,
              std::max(range_axis, 0), range_axis >= 0 ? ss.wrench(range_axis) : 0.0);
    if (bad_axis >= 0) continue;
    fresh_ok[s] = true;
    if (now_.have_reading[s] && BitIdentical(ss.wrench, now_.last_reading[s])) {
      ++now_.identical[s];
    } else {
      now_.identical[s] = 0;
      now_.since_change[s] = 0;
    }
    now_.last_reading[s] = ss.wrench;
    now_.have_reading[s] = true;
  }
  if (fixed_.config.stuck_cycles > 0) {
    const int k = fixed_.config.stuck_cycles;
    for (int s = 0; s < kCuffs; ++s) {
      bool other_changed = false;
      for (int o = 0; o < kCuffs; ++o) {
        if (o != s && now_.have_reading[o] && now_.since_change[o] < k) other_changed = true;
      }
      Condition(fresh_ok[s] && now_.identical[s] >= k && other_changed, FaultKind::kSensorStuck,
                FaultSource::kSensor, s, 0, now_.identical[s]);
    }
  }
  // Hold needs the law's gravity term: if it is not finite there is nothing safe to hold with.
  if (now_.requested >= SupervisorState::kHold || now_.state == SupervisorState::kHold) {
    for (int j = 0; j < kJoints; ++j) {
      Condition(!std::isfinite(in.tau_gravity(j)), FaultKind::kGravityNonFinite,
                FaultSource::kJoint, j, 0, in.tau_gravity(j));
    }
  }
}

SupervisorState SafetySupervisor::Step(const SafetyInput& in, SafetyOutput& out) noexcept {
  ++now_.cycle;
  ++stats_.cycles;
  now_.faults_this_cycle = 0;
  now_.requested = SupervisorState::kRunning;
  now_.requested_cause = FaultKind::kNone;
  for (auto& row : now_.active) row.fill(false);

  Detect(in);
  if (now_.shutdown_requested) {
    now_.shutdown_requested = false;
    Raise(FaultKind::kShutdownRequest, FaultSource::kNone, 0, 0, 0.0);
  }
  now_.was_active = now_.active;

  // Latch: the state only rises until Reset().
  const SupervisorState before = now_.state;
  if (now_.requested > now_.state) {
    now_.state = now_.requested;
    now_.cause = now_.requested_cause;
  }
  if (now_.state == SupervisorState::kHold) {
    if (before != SupervisorState::kHold) now_.hold_velocity_elapsed = 0;
    bool fast = false;
    for (int j = 0; j < kJoints; ++j) {
      if (std::abs(in.qd(j)) > fixed_.velocity_limit(j)) fast = true;
    }
    now_.hold_velocity_elapsed = fast ? now_.hold_velocity_elapsed + 1 : 0;
    if (now_.hold_velocity_elapsed >= fixed_.config.hold_velocity_cycles) {
      Raise(FaultKind::kHoldVelocity, FaultSource::kNone, 0, 0, now_.hold_velocity_elapsed);
      now_.state = SupervisorState::kQuickStop;
      now_.cause = FaultKind::kHoldVelocity;
    }
  }
  if (now_.state == SupervisorState::kQuickStop) {
    if (before != SupervisorState::kQuickStop) {
      now_.quick_stop_elapsed = 0;
    } else if (++now_.quick_stop_elapsed >= fixed_.config.quick_stop_cycles) {
      Raise(FaultKind::kQuickStopTimeout, FaultSource::kNone, 0, 0, now_.quick_stop_elapsed);
      now_.state = SupervisorState::kDisabled;
      now_.cause = FaultKind::kQuickStopTimeout;
    }
  }

  ComputeTorque(in, out);
  out.state = now_.state;
  out.cause = now_.cause;
  out.faults_logged = now_.faults_this_cycle;
  return now_.state;
}

void SafetySupervisor::ComputeTorque(const SafetyInput& in, SafetyOutput& out) noexcept {
  DriveCommand command = DriveCommand::kEnable;
  if (now_.state == SupervisorState::kQuickStop) command = DriveCommand::kQuickStop;
  if (now_.state == SupervisorState::kDisabled) command = DriveCommand::kDisableVoltage;
  out.drive_command.fill(command);

  if (now_.state == SupervisorState::kQuickStop || now_.state == SupervisorState::kDisabled) {
    // The drives brake (quick stop) or are off: torque zero at once, not rate-limited.
    out.tau.setZero();
    now_.tau_prev.setZero();
    return;
  }
  const bool hold = now_.state == SupervisorState::kHold;
  for (int j = 0; j < kJoints; ++j) {
    const double q = in.q(j);
    const double qd = in.qd(j);
    double tau =
        hold ? in.tau_gravity(j) - fixed_.config.hold_damping_nm_s_per_rad(j) * qd : in.tau_cmd(j);
    if (!std::isfinite(tau)) tau = hold ? 0.0 : in.tau_gravity(j);
    if (!std::isfinite(tau)) tau = 0.0;
    // Virtual walls: a spring from the wall position and a damper, both only inside the wall
    // zone. The damper acts both ways: damping only inward lets the spring, delayed by one
    // cycle, pump energy into a bouncing joint (docs/safety.md, 3.2).
    if (std::isfinite(q) && std::isfinite(qd)) {
      double wall = 0.0;
      if (q > fixed_.wall_hi(j)) {
        wall = -fixed_.config.wall_stiffness_nm_per_rad(j) * (q - fixed_.wall_hi(j)) -
               fixed_.config.wall_damping_nm_s_per_rad(j) * qd;
      } else if (q < fixed_.wall_lo(j)) {
        wall = -fixed_.config.wall_stiffness_nm_per_rad(j) * (q - fixed_.wall_lo(j)) -
               fixed_.config.wall_damping_nm_s_per_rad(j) * qd;
      }
      if (wall != 0.0) ++stats_.wall_active;
      tau += wall;
    }
    const double limited = std::clamp(tau, -fixed_.torque_limit(j), fixed_.torque_limit(j));
    if (limited != tau) ++stats_.torque_clamped;
    const double lo = now_.tau_prev(j) - fixed_.rate_step;
    const double hi = now_.tau_prev(j) + fixed_.rate_step;
    double rated = std::clamp(limited, lo, hi);
    if (rated != limited) ++stats_.rate_limited;
    if (!std::isfinite(rated)) {
      ++stats_.non_finite_out;
      rated = 0.0;
    }
    out.tau(j) = rated;
    now_.tau_prev(j) = rated;
  }
}

}  // namespace exo::controller
