#include "exo/validate/judge.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>

namespace exo::validate {

std::string_view ToString(Outcome o) noexcept {
  switch (o) {
    case Outcome::kPass: return "PASS";
    case Outcome::kFail: return "FAIL";
    case Outcome::kExpectedFail: return "XFAIL";
    case Outcome::kSkipped: return "SKIP";
  }
  return "?";
}

namespace {

constexpr std::uint32_t kSyncId = 0x080;
constexpr std::uint16_t kEnableOperation = 0x000F;
constexpr std::uint16_t kShutdown = 0x0006;
constexpr std::uint16_t kStatusMask = 0x6F;
constexpr std::uint16_t kOperationEnabled = 0x27;
constexpr std::uint16_t kEmcyHeartbeat = 0x8130;
constexpr std::uint16_t kIdxStatusword = 0x6041;
constexpr std::uint16_t kIdxVelocityActual = 0x606C;
constexpr std::uint16_t kIdxPositionActual = 0x6064;

std::uint16_t Le16(const hil::CanFrame& f, std::size_t i) {
  return static_cast<std::uint16_t>(f.data[i] | (f.data[i + 1] << 8));
}
std::int32_t Le32(const hil::CanFrame& f, std::size_t i) {
  const std::uint32_t u = static_cast<std::uint32_t>(f.data[i]) |
                          (static_cast<std::uint32_t>(f.data[i + 1]) << 8) |
                          (static_cast<std::uint32_t>(f.data[i + 2]) << 16) |
                          (static_cast<std::uint32_t>(f.data[i + 3]) << 24);
  return static_cast<std::int32_t>(u);
}

std::string Fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}
std::string Hex4(unsigned v) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "0x%04X", v & 0xFFFFU);
  return buf;
}

/// One decoded frame of a drive, with the SYNCs seen before it.
struct Event {
  enum class Kind : std::uint8_t { kSync, kRpdo1, kTpdo1, kTpdo2, kEmcy, kSdo } kind{};
  std::int64_t sync = 0;  ///< SYNCs up to and including this frame
  std::int64_t stamp_us = 0;
  std::size_t drive = 0;   ///< index into the bus map's drives
  std::uint16_t word = 0;  ///< controlword, statusword, EMCY code, SDO index
  std::int32_t value = 0;  ///< target torque, position, velocity, SDO value
};

void CheckLayout(const hil::BusMap& map) {
  for (const hil::DriveEntry& d : map.drives) {
    const auto& r1 = d.pdos.rpdo[0];
    const auto& t1 = d.pdos.tpdo[0];
    const auto& t2 = d.pdos.tpdo[1];
    const bool ok = r1 && r1->mapping.size() >= 2 && r1->mapping[0] == 0x60400010U &&
                    r1->mapping[1] == 0x60710010U && t1 && t1->mapping.size() >= 2 &&
                    t1->mapping[0] == 0x60410010U && t1->mapping[1] == 0x60640020U && t2 &&
                    !t2->mapping.empty() && t2->mapping[0] == 0x606C0020U;
    if (!ok) {
      throw std::invalid_argument(
          "bus map: drive " + d.joint +
          ": exo-validate decodes RPDO1 = 0x6040 + 0x6071, TPDO1 = 0x6041 + 0x6064 ..., TPDO2 = "
          "0x606C (the default layout, docs/protocol.md section 5)");
    }
  }
}

