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

constexpr std::array<KindName, 12> kKinds{{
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
    case FaultKind::kDriveNoHeartbeat: return FaultTargetKind::kDrive;
    case FaultKind::kSensorSilent:
    case FaultKind::kSensorStuck:
    case FaultKind::kSensorSaturated:
    case FaultKind::kSensorGarbage: return FaultTargetKind::kSensor;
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
  if (!code.empty() || text.substr(0, colon).find('=') != std::string_view::npos) {
    if (f.kind != FaultKind::kDriveEmcy) Bad(text, "only emcy takes =CODE");
    const std::string c(code);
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
  }
  f.target = std::string(text.substr(colon + 1, at - colon - 1));
  if (f.target.empty()) Bad(text, "empty TARGET");
  const std::string_view when = text.substr(at + 1);
  const std::size_t plus = when.find('+');
  f.start_s = Seconds(text, when.substr(0, plus), "START");
  if (plus != std::string_view::npos) {
    f.duration_s = Seconds(text, when.substr(plus + 1), "DURATION");
    if (f.duration_s <= 0.0) Bad(text, "DURATION: expected seconds > 0");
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
