#include "candiff.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <istream>
#include <map>
#include <ostream>
#include <stdexcept>

#include "exo/hil/cia402/pdo_codec.hpp"
#include "exo/support/config_error.hpp"
#include "exo/support/input_files.hpp"

namespace exo::hil::candiff {
namespace {

constexpr IdKey kExtendedFlag = 0x80000000U;
constexpr IdKey kErrorFlag = 0x20000000U;
constexpr std::uint16_t kStatuswordIndex = 0x6041;
constexpr std::uint16_t kEnabledMask = 0x6F;
constexpr std::uint16_t kEnabledValue = 0x27;

std::string Hex(std::uint32_t v, int digits) {
  std::array<char, 16> buf{};
  std::snprintf(buf.data(), buf.size(), "%0*X", digits, v);
  return buf.data();
}

std::string Bytes(const CanFrame& f) {
  if (f.remote) return "R" + std::to_string(f.len);
  std::string t;
  for (const std::uint8_t b : f.Payload()) t += Hex(b, 2);
  return t.empty() ? "(no data)" : t;
}

std::string Ms(double us) {
  std::array<char, 32> buf{};
  std::snprintf(buf.data(), buf.size(), "%.3f", us / 1000.0);
  return buf.data();
}

// The statusword of a TPDO1 by the drive's mapping, or nullopt when the frame does not carry
// one (no mapping of 0x6041, a length mismatch).
std::optional<std::uint16_t> Statusword(const DriveEntry& d, const CanFrame& f) {
  const std::optional<PdoLayout>& layout = d.pdos.tpdo[0];
  if (!layout.has_value()) return std::nullopt;
  std::array<std::int64_t, cia402::kMaxPdoEntries> v{};
  if (!cia402::UnpackPdo(layout->mapping, f, v)) return std::nullopt;
  for (std::size_t i = 0; i < layout->mapping.size(); ++i) {
    if ((layout->mapping[i] >> 16) == kStatuswordIndex && ((layout->mapping[i] >> 8) & 0xFF) == 0) {
      return static_cast<std::uint16_t>(v[i]);
    }
  }
  return std::nullopt;
}

IdTiming Timing(const std::vector<std::int64_t>& stamps) {
  IdTiming t;
  t.frames = stamps.size();
  if (stamps.size() < 2) return t;
  const auto gaps = static_cast<double>(stamps.size() - 1);
  t.mean_period_us = static_cast<double>(stamps.back() - stamps.front()) / gaps;
  double sq = 0;
  for (std::size_t i = 1; i < stamps.size(); ++i) {
    const double dev = static_cast<double>(stamps[i] - stamps[i - 1]) - t.mean_period_us;
    sq += dev * dev;
    t.period_max_dev_us = std::max(t.period_max_dev_us, std::abs(dev));
  }
  t.period_sd_us = std::sqrt(sq / gaps);
  return t;
}

std::map<IdKey, std::vector<std::int64_t>> StampsById(const Log& log) {
  std::map<IdKey, std::vector<std::int64_t>> out;
  for (const CandumpRecord& r : log.records) out[KeyOf(r.frame)].push_back(r.stamp_us);
  return out;
}

// The synchronous frames of cycle `k` (0-based) of `log`: record indices.
std::vector<std::size_t> CycleFrames(const Log& log, const Cycles& c, std::size_t k) {
  const std::size_t begin = c.sync_records[k];
  const std::size_t end =
      k + 1 < c.sync_records.size() ? c.sync_records[k + 1] : log.records.size();
  std::vector<std::size_t> out;
  for (std::size_t i = begin; i < end; ++i) {
    if (!IsAsynchronous(log.records[i].frame)) out.push_back(i);
  }
  return out;
}

// The frames of a cycle that differ, the n-th of an id against the n-th of the same id.
std::vector<FrameDifference> Differences(const Log& a, const std::vector<std::size_t>& fa,
                                         const Log& b, const std::vector<std::size_t>& fb) {
  std::map<IdKey, std::pair<std::vector<std::size_t>, std::vector<std::size_t>>> by_id;
  for (const std::size_t i : fa) by_id[KeyOf(a.records[i].frame)].first.push_back(i);
  for (const std::size_t i : fb) by_id[KeyOf(b.records[i].frame)].second.push_back(i);
  std::vector<FrameDifference> out;
  for (const auto& [key, lists] : by_id) {
    const auto& [la, lb] = lists;
    for (std::size_t n = 0; n < std::max(la.size(), lb.size()); ++n) {
      FrameDifference d;
      d.key = key;
      if (n < la.size()) {
        d.a = a.records[la[n]].frame;
        d.line_a = a.lines[la[n]];
      }
      if (n < lb.size()) {
        d.b = b.records[lb[n]].frame;
        d.line_b = b.lines[lb[n]];
      }
      if (d.a != d.b) out.push_back(d);
    }
  }
  return out;
}

bool SameFrames(const Log& a, const std::vector<std::size_t>& fa, const Log& b,
                const std::vector<std::size_t>& fb) {
  if (fa.size() != fb.size()) return false;
  for (std::size_t i = 0; i < fa.size(); ++i) {
    if (!(a.records[fa[i]].frame == b.records[fb[i]].frame)) return false;
  }
  return true;
}

}  // namespace

IdKey KeyOf(const CanFrame& frame) noexcept {
  IdKey k = frame.id;
  if (frame.error) k |= kErrorFlag;
  if (frame.extended) k |= kExtendedFlag;
  return k;
}

std::string KeyText(IdKey key) {
  if ((key & (kExtendedFlag | kErrorFlag)) == 0) return Hex(key, 3);
  return Hex(key & ~kExtendedFlag, 8);
}

bool IsAsynchronousId(IdKey key) noexcept {
  return key == 0x000 || (key >= 0x701 && key <= 0x77F);  // flagged keys are above 0x7FF
}

bool IsAsynchronous(const CanFrame& frame) noexcept { return IsAsynchronousId(KeyOf(frame)); }

Log ReadLog(std::istream& in, const std::string& source) {
  Log log;
  log.source = source;
  std::string line;
  std::size_t line_no = 0;
  CandumpRecord rec;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    const std::string reason = ParseCandumpLine(line, rec);
    if (!reason.empty()) throw CandumpParseError(source, CandumpError{line_no, reason, line});
    if (std::find(log.ifaces.begin(), log.ifaces.end(), rec.iface) == log.ifaces.end()) {
      log.ifaces.push_back(rec.iface);
    }
    log.records.push_back(rec);
    log.lines.push_back(line_no);
  }
  return log;
}