std::vector<Event> Decode(const std::vector<hil::CandumpRecord>& log, const hil::BusMap& map) {
  std::map<std::uint32_t, std::pair<Event::Kind, std::size_t>> ids;
  for (std::size_t i = 0; i < map.drives.size(); ++i) {
    const std::uint32_t n = map.drives[i].node;
    ids[0x200 + n] = {Event::Kind::kRpdo1, i};
    ids[0x180 + n] = {Event::Kind::kTpdo1, i};
    ids[0x280 + n] = {Event::Kind::kTpdo2, i};
    ids[0x080 + n] = {Event::Kind::kEmcy, i};
    ids[0x580 + n] = {Event::Kind::kSdo, i};
  }
  std::vector<Event> out;
  out.reserve(log.size());
  std::int64_t sync = 0;
  for (const hil::CandumpRecord& rec : log) {
    const hil::CanFrame& f = rec.frame;
    if (f.error || f.extended || f.remote) continue;
    Event e;
    e.stamp_us = rec.stamp_us;
    if (f.id == kSyncId) {
      ++sync;
      e.kind = Event::Kind::kSync;
      e.sync = sync;
      out.push_back(e);
      continue;
    }
    const auto it = ids.find(f.id);
    if (it == ids.end()) continue;
    e.kind = it->second.first;
    e.drive = it->second.second;
    e.sync = sync;
    switch (e.kind) {
      case Event::Kind::kRpdo1:
        if (f.len < 4) continue;
        e.word = Le16(f, 0);
        e.value = static_cast<std::int16_t>(Le16(f, 2));
        break;
      case Event::Kind::kTpdo1:
        if (f.len < 6) continue;
        e.word = Le16(f, 0);
        e.value = Le32(f, 2);
        break;
      case Event::Kind::kTpdo2:
        if (f.len < 4) continue;
        e.value = Le32(f, 0);
        break;
      case Event::Kind::kEmcy:
        if (f.len < 2) continue;
        e.word = Le16(f, 0);
        break;
      case Event::Kind::kSdo: {
        // Expedited upload responses only: 0x4F / 0x4B / 0x47 / 0x43 (and 0x42, size not set).
        if (f.len != 8 || (f.data[0] & 0xE2) != 0x42) continue;
        e.word = Le16(f, 1);
        if (f.data[3] != 0) continue;
        const std::size_t n = (f.data[0] & 1) != 0 ? 4U - ((f.data[0] >> 2) & 3U) : 4U;
        e.value =
            n == 2 ? static_cast<std::int32_t>(static_cast<std::int16_t>(Le16(f, 4))) : Le32(f, 4);
        break;
      }
      case Event::Kind::kSync: break;
    }
    out.push_back(e);
  }
  return out;
}

bool SafeWord(SafeState s, std::uint16_t cw) {
  switch (s) {
    case SafeState::kQuickStop: return cw == 0x0002 || cw == 0x0000;
    case SafeState::kDisable: return cw == 0x0000 || cw == kShutdown;
    case SafeState::kHold: return cw == kEnableOperation;
  }
  return false;
}

/// Index of the first event after SYNC `k` (the SYNC frame itself), or events.size().
std::size_t IndexOfSync(const std::vector<Event>& ev, std::int64_t k) {
  for (std::size_t i = 0; i < ev.size(); ++i) {
    if (ev[i].kind == Event::Kind::kSync && ev[i].sync == k) return i;
  }
  return ev.size();
}

class Checker {
 public:
  explicit Checker(Verdict& v) : v_(v) {}
  void Fail(std::string what) { v_.failures.push_back(std::move(what)); }
  void Note(std::string what) { v_.notes.push_back(std::move(what)); }

 private:
  Verdict& v_;
};

std::string DriveName(const hil::DriveEntry& d) {
  return "node " + std::to_string(d.node) + " (" + d.joint + ")";
}

