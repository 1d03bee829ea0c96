#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "exo/sim/devices/fault_injection.hpp"

namespace exo::sim::devices {
namespace {

struct KindName {
  FaultKind kind;
  std::string_view name;
};

constexpr std::array<KindName, 21> kKinds{{
    {FaultKind::kDriveEmcy, "emcy"},
    {FaultKind::kDriveSilent, "drive_silent"},
    {FaultKind::kDriveNoTpdo, "no_tpdo"},
    {FaultKind::kDriveNoHeartbeat, "no_heartbeat"},
    {FaultKind::kSensorSilent, "sensor_silent"},
    {FaultKind::kSensorStuck, "sensor_stuck"},
    {FaultKind::kSensorSaturated, "sensor_saturated"},
    {FaultKind::kSensorGarbage, "sensor_garbage"},
    {FaultKind::kBusWarning, "bus_warning"},
    {FaultKind::kBusPassive, "bus_passive"},
    {FaultKind::kBusOff, "bus_off"},
    {FaultKind::kRpdoLoss, "rpdo_loss"},
    {FaultKind::kTpdoDelay, "tpdo_delay"},
    {FaultKind::kTpdoDuplicate, "tpdo_duplicate"},
    {FaultKind::kTpdoLength, "tpdo_length"},
    {FaultKind::kDriveReboot, "drive_reboot"},
    {FaultKind::kHardStop, "hard_stop"},
    {FaultKind::kJerk, "jerk"},
    {FaultKind::kSensorDrift, "sensor_drift"},
    {FaultKind::kSensorSwap, "sensor_swap"},
    {FaultKind::kSyncLoss, "sync_loss"},
}};

std::string KindList() {
  std::string s;
  for (const KindName& k : kKinds) s += (s.empty() ? "" : ", ") + std::string(k.name);
  return s;
}

[[noreturn]] void Bad(std::string_view text, const std::string& what) {
  throw std::invalid_argument("fault '" + std::string(text) + "': " + what + " (syntax " +
                              std::string(kFaultSyntax) + ")");
}

double Seconds(std::string_view text, std::string_view part, const char* what) {
  const std::string s(part);
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (s.empty() || used != s.size() || !std::isfinite(v) || v < 0.0 || v > 1e6) {
    Bad(text, std::string(what) + ": expected seconds in [0, 1e6], got '" + s + "'");
  }
  return v;
}

/// A number in [lo, hi] (and not 0 when `nonzero`), the whole of `c`.
double Number(std::string_view text, const std::string& c, double lo, double hi, bool nonzero,
              const std::string& what) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(c, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (c.empty() || used != c.size() || !std::isfinite(v) || v < lo || v > hi ||
      (nonzero && v == 0.0)) {
    Bad(text, "CODE: expected " + what + ", got '" + c + "'");
  }
  return v;
}

/// An integer in [lo, hi], the whole of `c`.
int Integer(std::string_view text, const std::string& c, int lo, int hi, const std::string& what) {
  std::size_t used = 0;
  long v = 0;
  try {
    v = std::stol(c, &used, 10);
  } catch (const std::exception&) {
    used = 0;
  }
  if (c.empty() || used != c.size() || v < lo || v > hi) {
    Bad(text, "CODE: expected " + what + ", got '" + c + "'");
  }
  return static_cast<int>(v);
}

/// The =CODE of `kind` (`has_code`: the spelling had '='), into `f`.
void ParseCode(std::string_view text, FaultSpec& f, bool has_code, const std::string& c) {
  const std::string name(ToString(f.kind));
  const auto required = [&](const char* what) {
    if (!has_code) Bad(text, name + " needs =CODE: " + what);
  };
  switch (f.kind) {
    case FaultKind::kDriveEmcy: {
      if (!has_code) return;
      std::size_t used = 0;
      unsigned long v = 0;
      try {
        v = std::stoul(c, &used, 0);
      } catch (const std::exception&) {
        used = 0;
      }
      if (c.empty() || used != c.size() || v > 0xFFFF || v == 0) {
        Bad(text, "CODE: expected an EMCY error code 0x0001..0xFFFF, got '" + c + "'");
      }
      f.code = static_cast<std::uint16_t>(v);
      return;
    }
    case FaultKind::kTpdoDelay:
      f.value = has_code ? Integer(text, c, 1, DriveOutputGate::kMaxDelayCycles,
                                   "a delay of 1.." +
                                       std::to_string(DriveOutputGate::kMaxDelayCycles) + " SYNCs")
                         : 1.0;
      return;
    case FaultKind::kTpdoLength:
      required("the DLC 0..8 the TPDOs go out with");
      f.value = Integer(text, c, 0, 8, "a DLC 0..8");
      return;
    case FaultKind::kHardStop:
      required("the torque on the joint [N m], + towards its upper limit");
      f.value = Number(text, c, -200.0, 200.0, true, "a torque [N m] in [-200, 200], not 0");
      return;
    case FaultKind::kJerk:
      required("the person's torque pulse [N m]");
      f.value = Number(text, c, -100.0, 100.0, true, "a torque [N m] in [-100, 100], not 0");
      return;
    case FaultKind::kSensorDrift:
      required("the drift rate of the force bias [N/s]");
      f.value = Number(text, c, -1000.0, 1000.0, true, "a rate [N/s] in [-1000, 1000], not 0");
      return;
    case FaultKind::kSensorSwap:
      required("the other sensor's name (e.g. sensor_swap=UA:FA@2)");
      if (c.empty()) Bad(text, "CODE: expected the other sensor's name, got ''");
      f.other = c;
      return;
    default:
      if (has_code) {
        Bad(text,
            "only emcy, tpdo_delay, tpdo_length, hard_stop, jerk, sensor_drift and "
            "sensor_swap take =CODE");
      }
      return;
  }
}

}  // namespace

std::string_view ToString(FaultKind kind) noexcept {
  for (const KindName& k : kKinds) {
    if (k.kind == kind) return k.name;
  }
  return "unknown";
}

FaultTargetKind TargetKindOf(FaultKind kind) noexcept {
  switch (kind) {
    case FaultKind::kDriveEmcy:
    case FaultKind::kDriveSilent:
    case FaultKind::kDriveNoTpdo:
    case FaultKind::kDriveNoHeartbeat:
    case FaultKind::kRpdoLoss:
    case FaultKind::kTpdoDelay:
    case FaultKind::kTpdoDuplicate:
    case FaultKind::kTpdoLength:
    case FaultKind::kDriveReboot:
    case FaultKind::kHardStop:
    case FaultKind::kJerk: return FaultTargetKind::kDrive;
    case FaultKind::kSensorSilent:
    case FaultKind::kSensorStuck:
    case FaultKind::kSensorSaturated:
    case FaultKind::kSensorGarbage:
    case FaultKind::kSensorDrift:
    case FaultKind::kSensorSwap: return FaultTargetKind::kSensor;
    case FaultKind::kBusWarning:
    case FaultKind::kBusPassive:
    case FaultKind::kBusOff:
    case FaultKind::kSyncLoss: return FaultTargetKind::kBus;
  }
  return FaultTargetKind::kBus;
}

FaultSpec ParseFaultSpec(std::string_view text) {
  FaultSpec f;
  f.text = std::string(text);
  const std::size_t colon = text.find(':');
  const std::size_t at = text.find('@');
  if (colon == std::string_view::npos || at == std::string_view::npos || at < colon) {
    Bad(text, "expected KIND:TARGET@START");
  }
  std::string_view kind = text.substr(0, colon);
  std::string_view code;
  if (const std::size_t eq = kind.find('='); eq != std::string_view::npos) {
    code = kind.substr(eq + 1);
    kind = kind.substr(0, eq);
  }
  const auto* k =
      std::find_if(kKinds.begin(), kKinds.end(), [&](const KindName& n) { return n.name == kind; });
  if (k == kKinds.end()) {
    Bad(text, "unknown kind '" + std::string(kind) + "' (expected one of: " + KindList() + ")");
  }
  f.kind = k->kind;
  ParseCode(text, f, text.substr(0, colon).find('=') != std::string_view::npos, std::string(code));
  f.target = std::string(text.substr(colon + 1, at - colon - 1));
  if (f.target.empty()) Bad(text, "empty TARGET");
  const std::string_view when = text.substr(at + 1);
  const std::size_t plus = when.find('+');
  f.start_s = Seconds(text, when.substr(0, plus), "START");
  if (plus != std::string_view::npos) {
    f.duration_s = Seconds(text, when.substr(plus + 1), "DURATION");
    if (f.duration_s <= 0.0) Bad(text, "DURATION: expected seconds > 0");
    if (f.kind == FaultKind::kDriveReboot) {
      Bad(text, "drive_reboot is an event: no DURATION (the drive boots once, at START)");
    }
  }
  if (f.kind == FaultKind::kJerk && f.duration_s < 0.0) f.duration_s = kJerkDefaultDurationS;
  if (f.kind == FaultKind::kSensorSwap && f.other == f.target) {
    Bad(text, "sensor_swap: expected another sensor than the target, got '" + f.other + "' twice");
  }
  return f;
}

FaultWindow WindowOf(const FaultSpec& spec, double period_s) noexcept {
  FaultWindow w;
  w.first_sync = static_cast<std::uint64_t>(std::llround(spec.start_s / period_s)) + 1;
  if (spec.duration_s > 0.0) {
    const auto n = std::max<long long>(1, std::llround(spec.duration_s / period_s));
    w.end_sync = w.first_sync + static_cast<std::uint64_t>(n);
  }
  return w;
}

bool I2tMonitor::Update(int torque_per_mille, int max_torque_per_mille, double period_s) noexcept {
  const double c = params_.continuous_ratio;
  const double m = static_cast<double>(max_torque_per_mille) / 1000.0;
  const double r = std::abs(static_cast<double>(torque_per_mille)) / 1000.0;
  x_ = std::max(0.0, x_ + (r * r - c * c) * period_s);
  const double limit = (m * m - c * c) * params_.peak_time_s;
  if (!(params_.peak_time_s > 0.0) || !(limit > 0.0)) {
    load_ = 0.0;
    tripped_ = false;
    return false;
  }
  load_ = std::min(1.0, x_ / limit);
  // A relative tolerance: n cycles at r = m sum to exactly the limit in exact arithmetic.
  const bool over = x_ >= limit * (1.0 - 1e-12);
  const bool trip = over && !tripped_;
  tripped_ = over;
  return trip;
}

}  // namespace exo::sim::devices