Log ReadLog(const std::string& path) {
  try {
    support::CheckInputFile(path);  // a folder reads as an empty log otherwise
  } catch (const support::ConfigError& e) {
    throw std::runtime_error(std::string(e.what()) + " (a candump log)");
  }
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open the log");
  return ReadLog(in, path);
}

Cycles FindCycles(const Log& log, const BusMap& map) {
  Cycles c;
  std::vector<bool> enabled(map.drives.size(), false);
  std::vector<bool> ever(map.drives.size(), false);
  const auto all_enabled = [&] {
    return !enabled.empty() &&
           std::all_of(enabled.begin(), enabled.end(), [](bool e) { return e; });
  };
  for (std::size_t i = 0; i < log.records.size(); ++i) {
    const CanFrame& f = log.records[i].frame;
    if (f.error || f.extended || f.remote) continue;
    if (f.id == kSyncId) {
      // The cycle that this SYNC closes had every drive enabled at its end.
      if (!c.first_enabled && !c.sync_records.empty() && all_enabled()) {
        c.first_enabled = c.sync_records.size() - 1;
      }
      c.sync_records.push_back(i);
      continue;
    }
    if (f.id < 0x181 || f.id > 0x1FF) continue;
    const auto node = static_cast<std::uint8_t>(f.id - 0x180);
    for (std::size_t d = 0; d < map.drives.size(); ++d) {
      if (map.drives[d].node != node) continue;
      const std::optional<std::uint16_t> sw = Statusword(map.drives[d], f);
      if (!sw) continue;
      enabled[d] = (*sw & kEnabledMask) == kEnabledValue;
      if (enabled[d]) ever[d] = true;
    }
  }
  if (!c.first_enabled && !c.sync_records.empty() && all_enabled()) {
    c.first_enabled = c.sync_records.size() - 1;
  }
  c.drives_seen_enabled = static_cast<std::size_t>(std::count(ever.begin(), ever.end(), true));
  return c;
}