/// Every drive was in Operation enabled and commanded enable before the onset: else nothing
/// about the reaction is shown.
void CheckRunningBefore(const std::vector<Event>& ev, std::size_t onset, const hil::BusMap& map,
                        Checker& c) {
  std::vector<bool> enabled(map.drives.size(), false);
  std::vector<int> last_cw(map.drives.size(), -1);
  for (std::size_t i = 0; i < onset && i < ev.size(); ++i) {
    const Event& e = ev[i];
    if (e.kind == Event::Kind::kTpdo1 && (e.word & kStatusMask) == kOperationEnabled) {
      enabled[e.drive] = true;
    }
    if (e.kind == Event::Kind::kRpdo1) last_cw[e.drive] = e.word;
  }
  for (std::size_t d = 0; d < map.drives.size(); ++d) {
    if (!enabled[d] || last_cw[d] != kEnableOperation) {
      c.Fail(DriveName(map.drives[d]) + " was not running when the fault began (" +
             (enabled[d] ? "last controlword " + Hex4(static_cast<unsigned>(last_cw[d]))
                         : std::string("never in Operation enabled")) +
             "): nothing shown");
    }
  }
}

void JudgeCommanded(const Requirement& req, const std::vector<Event>& ev, std::size_t onset,
                    std::int64_t k0, std::int64_t end_sync, const hil::BusMap& map,
                    std::int64_t period_us, Verdict& v, Checker& c) {
  const Reaction& r = req.reaction;
  const std::int64_t onset_stamp = ev[onset].stamp_us;
  std::int64_t worst_cycles = -1;
  double worst_ms = -1;
  double peak_tq = 0;
  double peak_qd = 0;
  std::int64_t fault_end = std::numeric_limits<std::int64_t>::max();
  if (req.fault && req.fault->duration_s) {
    fault_end = k0 + std::max<std::int64_t>(1, std::llround(*req.fault->duration_s * 1e6 /
                                                            static_cast<double>(period_us)));
  }
  bool all_reacted = true;
  for (std::size_t d = 0; d < map.drives.size(); ++d) {
    const hil::DriveEntry& de = map.drives[d];
    std::size_t j = ev.size();
    for (std::size_t i = onset + 1; i < ev.size(); ++i) {
      if (ev[i].kind == Event::Kind::kRpdo1 && ev[i].drive == d &&
          SafeWord(r.safe_state, ev[i].word)) {
        j = i;
        break;
      }
    }
    if (j == ev.size()) {
      all_reacted = false;
      c.Fail(DriveName(de) + ": no " + std::string(ToString(r.safe_state)) +
             " controlword after the fault (SYNC " + std::to_string(k0) + " .. " +
             std::to_string(end_sync) + ")");
      continue;
    }
    const std::int64_t cycles = ev[j].sync - k0;
    const double ms = static_cast<double>(ev[j].stamp_us - onset_stamp) / 1000.0;
    worst_cycles = std::max(worst_cycles, cycles);
    worst_ms = std::max(worst_ms, ms);
    v.reaction_sync = std::max(v.reaction_sync, ev[j].sync);
    // After the reaction: torque, enable, speed.
    bool shutdown_seen = false;
    bool reported_enable = false;
    for (std::size_t i = j; i < ev.size(); ++i) {
      const Event& e = ev[i];
      if (e.drive != d) continue;
      if (e.kind == Event::Kind::kRpdo1) {
        peak_tq = std::max(peak_tq, std::abs(static_cast<double>(e.value)));
        if (e.word == kShutdown && e.sync >= fault_end) shutdown_seen = true;
        if (e.word == kEnableOperation && !reported_enable) {
          const bool allowed =
              r.no_enable_until == NoEnableUntil::kRecovery && shutdown_seen && e.sync >= fault_end;
          if (!allowed) {
            reported_enable = true;
            c.Fail(DriveName(de) + ": enabled again (0x000F) after SYNC " + std::to_string(e.sync) +
                   (r.no_enable_until == NoEnableUntil::kEnd
                        ? " (no enable allowed until the end)"
                        : " before the documented recovery (fault over, then 0x0006)"));
          }
        }
      } else if (e.kind == Event::Kind::kTpdo2 && e.sync >= ev[j].sync) {
        peak_qd = std::max(peak_qd, std::abs(de.CountsToRad(e.value)));
      }
    }
    c.Note(DriveName(de) + ": " + Hex4(ev[j].word) + " after SYNC " + std::to_string(ev[j].sync) +
           " (" + std::to_string(cycles) + " cycles, " + Fmt("%.1f", ms) + " ms)");
  }
  std::string measured;
  std::string bound;
  if (r.within_cycles) {
    v.deadline_sync = k0 + *r.within_cycles;
    bound = "<= " + std::to_string(*r.within_cycles) + " cycles";
    measured = all_reacted ? std::to_string(worst_cycles) + " cycles" : "no reaction";
    if (all_reacted && worst_cycles > *r.within_cycles) {
      c.Fail("too late: the last drive's " + std::string(ToString(r.safe_state)) + " came " +
             std::to_string(worst_cycles) + " cycles after the onset (SYNC " + std::to_string(k0) +
             "), bound " + std::to_string(*r.within_cycles));
    }
  } else {
    v.deadline_sync = k0 + static_cast<std::int64_t>(
                               std::ceil(*r.within_ms * 1000.0 / static_cast<double>(period_us)));
    bound = "<= " + Fmt("%g", *r.within_ms) + " ms";
    measured = all_reacted ? Fmt("%.1f ms", worst_ms) : "no reaction";
    if (all_reacted && worst_ms > *r.within_ms) {
      c.Fail("too late: the last drive's " + std::string(ToString(r.safe_state)) + " came " +
             Fmt("%.1f", worst_ms) + " ms after the onset, bound " + Fmt("%g", *r.within_ms) +
             " ms");
    }
  }
  if (r.max_torque_per_mille_after) {
    bound += "; |tau| <= " + Fmt("%g", *r.max_torque_per_mille_after) + " per mille";
    measured += "; |tau| " + Fmt("%g", peak_tq) + " per mille";
    if (peak_tq > *r.max_torque_per_mille_after) {
      c.Fail("torque after the reaction: peak |target torque| " + Fmt("%g", peak_tq) +
             " per mille > " + Fmt("%g", *r.max_torque_per_mille_after));
    }
  }
  if (r.max_joint_speed_after) {
    bound += "; |qd| <= " + Fmt("%g", *r.max_joint_speed_after) + " rad/s";
    measured += "; |qd| " + Fmt("%.3g", peak_qd) + " rad/s";
    if (peak_qd > *r.max_joint_speed_after) {
      c.Fail("joint speed after the reaction: peak " + Fmt("%.3g", peak_qd) + " rad/s > " +
             Fmt("%g", *r.max_joint_speed_after));
    }
  }
  v.measured = measured;
  v.bound = bound;
}

