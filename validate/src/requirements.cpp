#include "exo/validate/requirements.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>

#include "exo/support/input_files.hpp"
#include "exo/support/yaml_reader.hpp"

namespace exo::validate {
namespace {

using support::YamlReader;

double ParseSeconds(std::string_view text, std::string_view what) {
  double v = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, v);
  if (text.empty() || ec != std::errc{} || ptr != end || !std::isfinite(v) || v < 0) {
    throw std::invalid_argument(std::string(what) + " '" + std::string(text) +
                                "' is not a number of seconds >= 0");
  }
  return v;
}

}  // namespace

SimFault ParseSimFault(std::string_view spec) {
  SimFault f;
  f.spec = std::string(spec);
  const auto colon = spec.find(':');
  const auto at = spec.find('@');
  if (colon == std::string_view::npos || at == std::string_view::npos || at < colon) {
    throw std::invalid_argument(
        "'" + f.spec + "' is not KIND[=CODE]:TARGET@START[+DURATION] (an exo-sim --fault)");
  }
  const std::string_view head = spec.substr(0, colon);
  f.kind = std::string(head.substr(0, head.find('=')));
  f.target = std::string(spec.substr(colon + 1, at - colon - 1));
  if (f.kind.empty() || f.target.empty()) {
    throw std::invalid_argument("'" + f.spec + "': empty KIND or TARGET");
  }
  const std::string_view times = spec.substr(at + 1);
  const auto plus = times.find('+');
  f.start_s = ParseSeconds(times.substr(0, plus), "START");
  if (plus != std::string_view::npos) {
    f.duration_s = ParseSeconds(times.substr(plus + 1), "DURATION");
  }
  return f;
}

std::pair<MasterEvent, double> ParseMasterEvent(std::string_view text) {
  const auto at = text.find('@');
  const std::string_view what = text.substr(0, at);
  MasterEvent e{};
  if (what == "sigint") {
    e = MasterEvent::kSigint;
  } else if (what == "sigkill") {
    e = MasterEvent::kSigkill;
  } else {
    throw std::invalid_argument("'" + std::string(text) +
                                "' is not sigint@T or sigkill@T (T in simulated seconds)");
  }
  if (at == std::string_view::npos) {
    throw std::invalid_argument("'" + std::string(text) + "': missing @T");
  }
  return {e, ParseSeconds(text.substr(at + 1), "T")};
}

std::string_view ToString(SafeState s) noexcept {
  switch (s) {
    case SafeState::kQuickStop: return "quick_stop";
    case SafeState::kDisable: return "disable";
    case SafeState::kHold: return "hold";
  }
  return "?";
}

std::string_view ToString(MasterEvent e) noexcept {
  return e == MasterEvent::kSigint ? "sigint" : "sigkill";
}

std::string_view ToString(ReactionBy b) noexcept {
  return b == ReactionBy::kMaster ? "master" : "drives";
}

double DriveWatchMs(const Reaction& r) noexcept {
  return std::max(r.within_ms.value_or(0.0), r.standstill_within_ms.value_or(0.0));
}

std::int64_t CaseEndSync(const Requirement& r, std::int64_t period_us) noexcept {
  if (!r.fault || period_us <= 0) return 0;
  const double t_us = static_cast<double>(period_us);
  const std::int64_t k0 = std::llround(r.fault->start_s * 1e6 / t_us) + 1;
  const std::int64_t bound =
      r.reaction.within_cycles ? *r.reaction.within_cycles
                               : static_cast<std::int64_t>(
                                     std::ceil(r.reaction.within_ms.value_or(0.0) * 1000.0 / t_us));
  const std::int64_t hold = r.reaction.safe_state == SafeState::kHold ? r.reaction.hold_cycles : 0;
  return k0 + bound + hold + kCaseTailCycles;
}