std::string IdName(IdKey key, const BusMap& map) {
  if ((key & (kExtendedFlag | kErrorFlag)) != 0)
    return (key & kErrorFlag) != 0 ? "error frame" : "";
  if (key == 0x000) return "NMT";
  if (key == kSyncId) return "SYNC";
  for (const SensorEntry& s : map.sensors) {
    if (key == s.rft.ids.command) return "sensor " + s.name + " command";
    if (key == s.rft.ids.response1) return "sensor " + s.name + " response 1";
    if (key == s.rft.ids.response2) return "sensor " + s.name + " response 2";
  }
  const std::uint32_t function = key & 0x780U;
  const auto node = static_cast<std::uint8_t>(key & 0x7FU);
  if (node == 0) return "";
  std::string who = "node " + std::to_string(node);
  if (const DriveEntry* d = map.FindDrive(node); d != nullptr) who += " (" + d->joint + ")";
  switch (function) {
    case 0x080: return "EMCY " + who;
    case 0x180: return "TPDO1 " + who;
    case 0x280: return "TPDO2 " + who;
    case 0x380: return "TPDO3 " + who;
    case 0x480: return "TPDO4 " + who;
    case 0x200: return "RPDO1 " + who;
    case 0x300: return "RPDO2 " + who;
    case 0x400: return "RPDO3 " + who;
    case 0x500: return "RPDO4 " + who;
    case 0x580: return "SDO response " + who;
    case 0x600: return "SDO request " + who;
    case 0x700: return "heartbeat " + who;
    default: return "";
  }
}

Comparison Compare(const Log& a, const Log& b, const BusMap& map) {
  Comparison c;
  const std::map<IdKey, std::vector<std::int64_t>> sa = StampsById(a);
  const std::map<IdKey, std::vector<std::int64_t>> sb = StampsById(b);
  std::map<IdKey, IdRow> rows;
  static const std::vector<std::int64_t> kNone;
  for (const auto* s : {&sa, &sb}) {
    for (const auto& [key, stamps] : *s) {
      IdRow& r = rows[key];
      r.key = key;
      r.name = IdName(key, map);
      const auto ia = sa.find(key);
      const auto ib = sb.find(key);
      r.a = Timing(ia == sa.end() ? kNone : ia->second);
      r.b = Timing(ib == sb.end() ? kNone : ib->second);
    }
  }

  const Cycles ca = FindCycles(a, map);
  const Cycles cb = FindCycles(b, map);
  c.syncs_a = ca.sync_records.size();
  c.syncs_b = cb.sync_records.size();
  if (ca.first_enabled) c.enabled_a = *ca.first_enabled + 1;
  if (cb.first_enabled) c.enabled_b = *cb.first_enabled + 1;
  if (c.enabled_in_both()) {
    const std::size_t ka = *ca.first_enabled;
    const std::size_t kb = *cb.first_enabled;
    c.cycles_a = ca.sync_records.size() - ka;
    c.cycles_b = cb.sync_records.size() - kb;
    c.compared = std::min(c.cycles_a, c.cycles_b);
    for (std::size_t n = 0; n < c.compared; ++n) {
      const std::vector<std::size_t> fa = CycleFrames(a, ca, ka + n);
      const std::vector<std::size_t> fb = CycleFrames(b, cb, kb + n);
      if (SameFrames(a, fa, b, fb)) {
        ++c.identical;
        continue;
      }
      std::vector<FrameDifference> diffs = Differences(a, fa, b, fb);
      for (const FrameDifference& d : diffs) ++rows[d.key].differing_frames;
      if (!c.first_divergent) {
        c.first_divergent = n;
        c.first_divergent_sync_a = ka + n + 1;
        c.first_divergent_sync_b = kb + n + 1;
        c.first_divergent_line_a = a.lines[ca.sync_records[ka + n]];
        c.first_divergent_line_b = b.lines[cb.sync_records[kb + n]];
        c.order_differs = diffs.empty();
        c.differences = std::move(diffs);
      }
    }
    if (!c.first_divergent && c.cycles_a != c.cycles_b) {
      // Every compared cycle is identical, but one log goes on: the first cycle of the longer
      // one that the other lacks is where they part.
      c.first_divergent = c.compared;
      if (c.cycles_a > c.compared) {
        c.first_divergent_sync_a = ka + c.compared + 1;
        c.first_divergent_line_a = a.lines[ca.sync_records[ka + c.compared]];
      }
      if (c.cycles_b > c.compared) {
        c.first_divergent_sync_b = kb + c.compared + 1;
        c.first_divergent_line_b = b.lines[cb.sync_records[kb + c.compared]];
      }
    }
  }
  c.ids.reserve(rows.size());
  for (auto& [key, row] : rows) c.ids.push_back(std::move(row));
  return c;
}