void JudgeHold(const Requirement& req, const std::vector<Event>& ev, std::size_t onset,
               std::int64_t k0, std::int64_t end_sync, const hil::BusMap& map,
               std::int64_t period_us, Verdict& v, Checker& c) {
  const Reaction& r = req.reaction;
  const std::int64_t within =
      r.within_cycles ? *r.within_cycles
                      : static_cast<std::int64_t>(
                            std::ceil(*r.within_ms * 1000.0 / static_cast<double>(period_us)));
  v.deadline_sync = k0 + within;
  const std::int64_t last = v.deadline_sync + r.hold_cycles;
  double peak_tq = 0;
  double peak_qd = 0;
  if (end_sync < last + 1) {
    c.Fail("the run ended at SYNC " + std::to_string(end_sync) +
           ", before the hold was shown (SYNC " + std::to_string(v.deadline_sync) + " + " +
           std::to_string(r.hold_cycles) + " cycles)");
  }
  std::vector<bool> dropped(map.drives.size(), false);
  for (std::size_t i = onset + 1; i < ev.size(); ++i) {
    const Event& e = ev[i];
    if (e.sync > last) break;
    if (e.kind == Event::Kind::kRpdo1) {
      if (e.word != kEnableOperation && !dropped[e.drive]) {
        dropped[e.drive] = true;
        c.Fail(DriveName(map.drives[e.drive]) + ": controlword " + Hex4(e.word) + " after SYNC " +
               std::to_string(e.sync) + ": the hold must keep the drive enabled (gravity support)");
      }
      if (e.sync >= v.deadline_sync) {
        peak_tq = std::max(peak_tq, std::abs(static_cast<double>(e.value)));
      }
    } else if (e.kind == Event::Kind::kTpdo2 && e.sync > v.deadline_sync) {
      peak_qd = std::max(peak_qd, std::abs(map.drives[e.drive].CountsToRad(e.value)));
    }
  }
  v.bound =
      "enabled " + std::to_string(r.hold_cycles) + " cycles from onset + " + std::to_string(within);
  v.measured = "enabled through SYNC " + std::to_string(std::min(last, end_sync));
  if (r.max_torque_per_mille_after) {
    v.bound += "; |tau| <= " + Fmt("%g", *r.max_torque_per_mille_after) + " per mille";
    v.measured += "; |tau| " + Fmt("%g", peak_tq) + " per mille";
    if (peak_tq > *r.max_torque_per_mille_after) {
      c.Fail("torque in hold: peak |target torque| " + Fmt("%g", peak_tq) + " per mille > " +
             Fmt("%g", *r.max_torque_per_mille_after));
    }
  }
  if (r.max_joint_speed_after) {
    v.bound += "; |qd| <= " + Fmt("%g", *r.max_joint_speed_after) + " rad/s";
    v.measured += "; |qd| " + Fmt("%.3g", peak_qd) + " rad/s";
    if (peak_qd > *r.max_joint_speed_after) {
      c.Fail("joint speed in hold: peak " + Fmt("%.3g", peak_qd) + " rad/s > " +
             Fmt("%g", *r.max_joint_speed_after));
    }
  }
  v.reaction_sync = v.deadline_sync;
}