namespace {

/// `master_death`: a sigkill, which only the drives can meet (by: drives, EMCY 0x8130 unless
/// told otherwise).
Reaction ReadReaction(const YamlReader& r, const YAML::Node& node, const std::string& key,
                      bool master_death) {
  Reaction out;
  if (master_death) {
    out.by = ReactionBy::kDrives;
    out.emcy = 0x8130;  // the drives' heartbeat consumer
  }
  r.CheckKeys(node, key,
              {"safe_state", "within_cycles", "within_ms", "max_torque_per_mille_after",
               "max_joint_speed_after", "no_enable_until", "hold_cycles", "by", "emcy",
               "standstill_within_ms", "max_excursion_rad"});
  const std::string state_key = YamlReader::Child(key, "safe_state");
  const std::string state = r.NonEmptyString(
      r.Required(node, key, "safe_state", "quick_stop, disable or hold"), state_key);
  if (state == "quick_stop") {
    out.safe_state = SafeState::kQuickStop;
  } else if (state == "disable") {
    out.safe_state = SafeState::kDisable;
  } else if (state == "hold") {
    out.safe_state = SafeState::kHold;
  } else {
    r.Fail(node["safe_state"], state_key,
           "expected quick_stop, disable or hold, got '" + state + "'");
  }
  if (node["within_cycles"]) {
    out.within_cycles = static_cast<int>(
        r.Integer(node["within_cycles"], YamlReader::Child(key, "within_cycles"), 0, 100000));
  }
  if (node["within_ms"]) {
    out.within_ms = r.NonNegative(node["within_ms"], YamlReader::Child(key, "within_ms"));
  }
  if (out.within_cycles.has_value() == out.within_ms.has_value()) {
    r.Fail(node, key, "expected exactly one of within_cycles and within_ms");
  }
  if (node["max_torque_per_mille_after"]) {
    out.max_torque_per_mille_after =
        r.Number(node["max_torque_per_mille_after"],
                 YamlReader::Child(key, "max_torque_per_mille_after"), 0, 32767);
  }
  if (node["max_joint_speed_after"]) {
    out.max_joint_speed_after = r.NonNegative(node["max_joint_speed_after"],
                                              YamlReader::Child(key, "max_joint_speed_after"));
  }
  if (node["no_enable_until"]) {
    const std::string k = YamlReader::Child(key, "no_enable_until");
    if (out.safe_state == SafeState::kHold) {
      r.Fail(node["no_enable_until"], k, "not for safe_state hold (hold keeps the drives enabled)");
    }
    const std::string v = r.NonEmptyString(node["no_enable_until"], k);
    if (v == "end") {
      out.no_enable_until = NoEnableUntil::kEnd;
    } else if (v == "recovery") {
      out.no_enable_until = NoEnableUntil::kRecovery;
    } else {
      r.Fail(node["no_enable_until"], k, "expected end or recovery, got '" + v + "'");
    }
  }
  if (node["hold_cycles"]) {
    const std::string k = YamlReader::Child(key, "hold_cycles");
    if (out.safe_state != SafeState::kHold)
      r.Fail(node["hold_cycles"], k, "only for safe_state hold");
    out.hold_cycles = static_cast<int>(r.Integer(node["hold_cycles"], k, 1, 100000));
  }
  if (node["by"]) {
    const std::string k = YamlReader::Child(key, "by");
    const std::string v = r.NonEmptyString(node["by"], k);
    if (v == "master" && master_death) {
      r.Fail(node["by"], k, "a dead master cannot react: a sigkill is judged by: drives");
    } else if (v == "master") {
      out.by = ReactionBy::kMaster;
    } else if (v == "drives") {
      out.by = ReactionBy::kDrives;
    } else {
      r.Fail(node["by"], k, "expected master or drives, got '" + v + "'");
    }
  }
  const auto drives_only = [&](const char* name) {
    if (node[name] && out.by != ReactionBy::kDrives) {
      r.Fail(node[name], YamlReader::Child(key, name), "only with by: drives");
    }
  };
  if (node["emcy"]) {
    out.emcy = static_cast<std::uint16_t>(
        r.Integer(node["emcy"], YamlReader::Child(key, "emcy"), 1, 0xFFFF));
  }
  if (node["standstill_within_ms"]) {
    out.standstill_within_ms =
        r.NonNegative(node["standstill_within_ms"], YamlReader::Child(key, "standstill_within_ms"));
    if (!out.max_joint_speed_after) {
      r.Fail(node["standstill_within_ms"], YamlReader::Child(key, "standstill_within_ms"),
             "needs max_joint_speed_after (the standstill threshold [rad/s])");
    }
  }
  if (node["max_excursion_rad"]) {
    out.max_excursion_rad =
        r.NonNegative(node["max_excursion_rad"], YamlReader::Child(key, "max_excursion_rad"));
  }
  for (const char* name : {"emcy", "standstill_within_ms", "max_excursion_rad"}) {
    drives_only(name);
  }
  if (out.by == ReactionBy::kDrives) {
    if (!out.within_ms && !master_death) {  // a sigkill's own message below
      r.Fail(node, key, "by: drives is judged on the drives' own clock: expected within_ms");
    }
    if (out.safe_state == SafeState::kHold) {
      r.Fail(node["safe_state"], state_key,
             "by: drives: the drives' own safe state is quick_stop "
             "or disable (out of Operation enabled)");
    }
  }
  return out;
}

}  // namespace