std::string Verdict(const Comparison& c) {
  if (!c.enabled_a || !c.enabled_b) {
    std::string which = !c.enabled_a && !c.enabled_b ? "A and B" : (!c.enabled_a ? "A" : "B");
    return "verdict: not comparable: no cycle with every drive Operation enabled in " + which;
  }
  if (!c.first_divergent) {
    return "verdict: identical: " + std::to_string(c.compared) +
           " cycles byte-identical from the first enabled cycle (A SYNC " +
           std::to_string(*c.enabled_a) + ", B SYNC " + std::to_string(*c.enabled_b) + ")";
  }
  const auto sync = [](std::size_t s) { return s == 0 ? std::string("none") : std::to_string(s); };
  return "verdict: divergent: first divergent cycle " + std::to_string(*c.first_divergent) +
         " from the first enabled cycle (A SYNC " + sync(c.first_divergent_sync_a) + ", B SYNC " +
         sync(c.first_divergent_sync_b) + "); " + std::to_string(c.compared - c.identical) +
         " of " + std::to_string(c.compared) + " compared cycles differ" +
         (c.cycles_a != c.cycles_b
              ? "; A has " + std::to_string(c.cycles_a) + " cycles, B " + std::to_string(c.cycles_b)
              : std::string());
}

void PrintReport(std::ostream& out, const Comparison& c, const Log& a, const Log& b,
                 const BusMap& map) {
  out << "A: " << a.source << ": " << a.records.size() << " frames, " << c.syncs_a << " SYNCs\n";
  out << "B: " << b.source << ": " << b.records.size() << " frames, " << c.syncs_b << " SYNCs\n";
  out << "\nper CAN id, whole log: frames, mean period, jitter (standard deviation and largest\n"
         "deviation of the period) [ms]; diff = frames that differ in the compared cycles\n";
  std::array<char, 256> buf{};
  std::snprintf(buf.data(), buf.size(), "%-8s %-24s | %7s %9s %8s %8s | %7s %9s %8s %8s | %6s\n",
                "id", "name", "A", "period", "sd", "max", "B", "period", "sd", "max", "diff");
  out << buf.data();
  const auto cells = [](const IdTiming& t) {
    if (t.frames < 2) return std::array<std::string, 3>{"-", "-", "-"};
    return std::array<std::string, 3>{Ms(t.mean_period_us), Ms(t.period_sd_us),
                                      Ms(t.period_max_dev_us)};
  };
  for (const IdRow& r : c.ids) {
    const auto ta = cells(r.a);
    const auto tb = cells(r.b);
    const bool async = IsAsynchronousId(r.key);
    std::snprintf(
        buf.data(), buf.size(), "%-8s %-24s | %7llu %9s %8s %8s | %7llu %9s %8s %8s | %6s\n",
        KeyText(r.key).c_str(), r.name.c_str(), static_cast<unsigned long long>(r.a.frames),
        ta[0].c_str(), ta[1].c_str(), ta[2].c_str(), static_cast<unsigned long long>(r.b.frames),
        tb[0].c_str(), tb[1].c_str(), tb[2].c_str(),
        async ? "async" : std::to_string(r.differing_frames).c_str());
    out << buf.data();
  }
  out << "\ncycles (SYNC 0x080 to the next SYNC; NMT 0x000 and heartbeats 0x701..0x77F are not\n"
         "compared per cycle, their timing is the wall clock's)\n";
  const auto enabled = [](const std::optional<std::size_t>& e) {
    return e ? "SYNC " + std::to_string(*e) : std::string("none");
  };
  out << "first enabled cycle (every drive of the bus map Operation enabled): A " +
             enabled(c.enabled_a) + ", B " + enabled(c.enabled_b) + "\n";
  if (c.enabled_in_both()) {
    out << "cycles from it: A " << c.cycles_a << ", B " << c.cycles_b << "; compared " << c.compared
        << ", identical " << c.identical << "\n";
  }
  if (c.first_divergent) {
    out << "first divergent cycle: " << *c.first_divergent
        << " from the first enabled cycle (0 = that cycle): A SYNC "
        << (c.first_divergent_sync_a != 0 ? std::to_string(c.first_divergent_sync_a) + " (line " +
                                                std::to_string(c.first_divergent_line_a) + ")"
                                          : std::string("none"))
        << ", B SYNC "
        << (c.first_divergent_sync_b != 0 ? std::to_string(c.first_divergent_sync_b) + " (line " +
                                                std::to_string(c.first_divergent_line_b) + ")"
                                          : std::string("none"))
        << "\n";
    if (c.order_differs) out << "  the same frames in another order\n";
    for (const FrameDifference& d : c.differences) {
      const std::string name = IdName(d.key, map);
      out << "  " << KeyText(d.key) << (name.empty() ? "" : " " + name) << ": A "
          << (d.a ? Bytes(*d.a) + " (line " + std::to_string(d.line_a) + ")"
                  : std::string("(absent)"))
          << ", B "
          << (d.b ? Bytes(*d.b) + " (line " + std::to_string(d.line_b) + ")"
                  : std::string("(absent)"))
          << "\n";
    }
  }
  out << "\n" << Verdict(c) << "\n";
}

}  // namespace exo::hil::candiff