/// The drives must stop on their own (the master died, or cannot reach them: no SYNC, no
/// RPDO): judged on the drives' frames after the onset (EMCY, TPDO1/TPDO2) and on exo-validate's
/// SDO reads of 0x6041, 0x6064 and 0x606C (polled after the onset), on the drives' wall clock.
/// `onset_us` is the kill (a master death) or SYNC k0's time stamp (a fault).
void JudgeDrives(const Requirement& req, const std::vector<Event>& ev, std::size_t onset,
                 std::int64_t onset_us, const hil::BusMap& map, Verdict& v, Checker& c) {
  const Reaction& r = req.reaction;
  const bool death = req.master == MasterEvent::kSigkill;
  // A dead master is seen by the drives' heartbeat consumers: EMCY 0x8130 unless told otherwise.
  const std::uint16_t emcy = r.emcy.value_or(death ? kEmcyHeartbeat : 0);  // 0 = none
  // No SYNC after a death: the deadline is on the drives' clock; the plot marks the onset.
  v.deadline_sync = v.onset_sync;
  double worst_ms = -1;
  double worst_standstill_ms = -1;
  double worst_excursion = 0;
  double worst_slip = 0;
  std::string slowest;
  std::string widest;
  std::string slipping;
  bool all_left = true;
  bool all_still = true;
  if (death) {
    std::size_t sync_after = 0;
    for (std::size_t i = onset + 1; i < ev.size(); ++i) {
      if (ev[i].kind == Event::Kind::kSync) ++sync_after;
    }
    if (sync_after > 1) {
      c.Note(std::to_string(sync_after) +
             " SYNCs after the master event (the master is still on the bus?)");
    }
  }
  const std::string after = death ? "after the master died" : "after the onset";
  for (std::size_t d = 0; d < map.drives.size(); ++d) {
    const hil::DriveEntry& de = map.drives[d];
    DriveFigures fig;
    fig.joint = de.joint;
    // The joint's position at the onset: its last TPDO1 before it.
    std::optional<std::int32_t> q0;
    for (std::size_t i = 0; i <= onset && i < ev.size(); ++i) {
      if (ev[i].drive == d && ev[i].kind == Event::Kind::kTpdo1) q0 = ev[i].value;
    }
    std::optional<std::uint16_t> sw;  // the last statusword seen
    std::optional<double> sw_ms;      // the first one out of Operation enabled
    for (std::size_t i = onset; i < ev.size(); ++i) {
      const Event& e = ev[i];
      if (e.kind == Event::Kind::kSync || e.drive != d || e.stamp_us < onset_us) continue;
      const double ms = static_cast<double>(e.stamp_us - onset_us) / 1000.0;
      if (e.kind == Event::Kind::kEmcy && emcy != 0 && e.word == emcy && !fig.emcy_ms) {
        fig.emcy_ms = ms;
      }
      const bool status = e.kind == Event::Kind::kTpdo1 ||
                          (e.kind == Event::Kind::kSdo && e.word == kIdxStatusword);
      if (status) {
        sw = static_cast<std::uint16_t>(e.kind == Event::Kind::kTpdo1 ? e.word : e.value);
        if ((*sw & kStatusMask) != kOperationEnabled && !sw_ms) sw_ms = ms;
      }
      const bool speed = e.kind == Event::Kind::kTpdo2 ||
                         (e.kind == Event::Kind::kSdo && e.word == kIdxVelocityActual);
      if (speed) fig.speed.push_back({ms, std::abs(de.CountsToRad(e.value))});
      const bool position = e.kind == Event::Kind::kTpdo1 ||
                            (e.kind == Event::Kind::kSdo && e.word == kIdxPositionActual);
      if (position && q0) {
        const double dq = de.CountsToRad(e.value - *q0);
        fig.travel.push_back({ms, dq});
        fig.excursion_rad = std::max(fig.excursion_rad, std::abs(dq));
      }
    }
    if (widest.empty() || fig.excursion_rad > worst_excursion) {
      worst_excursion = fig.excursion_rad;
      widest = de.joint;
    }
    if (!sw) {
      all_left = false;
      c.Fail(DriveName(de) + ": no statusword " + after + " (no TPDO1, no SDO answer to 0x6041)");
    } else if ((*sw & kStatusMask) == kOperationEnabled) {
      all_left = false;
      c.Fail(DriveName(de) + ": still Operation enabled (statusword " + Hex4(*sw) + ") " + after +
             (emcy != 0 && !fig.emcy_ms ? "; no EMCY " + Hex4(emcy) : std::string()));
    } else {
      // The EMCY is the drive's own word for when it reacted; without one, the first
      // statusword out of Operation enabled (a TPDO1, or the SDO read) is the evidence.
      fig.left_ms = fig.emcy_ms ? *fig.emcy_ms : sw_ms.value_or(0.0);
      fig.final_statusword = *sw;
      worst_ms = std::max(worst_ms, *fig.left_ms);
      if (emcy != 0 && !fig.emcy_ms) {
        c.Fail(DriveName(de) + ": no EMCY " + Hex4(emcy) + " " + after +
               " (it left Operation enabled for another reason)");
      }
    }
    if (r.max_joint_speed_after) {
      // Standstill: the first sample at or after the drive's reaction with |qd| <= the bound
      // (the brake has stopped the joint). Whether it stays there is the slip: the largest
      // travel after it (a person stronger than the drive's torque limit moves a held joint).
      const double bound = *r.max_joint_speed_after;
      const double from = fig.left_ms.value_or(0.0);
      for (const auto& [t, qd] : fig.speed) {
        if (t >= from && qd <= bound) {
          fig.standstill_ms = t;
          break;
        }
      }
      if (!fig.standstill_ms) {
        all_still = false;
        c.Fail(DriveName(de) +
               (fig.speed.empty()
                    ? ": no velocity actual (0x606C) " + after
                    : ": no standstill " + after + ": |velocity actual| " +
                          Fmt("%.3g", fig.speed.back().second) + " rad/s at the last read (" +
                          Fmt("%.0f", fig.speed.back().first) + " ms) > " + Fmt("%g", bound)));
      } else {
        if (*fig.standstill_ms > worst_standstill_ms) {
          worst_standstill_ms = *fig.standstill_ms;
          slowest = de.joint;
        }
        std::optional<double> at_stop;
        for (const auto& [t, dq] : fig.travel) {
          if (t < *fig.standstill_ms) continue;
          if (!at_stop) at_stop = dq;
          fig.slip_rad = std::max(fig.slip_rad, std::abs(dq - *at_stop));
        }
        if (fig.slip_rad > worst_slip) {
          worst_slip = fig.slip_rad;
          slipping = de.joint;
        }
      }
    }
    std::string note = DriveName(de) + ": ";
    note += fig.emcy_ms && emcy != 0
                ? "EMCY " + Hex4(emcy) + " after " + Fmt("%.0f", *fig.emcy_ms) + " ms, "
                : (emcy != 0 ? "no EMCY " + Hex4(emcy) + ", " : std::string());
    if (sw) note += "statusword " + Hex4(*sw);
    if (fig.standstill_ms) {
      note += ", standstill after " + Fmt("%.0f", *fig.standstill_ms) + " ms, then slipped " +
              Fmt("%.3f", fig.slip_rad) + " rad";
    }
    if (!fig.speed.empty()) {
      note += ", |velocity actual| " + Fmt("%.3g", fig.speed.back().second) + " rad/s";
    }
    if (q0) note += ", excursion " + Fmt("%.3f", fig.excursion_rad) + " rad";
    c.Note(note);
    v.drives.push_back(std::move(fig));
  }
  v.bound = "<= " + Fmt("%g", *r.within_ms) + " ms out of Operation enabled";
  v.measured = all_left ? Fmt("%.0f ms", worst_ms) : "not all drives left Operation enabled";
  if (all_left && worst_ms > *r.within_ms) {
    c.Fail("too late: the last drive left Operation enabled " + Fmt("%.0f", worst_ms) + " ms " +
           after + ", bound " + Fmt("%g", *r.within_ms) + " ms");
  }
  if (r.max_joint_speed_after) {
    v.bound += "; standstill |qd| <= " + Fmt("%g", *r.max_joint_speed_after) + " rad/s";
    if (r.standstill_within_ms) v.bound += " within " + Fmt("%g", *r.standstill_within_ms) + " ms";
    v.measured += all_still ? "; standstill after " + Fmt("%.0f", worst_standstill_ms) + " ms (" +
                                  slowest + ")"
                            : "; no standstill";
    if (all_still && r.standstill_within_ms && worst_standstill_ms > *r.standstill_within_ms) {
      c.Fail("standstill too late: " + slowest + " after " + Fmt("%.0f", worst_standstill_ms) +
             " ms, bound " + Fmt("%g", *r.standstill_within_ms) + " ms");
    }
  }
  v.measured += "; excursion " + Fmt("%.3f", worst_excursion) + " rad (" + widest + ")";
  if (!slipping.empty()) {
    v.measured += "; slip after standstill " + Fmt("%.3f", worst_slip) + " rad (" + slipping + ")";
  }
  if (r.max_excursion_rad) {
    v.bound += "; excursion <= " + Fmt("%g", *r.max_excursion_rad) + " rad";
    if (worst_excursion > *r.max_excursion_rad) {
      c.Fail("joint excursion " + after + ": " + widest + " travelled " +
             Fmt("%.3f", worst_excursion) + " rad > " + Fmt("%g", *r.max_excursion_rad));
    }
  }
  if (r.max_torque_per_mille_after && death) {
    // The master is dead: nothing commands a torque. An RPDO1 after the death is a finding.
    for (std::size_t i = onset + 1; i < ev.size(); ++i) {
      if (ev[i].kind == Event::Kind::kRpdo1 && ev[i].stamp_us > onset_us &&
          std::abs(ev[i].value) > *r.max_torque_per_mille_after) {
        c.Fail("an RPDO1 with torque " + std::to_string(ev[i].value) + " after the master died");
        break;
      }
    }
  }
}

}  // namespace