RequirementSet ParseRequirements(const std::string& yaml_text, const std::string& source) {
  const YamlReader r = YamlReader::FromText(yaml_text, source);
  const YAML::Node& root = r.root();
  RequirementSet set;
  set.source = source;
  r.CheckKeys(root, "", {"cycle_period_us", "defaults", "requirements"});
  if (root["cycle_period_us"]) {
    set.cycle_period_us = r.Integer(root["cycle_period_us"], "cycle_period_us", 100, 1000000);
  }
  std::string scenario = "elbow_flexion@1.5";
  int seed = 3;
  if (const YAML::Node d = root["defaults"]) {
    r.CheckKeys(d, "defaults", {"scenario", "seed"});
    if (d["scenario"]) scenario = r.NonEmptyString(d["scenario"], "defaults.scenario");
    if (d["seed"]) seed = static_cast<int>(r.Integer(d["seed"], "defaults.seed", 0, 1 << 30));
  }
  const YAML::Node list = r.Required(root, "", "requirements", "a list of requirements");
  if (!list.IsSequence() || list.size() == 0) {
    r.Fail(list, "requirements", "expected a non-empty list of requirements");
  }
  std::set<std::string> ids;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const YAML::Node n = list[i];
    const std::string key = YamlReader::Item("requirements", i);
    r.CheckKeys(
        n, key,
        {"id", "trace", "title", "scenario", "seed", "fault", "master", "reaction", "pending"});
    Requirement q;
    q.line = static_cast<std::size_t>(n.Mark().line) + 1;
    q.id = r.NonEmptyString(r.Required(n, key, "id", "an id such as SR-1"),
                            YamlReader::Child(key, "id"));
    if (!ids.insert(q.id).second) {
      r.Fail(n["id"], YamlReader::Child(key, "id"), "'" + q.id + "' is used twice");
    }
    q.trace = r.NonEmptyString(r.Required(n, key, "trace", "the docs/safety.md section"),
                               YamlReader::Child(key, "trace"));
    q.title = r.NonEmptyString(r.Required(n, key, "title", "a one-line title"),
                               YamlReader::Child(key, "title"));
    q.scenario = n["scenario"] ? r.NonEmptyString(n["scenario"], YamlReader::Child(key, "scenario"))
                               : scenario;
    q.seed =
        n["seed"]
            ? static_cast<int>(r.Integer(n["seed"], YamlReader::Child(key, "seed"), 0, 1 << 30))
            : seed;
    if (n["fault"].IsDefined() == n["master"].IsDefined()) {
      r.Fail(n, key, "expected exactly one of fault (an exo-sim --fault spec) and master");
    }
    if (n["fault"]) {
      const std::string k = YamlReader::Child(key, "fault");
      try {
        q.fault = ParseSimFault(r.NonEmptyString(n["fault"], k));
      } catch (const std::invalid_argument& e) {
        r.Fail(n["fault"], k, e.what());
      }
    } else {
      const std::string k = YamlReader::Child(key, "master");
      try {
        const auto [event, at] = ParseMasterEvent(r.NonEmptyString(n["master"], k));
        q.master = event;
        q.master_at_s = at;
      } catch (const std::invalid_argument& e) {
        r.Fail(n["master"], k, e.what());
      }
    }
    const std::string rk = YamlReader::Child(key, "reaction");
    q.reaction = ReadReaction(r, r.Required(n, key, "reaction", "the required reaction"), rk,
                              q.master == MasterEvent::kSigkill);
    if (q.master == MasterEvent::kSigkill && !q.reaction.within_ms) {
      r.Fail(n["reaction"], rk,
             "a master death (sigkill) is judged on the drives' own clock: expected within_ms");
    }
    if (n["pending"]) q.pending = r.NonEmptyString(n["pending"], YamlReader::Child(key, "pending"));
    set.requirements.push_back(std::move(q));
  }
  return set;
}

RequirementSet LoadRequirements(const std::filesystem::path& path) {
  std::string text;
  try {
    text = support::ReadInputFile(path, "a requirement matrix (YAML)");
  } catch (const support::ConfigError& e) {
    throw RequirementError(e.what());
  }
  return ParseRequirements(text, path.string());
}

}  // namespace exo::validate
