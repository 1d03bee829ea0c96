// The supervisor's real-time logic (the configuration is in supervisor_config.cpp).
#include "exo/controller/safety/supervisor.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

namespace exo::controller {
namespace {

/// The same bits on every axis (as memcmp: +0.0 and -0.0 differ; the callers pass finite ones).
bool BitIdentical(const Wrench& a, const Wrench& b) noexcept {
  for (int i = 0; i < 6; ++i) {
    if (std::bit_cast<std::uint64_t>(a(i)) != std::bit_cast<std::uint64_t>(b(i))) return false;
  }
  return true;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// SafetySupervisor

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