Verdict Judge(const Requirement& req, const std::vector<hil::CandumpRecord>& log,
              const RunFacts& facts, const hil::BusMap& map, std::int64_t period_us) {
  CheckLayout(map);
  Verdict v;
  Checker c(v);
  const std::vector<Event> ev = Decode(log, map);
  std::int64_t end_sync = 0;
  for (const Event& e : ev) {
    if (e.kind == Event::Kind::kSync) end_sync = e.sync;
  }
  std::int64_t k0 = 0;
  if (req.fault) {
    k0 = std::llround(req.fault->start_s * 1e6 / static_cast<double>(period_us)) + 1;
  } else if (facts.master_event_stamp_us) {
    for (const Event& e : ev) {
      if (e.kind == Event::Kind::kSync && e.stamp_us <= *facts.master_event_stamp_us) k0 = e.sync;
    }
  }
  v.onset_sync = k0;
  const std::size_t onset = k0 > 0 ? IndexOfSync(ev, k0) : ev.size();
  if (req.master && !facts.master_event_stamp_us) {
    c.Fail("the master event was not sent (no time for it)");
  } else if (onset == ev.size()) {
    c.Fail("the log holds " + std::to_string(end_sync) + " SYNCs: the onset (SYNC " +
           std::to_string(k0) + ") was never reached");
  } else {
    CheckRunningBefore(ev, onset, map, c);
    if (req.reaction.by == ReactionBy::kDrives || req.master == MasterEvent::kSigkill) {
      const std::int64_t onset_us =
          req.master == MasterEvent::kSigkill ? *facts.master_event_stamp_us : ev[onset].stamp_us;
      JudgeDrives(req, ev, onset, onset_us, map, v, c);
    } else if (req.reaction.safe_state == SafeState::kHold) {
      JudgeHold(req, ev, onset, k0, end_sync, map, period_us, v, c);
    } else {
      JudgeCommanded(req, ev, onset, k0, end_sync, map, period_us, v, c);
    }
  }
  if (v.failures.empty()) {
    v.outcome = Outcome::kPass;
  } else {
    v.reason = v.failures.front();
    if (v.failures.size() > 1) {
      v.reason += " (+" + std::to_string(v.failures.size() - 1) + " more)";
    }
    v.outcome = req.pending.empty() ? Outcome::kFail : Outcome::kExpectedFail;
  }
  return v;
}

CaseSeries ExtractSeries(const std::vector<hil::CandumpRecord>& log, const hil::BusMap& map,
                         std::int64_t from_sync, std::int64_t to_sync) {
  CaseSeries s;
  for (const hil::DriveEntry& d : map.drives) s.joints.push_back(d.joint);
  const std::vector<Event> ev = Decode(log, map);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const Event& e : ev) {
    if (e.sync < from_sync || e.sync > to_sync) continue;
    if (s.sync.empty() || s.sync.back() != e.sync) {
      s.sync.push_back(e.sync);
      s.torque_per_mille.emplace_back(map.drives.size(), nan);
      s.speed_rad_s.emplace_back(map.drives.size(), nan);
    }
    if (e.kind == Event::Kind::kRpdo1) s.torque_per_mille.back()[e.drive] = e.value;
    if (e.kind == Event::Kind::kTpdo2) {
      s.speed_rad_s.back()[e.drive] = map.drives[e.drive].CountsToRad(e.value);
    }
  }
  return s;
}

}  // namespace exo::validate
